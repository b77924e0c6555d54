"""Double cart-pole tasks: definitions (seed 000), random rollouts, and that they are solvable."""

import numpy as np
import pytest
import scipy.linalg

import loopfit.tasks.double_cartpole  # noqa: F401  (registers the double cart-pole tasks)
from loopfit.control.base import DiscreteController, RandomController
from loopfit.loop import run_episodes
from loopfit.tasks import make_task, task_names

NAMES = ("double-cartpole-balance", "double-cartpole-regulator")


class _QuantisedLQR(DiscreteController):
    """u = -K x clipped to +-6 V, rounded to the nearest voltage of the action set."""

    def __init__(self, actions: np.ndarray, gain: np.ndarray) -> None:
        super().__init__(actions)
        self.gain = gain

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        u = np.clip(-observations @ self.gain.T, -6.0, 6.0)
        return np.abs(u - self.actions[:, 0][None, :]).argmin(axis=1)


def _lqr_gain(task) -> np.ndarray:
    A, B = task.plant.linearize(np.zeros(6), np.zeros(1))
    Q, R = np.diag([100.0, 10.0, 100.0, 1.0, 100.0, 1.0]), np.array([[1.0]])
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


def test_tasks_are_registered_with_the_seed_000_working_set_and_voltages():
    assert set(NAMES) <= set(task_names())
    for name in NAMES:
        task = make_task(name)
        assert task.plant.dt_s == 0.02 and task.plant.input_variables[0].unit == "V"
        np.testing.assert_array_equal(task.actions[:, 0], [-6.0, -3.0, 0.0, 3.0, 6.0])
        assert task.input_bounds.low == (-6.0,) and task.input_bounds.high == (6.0,)
        inf = np.inf
        assert task.working.low == (-0.3, -inf, -0.25, -inf, -0.25, -inf)
        assert task.working.high == (0.3, inf, 0.25, inf, 0.25, inf)
        starts = task.test_start_states()
        assert starts.shape == (1000, 6) and not task.is_failure(starts).any()
        assert np.all(np.abs(starts[:, [2, 4]]) <= 0.03) and np.all(starts[:, [1, 3, 5]] == 0)
        fail = np.array([[0.31, 0, 0, 0, 0, 0], [0, 0, -0.26, 0, 0, 0], [0, 0, 0, 0, 0.26, 0]])
        assert task.is_failure(fail).all()
        assert task.gamma == 0.98 and task.train_cycles == 200 and task.test_cycles == 3000
    balance, regulator = (make_task(n) for n in NAMES)
    assert balance.goal is None and not balance.immediate_cost(starts, None, starts).any()
    assert not regulator.terminate_at_goal
    np.testing.assert_array_equal(regulator.hint_states, np.zeros((1, 6)))
    s = np.array(
        [[0.04, 1.0, 0.04, -2.0, -0.04, 3.0], [0.06, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0.06, 0]]
    )
    np.testing.assert_array_equal(regulator.is_goal(s), [True, False, False])
    np.testing.assert_array_equal(regulator.immediate_cost(s, None, s), [0.0, 0.01, 0.01])


@pytest.mark.parametrize("name", NAMES)
def test_random_rollouts_fail_finitely_and_without_nan(name):
    task = make_task(name)
    rng = np.random.default_rng(0)
    rollout = run_episodes(
        task, RandomController(task.actions, rng), task.sample_train_starts(rng, 20), 100
    )
    tr = rollout.transitions
    assert np.all(np.isfinite(tr.next_state)) and np.all(np.isfinite(tr.cost))
    assert np.all((tr.cost >= 0) & (tr.cost <= 0.01))
    assert rollout.stats.failed.mean() > 0.5  # random voltages drop the poles


@pytest.mark.parametrize("name", NAMES)
def test_a_quantised_lqr_catches_every_test_start(name):
    """The start sets are solvable with the 5 voltage levels (module docstring's claim)."""
    task = make_task(name)
    controller = _QuantisedLQR(task.actions, _lqr_gain(task))
    rollout = run_episodes(task, controller, task.test_start_states(200), 250)
    assert not rollout.stats.failed.any()
    if task.goal is not None:
        assert rollout.stats.ended_in_goal.all()


def test_the_tanh2_variant_is_judged_like_balancing_and_costs_a_human_computes():
    """Same plant, starts, working set and test length as double-cartpole-balance; the cost
    is 0.01 x the mean tanh^2 term of x (mu 0.1 m) and both angles (mu 0.05 rad)."""
    base, shaped = make_task("double-cartpole-balance"), make_task("double-cartpole-balance-tanh2")
    assert shaped.working == base.working and shaped.test_starts == base.test_starts
    assert (shaped.test_cycles, shaped.train_cycles, shaped.gamma) == (3000, 200, 0.98)
    np.testing.assert_allclose(shaped.test_start_states(), base.test_start_states())
    states = np.array([[0.1, 9.0, 0.05, 9.0, 0.0, 9.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    # at an error of mu a term is 0.95 (by the definition of w); velocities are not costed
    np.testing.assert_allclose(shaped.cost(states, None, states, None), [0.01 * 1.9 / 3, 0.0])
    assert base.cost(states, None, states, None).tolist() == [0.0, 0.0]


def test_tanh2_cost_vectors_must_match_and_be_valid():
    from loopfit.tasks.costs import Tanh2Cost

    with pytest.raises(ValueError, match="same number of entries"):
        Tanh2Cost(index=(0, 2), mu=(0.1, 0.05, 0.05))
    with pytest.raises(ValueError, match="mu must be positive"):
        Tanh2Cost(index=(0, 2), mu=(0.1, -1.0))
    with pytest.raises(ValueError, match="index must be state indices"):
        Tanh2Cost(index=(0, -2), mu=0.1)
    cost = Tanh2Cost(index=(0, 1), mu=0.5, target=(1.0, 0.0))  # one mu for both variables
    np.testing.assert_allclose(
        cost(np.array([[1.0, 0.0], [1.5, 0.5]]), None, None, None), [0.0, 0.0095]
    )
