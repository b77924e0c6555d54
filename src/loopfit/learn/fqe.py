"""Fitted Q Evaluation: the path cost of a given policy, estimated from stored transitions.

Offline NFQ (``loopfit learn --data``) yields one policy per iteration and, without a plant,
no test to choose among them. Fitted Q Evaluation (FQE; Le, Voloshin & Yue 2019, "Batch policy
learning under constraints", ICML; used to choose among offline policies by Paine et al. 2020,
"Hyperparameter selection for offline reinforcement learning", and by d3rlpy) estimates a
policy's value from the same transitions: NFQ with the successor valued under the policy
instead of the best action,

    target = c + gamma * Q(s', pi(s'))     (C- on failure, c when goal-terminal),

fitted by the same batch supervised step. After k iterations Q(s, pi(s)) approximates the
policy's discounted path cost over k cycles from s. :func:`rank_policies` orders candidate
policies by that estimate averaged over start states (the task's test starts by default: their
distribution is part of the task, not interaction).

Hint-to-goal is off by default: a hint claims zero path cost at the goal, which holds for a
policy that stays there, not for every policy evaluated.

The evaluated policy may choose among the task's discrete actions (NFQ's greedy policy, a
tabular one: Q(s', pi(s')) is read off the network's values of those actions) or output any
input (NFQCA's actor, DDPG's, a designed controller): the state-action network then values
Q(s', pi(s')) at the policy's own input, as NFQCA's critic does. The policy must be a function
of the observation alone: FQE queries it on the stored successors in no particular order.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from loopfit.control.base import Controller, DiscreteController
from loopfit.data.transitions import Transitions
from loopfit.learn.nfq import NFQ, NFQConfig
from loopfit.tasks.base import Task

FQE_DEFAULTS = NFQConfig(hidden=(20, 20), hint_to_goal_repeat=0, reinitialise=True)
"""Settings of :func:`evaluate_offline` when none are given: a 20-20 sigmoid network fitted
from fresh weights each iteration, no hints (module doc)."""


class FittedQEvaluation(NFQ):
    """NFQ's pattern set and fit with the successor valued under ``policy`` (module doc).

    ``policy`` is a :class:`DiscreteController` on ``task.actions`` or any other
    :class:`Controller` (valued at its own input by the state-action network; a per-action
    network knows only the task's actions). :meth:`value` is the estimated path cost
    V(s) = Q(o, pi(o)); :meth:`controller` stays NFQ's greedy policy of the fitted Q, i.e. one
    step of policy improvement over ``policy``.
    """

    name = "fqe"

    def __init__(
        self,
        task: Task,
        policy: Controller,
        config: NFQConfig | None = None,
        seed: int = 0,
    ) -> None:
        if not isinstance(policy, Controller):
            raise TypeError(f"the evaluated policy must be a Controller, got {policy!r}")
        config = config or FQE_DEFAULTS
        actions = np.asarray(getattr(policy, "actions", None))
        #: True when the policy picks among the task's actions (its values are read per action)
        self.on_task_actions = isinstance(policy, DiscreteController) and (
            actions.shape == task.actions.shape and np.allclose(actions, task.actions)
        )
        if not self.on_task_actions and config.q_form == "per_action":
            raise ValueError(
                f"a per-action Q network values only the task's {task.n_actions} actions "
                f"{task.actions.ravel().tolist()}; evaluate a policy with other inputs with "
                "q_form='state_action'"
            )
        super().__init__(task, config, seed=seed)
        self.policy = policy

    def successor_values(self, next_obs: np.ndarray) -> np.ndarray:
        """Q(s', pi(s')) (N,): the successor valued under the policy (NFQ's targets use it)."""
        if self.on_task_actions:
            policy: DiscreteController = self.policy  # type: ignore[assignment]
            chosen = np.asarray(policy.act_index(next_obs), dtype=np.int64)
            return self.q_values(next_obs)[np.arange(len(chosen)), chosen]
        pairs = np.concatenate([next_obs, self.policy.act(next_obs)], 1)
        q = np.mean([n.predict(pairs)[:, 0] for n in self.averaged_nets()], axis=0)
        return q.astype(np.float64)

    def value(self, states: np.ndarray) -> np.ndarray:
        """Estimated path cost (B,) of the policy from plant states ``states`` (B, n)."""
        return self.successor_values(self.task.observation(np.asarray(states, dtype=np.float64)))


def evaluate_offline(
    task: Task,
    transitions: Transitions,
    policy: Controller,
    iterations: int = 60,
    config: NFQConfig | None = None,
    seed: int = 0,
    states: np.ndarray | None = None,
) -> float:
    """FQE's mean estimated path cost of ``policy`` from ``states`` after ``iterations``.

    ``states`` defaults to the task's test starts. ``iterations`` bounds the horizon the
    estimate covers (one cycle per iteration); with gamma 0.98, 60 iterations cover all but
    0.98^60 = 30 % of a constant cost's weight.
    """
    if not isinstance(iterations, int) or iterations < 1:
        raise ValueError(f"iterations must be an integer >= 1, got {iterations!r}")
    fqe = FittedQEvaluation(task, policy, config, seed=seed)
    fqe.iterate(transitions, iterations)
    starts = task.test_start_states() if states is None else states
    return float(np.mean(fqe.value(starts)))


def rank_policies(
    task: Task,
    transitions: Transitions,
    policies: Mapping[str, Controller],
    iterations: int = 60,
    config: NFQConfig | None = None,
    seed: int = 0,
    states: np.ndarray | None = None,
) -> list[tuple[str, float]]:
    """``(name, estimated path cost)`` of each policy, cheapest first (:func:`evaluate_offline`
    with the same settings, seed and start states for every one)."""
    if not policies:
        raise ValueError("rank_policies needs at least one policy")
    starts = task.test_start_states() if states is None else states
    costs = {
        name: evaluate_offline(task, transitions, policy, iterations, config, seed, starts)
        for name, policy in policies.items()
    }
    return sorted(costs.items(), key=lambda item: item[1])


def fqe_config(**changes: object) -> NFQConfig:
    """:data:`FQE_DEFAULTS` with ``changes`` (``fqe_config(hidden=(10,), rprop={...})``)."""
    return replace(FQE_DEFAULTS, **changes)  # type: ignore[arg-type]
