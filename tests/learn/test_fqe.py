"""Fitted Q Evaluation: targets under the evaluated policy, values a human computes, ranking."""

import dataclasses

import numpy as np
import pytest

from loopfit.control.base import DiscreteController
from loopfit.data import Transitions
from loopfit.learn.fqe import FittedQEvaluation, evaluate_offline, fqe_config, rank_policies
from loopfit.tasks import make_task
from transition_kinds import four_kinds


class Always(DiscreteController):
    """Always the action with index ``k``."""

    def __init__(self, actions: np.ndarray, k: int) -> None:
        super().__init__(actions)
        self.k = k

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        return np.full(len(observations), self.k, dtype=np.int64)


def _task(gamma: float):
    return dataclasses.replace(make_task("cartpole-regulator"), gamma=gamma)


def _four_transitions() -> Transitions:
    """Rows: failure, goal-terminal, ordinary NoTG step, time-limit truncation."""
    s = np.zeros((4, 4))
    cost = np.array([0.01, 0.01, 0.02, 0.01])
    return four_kinds(s, s + 0.1, np.full((4, 1), 10.0), np.ones(4, np.int64), cost)


@pytest.mark.parametrize("k, q_next", [(0, 0.7), (1, 0.2)])
def test_targets_value_the_successor_under_the_policy_not_the_best_action(monkeypatch, k, q_next):
    task = _task(0.9)
    fqe = FittedQEvaluation(task, Always(task.actions, k))
    monkeypatch.setattr(fqe, "q_values", lambda obs: np.tile([0.7, 0.2], (len(obs), 1)))
    targets = fqe.targets(_four_transitions())
    np.testing.assert_allclose(targets, [1.0, 0.01, 0.02 + 0.9 * q_next, 0.01 + 0.9 * q_next])


def _self_loops(task, n: int = 200) -> Transitions:
    """Every state loops onto itself; action 0 costs nothing, action 1 costs 0.01 per cycle."""
    rng = np.random.default_rng(0)
    s = rng.uniform(-0.5, 0.5, size=(n, 4))
    s = np.concatenate([s, s])
    index = np.repeat([0, 1], n)
    return Transitions(
        state=s,
        action=task.actions[index],
        action_index=index,
        next_state=s.copy(),
        cost=np.where(index == 1, 0.01, 0.0),
        failure=np.zeros(2 * n, bool),
        goal=np.zeros(2 * n, bool),
        terminal=np.zeros(2 * n, bool),
        truncated=np.zeros(2 * n, bool),
        episode=np.arange(2 * n),
        time=np.zeros(2 * n, np.int64),
    )


def test_estimates_match_the_discounted_path_costs_and_rank_the_cheaper_policy_first():
    task = _task(0.8)
    data = _self_loops(task, 100)
    policies = {"costly": Always(task.actions, 1), "free": Always(task.actions, 0)}
    config = fqe_config(hidden=(10,), rprop={"epochs": 100})
    ranking = rank_policies(task, data, policies, 25, config, states=data.state[:20])
    assert [name for name, _ in ranking] == ["free", "costly"]
    assert ranking[0][1] < 0.005
    assert ranking[1][1] == pytest.approx(0.01 / (1 - 0.8), abs=0.005)  # 0.8^25 left out


def _continuous_self_loops(task, n: int = 300) -> Transitions:
    """Every state loops onto itself under a force drawn from U[-10, 10] N, which costs
    0.01 (u / 10 N)^2 per cycle: a policy holding u costs 0.01 (u / 10)^2 / (1 - gamma)."""
    rng = np.random.default_rng(1)
    s = rng.uniform(-0.5, 0.5, size=(n, 4))
    u = rng.uniform(-10.0, 10.0, size=(n, 1))
    return Transitions(
        state=s,
        action=u,
        action_index=np.full(n, -1),
        next_state=s.copy(),
        cost=0.01 * (u[:, 0] / 10.0) ** 2,
        failure=np.zeros(n, bool),
        goal=np.zeros(n, bool),
        terminal=np.zeros(n, bool),
        truncated=np.zeros(n, bool),
        episode=np.arange(n),
        time=np.zeros(n, np.int64),
    )


def test_a_policy_with_continuous_inputs_is_valued_at_its_own_input():
    from loopfit.control.base import ConstantController

    task = _task(0.8)
    data = _continuous_self_loops(task)
    config = fqe_config(hidden=(10,), rprop={"epochs": 200})
    forces = {"10 N": 10.0, "5 N": 5.0, "0 N": 0.0}
    policies = {name: ConstantController(u) for name, u in forces.items()}
    ranking = dict(rank_policies(task, data, policies, 25, config, states=data.state[:20]))
    for name, u in forces.items():
        expected = 0.01 * (u / 10.0) ** 2 / (1 - 0.8)  # 0.8^25 of the weight left out
        assert ranking[name] == pytest.approx(expected, abs=0.006), name
    assert list(ranking) == ["0 N", "5 N", "10 N"], "cheapest first"


def test_bad_arguments_are_clear_errors():
    from loopfit.control.base import ConstantController

    task = _task(0.9)
    per_action = fqe_config(q_form="per_action")
    with pytest.raises(ValueError, match="values only the task's 2 actions"):
        FittedQEvaluation(task, Always(np.array([[-1.0], [0.0], [1.0]]), 0), per_action)
    with pytest.raises(ValueError, match="q_form='state_action'"):
        FittedQEvaluation(task, ConstantController(3.0), per_action)
    with pytest.raises(TypeError, match="must be a Controller"):
        FittedQEvaluation(task, lambda obs: obs)
    with pytest.raises(ValueError, match="iterations must be an integer >= 1, got 0"):
        evaluate_offline(task, _four_transitions(), Always(task.actions, 0), 0)
    with pytest.raises(ValueError, match="at least one policy"):
        rank_policies(task, _four_transitions(), {})
