"""The interface every batch learner of the NFQ family implements (Riedmiller et al. 2009, sect.
3.2, fig. 2).

A batch learner turns stored transitions into a controller: each *iteration* builds a pattern
set from the transitions (by dynamic programming, Monte-Carlo path costs, or a model's
successors) and fits its networks to it with the shared fitting module
(:mod:`loopfit.learn.fitting`). The variants differ only in how they build the pattern set and
how they act on the fitted networks; the experiment loop (:mod:`loopfit.experiment.run`), the
offline loop and the run directories treat them all alike through this class.

Networks are named (``"q"``, ``"actor"``, ``"value"``): a run directory stores the first one
as ``network.safetensors`` / ``best.safetensors`` and any other as ``network-<name>`` /
``best-<name>``, so that a learned controller can be rebuilt from the files alone with
:meth:`BatchLearner.controller_from_networks`.
"""

from __future__ import annotations

import base64
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
import torch

from loopfit.control.base import Controller, DiscreteController, EpsilonGreedy
from loopfit.data.transitions import Transitions
from loopfit.learn.models import Model
from loopfit.tasks.base import Task


class BatchLearner(ABC):
    """Base class of NFQ, NFQCA, neural fitted value iteration and policy iteration."""

    #: the name ``loopfit learn --learner`` and ``LearnConfig.learner`` use
    name: ClassVar[str]
    #: whether the learner asks the plant model for successors (NFVI, NFPI with a model)
    model_based: ClassVar[bool] = False
    #: whether the learner learns during its episodes (:mod:`loopfit.learn.online`)
    online: ClassVar[bool] = False
    #: whether the learner acts with inputs anywhere in ``task.input_bounds`` (NFQCA, DDPG)
    #: rather than with the task's discrete action set
    continuous_actions: ClassVar[bool] = False

    task: Task
    iterations: int

    @abstractmethod
    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Run ``n`` iterations on ``transitions``; return the last fit's final MSE."""

    @abstractmethod
    def controller(self) -> Controller:
        """The greedy policy of the current networks, as a snapshot later learning leaves."""

    @abstractmethod
    def exploring_controller(self, exploration: float, rng: np.random.Generator) -> Controller:
        """The policy used to collect experience.

        ``exploration`` is the learner's exploration strength: the probability of a random
        action for the discrete learners (epsilon-greedy), the standard deviation of Gaussian
        noise on the policy output as a fraction of the input range for NFQCA. 0 is greedy.
        """

    def collecting_controller(self, rng: np.random.Generator) -> Controller:
        """The policy of a greedy training episode: :meth:`controller` unless the learner
        explores otherwise (NFQ's ``member_exploration`` follows one ensemble member, drawn
        with ``rng``)."""
        return self.controller()

    @abstractmethod
    def networks(self) -> dict[str, Model]:
        """The learner's models by name, the main one first (what a run directory stores):
        networks (:class:`~loopfit.learn.network.MLP`) or array models (a Q table)."""

    @abstractmethod
    def load_networks(self, networks: dict[str, Model]) -> None:
        """Continue from stored models (resuming a run)."""

    @classmethod
    @abstractmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, Model]) -> Controller:
        """Rebuild the greedy controller from stored models, without the learner's state."""

    def learner_state(self) -> dict[str, Any]:
        """What a resumed run needs beside the networks to go on as an uninterrupted one, as
        JSON: the iteration count and the state of every random generator (torch or numpy)
        the learner or one of its parts (the fitter) holds, by attribute name. A learner with
        more state (an optimiser's moments, a replay buffer) does not keep it here: its resumed
        run continues, but not to the bit."""
        return {
            "iterations": int(self.iterations),
            "generators": {name: _generator_state(g) for name, g in _generators(self).items()},
        }

    def load_learner_state(self, state: dict[str, Any]) -> None:
        """Continue from a :meth:`learner_state` of the same kind of learner."""
        generators = _generators(self)
        stored = state.get("generators", {})
        if set(stored) != set(generators):
            raise ValueError(
                f"the stored learner state holds generators {sorted(stored)}, this "
                f"{type(self).__name__} has {sorted(generators)}"
            )
        for name, generator in generators.items():
            _set_generator_state(generator, stored[name])
        self.iterations = int(state["iterations"])


_GENERATORS = (torch.Generator, np.random.Generator)


def _generators(learner: BatchLearner) -> dict[str, torch.Generator | np.random.Generator]:
    """The random generators among ``learner``'s attributes and its attributes' attributes."""
    found: dict[str, Any] = {}
    for name, value in vars(learner).items():
        if isinstance(value, _GENERATORS):
            found[name] = value
        elif not isinstance(value, type) and hasattr(value, "__dict__"):
            for inner, part in vars(value).items():
                if isinstance(part, _GENERATORS):
                    found[f"{name}.{inner}"] = part
    return found


def _generator_state(generator: torch.Generator | np.random.Generator) -> dict[str, Any]:
    if isinstance(generator, torch.Generator):
        raw = generator.get_state().numpy().tobytes()
        return {"torch": base64.b64encode(raw).decode("ascii")}
    return {"numpy": generator.bit_generator.state}


def _set_generator_state(
    generator: torch.Generator | np.random.Generator, state: dict[str, Any]
) -> None:
    if isinstance(generator, torch.Generator):
        raw = np.frombuffer(base64.b64decode(state["torch"]), dtype=np.uint8).copy()
        generator.set_state(torch.from_numpy(raw))
    else:
        generator.bit_generator.state = state["numpy"]


def bootstrapped_targets(
    task: Task, transitions: Transitions, next_value: np.ndarray
) -> np.ndarray:
    """One-step dynamic-programming targets (N,) given the successors' values V(s') (N,).

    A failure gets the task's failure cost C-, a goal-terminal transition (terminal under TG,
    not a failure) its immediate cost c, every other transition (NoTG steps, time-limit
    truncations) c + gamma V(s') (Riedmiller et al. 2009, sect. 3.2). NFQ and NFQCA differ
    only in V(s'): min_b Q(s', b) or Q(s', pi(s')).
    """
    cost = transitions.cost
    targets = cost + task.gamma * np.asarray(next_value, dtype=np.float64)
    targets = np.where(transitions.terminal, cost, targets)
    return np.where(transitions.failure, task.failure_cost, targets)


COLLAPSE_RATIO = 0.01
"""A successor value below this fraction of the cost of the step into it counts as collapsed."""


def collapsed_share(transitions: Transitions, next_value: np.ndarray) -> float:
    """Share of the bootstrapped, costly transitions whose successor value V(s') is below
    ``COLLAPSE_RATIO`` times their cost.

    With costs of the state (tanh^2, quadratic, minimum-time), the step out of s' costs about
    what the step into it did, so V(s') far below c(s, a) cannot come from the costs: it is a
    fitted value that extrapolates low, and the minimum over actions picks it. Terminal
    transitions and zero costs are not counted. A diagnostic, not an alarm: a collapse is a
    share that stays near 1 while data accumulates (values seen: docs/design-notes.md).
    """
    counted = ~transitions.terminal & (transitions.cost > 0)
    if not counted.any():
        return 0.0
    value = np.asarray(next_value, dtype=np.float64)[counted]
    return float(np.mean(value < COLLAPSE_RATIO * transitions.cost[counted]))


def hint_patterns(task: Task, actions: np.ndarray, repeat: int) -> np.ndarray | None:
    """Hint-to-goal inputs (observation, action) for every hint state x ``actions``, repeated.

    Their target is 0 (NFQ 2005's hint-to-goal heuristic); ``None`` when ``repeat`` is 0 or
    the task has no hint states. For a state-action network: NFQ hints with its action set,
    NFQCA with a grid over the input bounds.
    """
    hints = task.hint_states
    if repeat <= 0 or hints is None or not len(hints):
        return None
    hint_obs = task.observation(np.asarray(hints, dtype=np.float64))
    pairs = np.concatenate(
        [np.repeat(hint_obs, len(actions), 0), np.tile(actions, (len(hint_obs), 1))], 1
    )
    return np.tile(pairs, (repeat, 1))


def epsilon_greedy(
    greedy: DiscreteController, exploration: float, rng: np.random.Generator
) -> DiscreteController:
    """``greedy`` itself for ``exploration`` 0, else epsilon-greedy with it as epsilon."""
    return EpsilonGreedy(greedy, exploration, rng) if exploration > 0 else greedy
