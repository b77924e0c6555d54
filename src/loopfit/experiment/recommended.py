"""The recommended learning setting of each task: the one that gives its best controllers.

`loopfit learn TASK` starts from the task's recommendation when the command names no setting
of its own (no ``--config``, ``--data``, ``--learner``, learner flag or ``--set``; the flags
``--recommended`` / ``--no-recommended`` choose explicitly), and the quality table
(``loopfit bench run quality``) records its learned rows with the same settings, each chosen
on pilot seeds and recorded on others (docs/benchmarks.md, "Learned against designed"). The
papers' own settings stay where the reproduction tables use them (``bench/configs/nfq-*.yaml``,
``--no-recommended``).

A recommendation may learn on a variant of the task (``setting["task"]``: the same plant,
starts, goal and test set, another learning cost or action), judged on the task itself
(:attr:`loopfit.tasks.base.Task.judged_on`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Recommendation:
    """A task's recommended setting: LearnConfig overrides (``setting``, a ``task`` among them
    naming the variant to learn on), the number of training ``episodes`` and, in a few words,
    what it is (``summary``)."""

    task: str
    setting: Mapping[str, Any] = field(hash=False)
    episodes: int
    summary: str

    @property
    def learn_task(self) -> str:
        """The task the learner trains on (the task itself or a variant judged on it)."""
        return str(self.setting.get("task", self.task))

    def overrides(self) -> dict[str, Any]:
        """The LearnConfig overrides without the task, with the episodes (a fresh copy)."""
        data = _copy({k: v for k, v in self.setting.items() if k != "task"})
        data["episodes"] = self.episodes
        return data


def _copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_copy(v) for v in value]
    return value


_COMPILED_NFQCA = {
    "critic_rprop": {"kernel": "compiled"},
    "actor_rprop": {"epochs": 100, "kernel": "compiled"},
}
"""NFQCA's fits through the compiled critic kernel and the batched actor fits (the same
arithmetic to float32 rounding; docs/benchmarks.md, "Batched collection and NFQCA")."""


def _dc_motor_nfq(task: str) -> dict[str, Any]:
    """NFQ on the DC motor's ``-tanh2`` variant of ``task``, the PI collecting the first 20
    episodes (Riedmiller et al. 2009's action set of voltage steps)."""
    return {
        "task": f"{task}-tanh2",
        "gamma": 0.98,
        "iterations_per_episode": 2,
        "epsilon": 0.1,
        "prior": "pid",
        "prior_episodes": 20,
        "settings": {"reinitialise": True, "hidden": [20, 20], "rprop": {"kernel": "compiled"}},
    }


_NFQCA_HINTED = {
    "learner": "nfqca",
    "iterations_per_episode": 1,
    "epsilon": 0.1,
    "settings": {
        "critic_hidden": [20, 20],
        "actor_hidden": [20, 20],
        "reinitialise": True,
        "hint_to_goal_repeat": 100,
        **_COMPILED_NFQCA,
    },
}
"""NFQCA with critic and actor 20-20, fresh critic weights every iteration, hint-to-goal (x100,
the task's hint states), 10 % Gaussian exploration, one iteration per episode (the cart-pole
regulator's pilots): without hint-to-goal the minimum-time critic of a task without terminal
goal states drifts and no policy reaches the goal (docs/notebook.md)."""

RECOMMENDATIONS: tuple[Recommendation, ...] = (
    Recommendation(
        "cartpole-regulator",
        {"task": "cartpole-regulator-smooth", **_NFQCA_HINTED},
        200,
        "NFQCA through force increments of at most 2 N per cycle on a smooth cost "
        "(cartpole-regulator-smooth)",
    ),
    Recommendation(
        "double-cartpole-balance",
        {
            "task": "double-cartpole-balance-tanh2",
            "learner": "nfqca",
            "iterations_per_episode": 2,
            "epsilon": 0.15,
            "settings": {"reinitialise": True, "exploration_noise": "uniform", **_COMPILED_NFQCA},
        },
        200,
        "NFQCA with uniform exploration on the tanh^2 cost (double-cartpole-balance-tanh2)",
    ),
    Recommendation(
        "cstr-temperature",
        {
            "gamma": 0.98,
            "iterations_per_episode": 3,
            "settings": {
                "reinitialise": True,
                "hidden": [20, 20],
                "q_form": "per_action",
                "hidden_activation": "tanh",
            },
        },
        100,
        "NFQ with one output per action, 20-20 tanh, fresh weights every fit, gamma 0.98",
    ),
    Recommendation(
        "maglev-regulator",
        {
            "learner": "nfqca",
            "gamma": 0.95,
            "iterations_per_episode": 1,
            "epsilon": 0.0,
            "settings": {"critic_hidden": [15, 20], "actor_hidden": [15], "reinitialise": True},
        },
        100,
        "NFQCA with the lecture slides' networks (critic 15-20, actor 15), gamma 0.95",
    ),
    Recommendation(
        "quadrotor-altitude",
        {
            "task": "quadrotor-altitude-delta-precise",
            "gamma": 0.995,
            "iterations_per_episode": 2,
            "epsilon": 0.1,
            "prior": "pid",
            "prior_episodes": 20,
            "settings": {
                "reinitialise": True,
                "hidden": [20, 20],
                "hint_to_goal_repeat": 0,
                "rprop": {"kernel": "compiled"},
            },
        },
        100,
        "NFQ through pwm increments on two tanh^2 altitude costs, its first 20 episodes flown "
        "by the GA-tuned PID (quadrotor-altitude-delta-precise)",
    ),
    Recommendation(
        "dcmotor-speed",
        _dc_motor_nfq("dcmotor-speed"),
        60,
        "NFQ on the voltage steps with a tanh^2 term on the speed error, its first 20 "
        "episodes run by the GA-tuned PI (dcmotor-speed-tanh2)",
    ),
    Recommendation(
        "dcmotor-speed-tracking",
        _dc_motor_nfq("dcmotor-speed-tracking"),
        60,
        "NFQ on the voltage steps with a tanh^2 term on the speed error, its first 20 "
        "episodes run by the GA-tuned PI (dcmotor-speed-tracking-tanh2)",
    ),
    Recommendation(
        "aircraft-pitch",
        {**_NFQCA_HINTED, "prior": "lqr", "prior_episodes": 20},
        120,
        "NFQCA (critic and actor 20-20) with hint-to-goal, its first 20 episodes flown by the LQR",
    ),
    Recommendation(
        "bus-suspension",
        {**_NFQCA_HINTED, "prior": "lqr", "prior_episodes": 20},
        60,
        "NFQCA (critic and actor 20-20) with hint-to-goal, its first 20 episodes run by the LQR",
    ),
    Recommendation(
        "underwater-vehicle",
        {"task": "underwater-vehicle-tanh2", **_NFQCA_HINTED},
        40,
        "NFQCA (critic and actor 20-20) with hint-to-goal on a tanh^2 speed cost "
        "(underwater-vehicle-tanh2)",
    ),
    Recommendation(
        "mobile-robot-positioning",
        {
            "gamma": 0.98,
            "iterations_per_episode": 3,
            "epsilon": 0.1,
            "settings": {"reinitialise": True, "hidden": [20, 20], "rprop": {"kernel": "compiled"}},
        },
        100,
        "NFQ (state-action network 20-20, hint-to-goal), gamma 0.98, 10 % random actions",
    ),
)
"""Every task's recommendation, in the quality table's order."""

_BY_TASK = {r.task: r for r in RECOMMENDATIONS}


def recommendation(task: str) -> Recommendation | None:
    """The recommendation of ``task`` (its registered name), ``None`` where it has none."""
    return _BY_TASK.get(task)
