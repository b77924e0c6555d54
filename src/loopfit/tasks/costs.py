"""Immediate costs c(s, a, s') computed by the task, never stored by the plant.

Costs are minimised, as in the NFQ papers. Because a cost is a function of a stored transition,
one dataset can be relabelled for another task or another cost (Riedmiller et al. 2009,
footnote 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from loopfit.tasks.regions import Box


class Cost(Protocol):
    """An immediate cost of a batch of transitions: returns shape (B,)."""

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray: ...


@dataclass(frozen=True)
class MinimumTimeCost:
    """c(s, a) = 0 if s is in the goal set S+, ``c_trans`` otherwise (Riedmiller 2005).

    The cost belongs to the state in which the action is taken, c(s, u) = c(s) (Riedmiller,
    Neural RL for Control (lecture slides), part III): a goal-terminal transition then has
    target c(s, a) + 0.
    """

    c_trans: float = 0.01

    def __post_init__(self) -> None:
        if not (np.isfinite(self.c_trans) and self.c_trans >= 0):
            raise ValueError(f"c_trans must be a non-negative number, got {self.c_trans!r}")

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        cost = np.full(state.shape[0], self.c_trans)
        if goal is not None:
            cost[goal.contains(state)] = 0.0
        return cost


@dataclass(frozen=True)
class AvoidanceCost:
    """Zero immediate cost: only failure (terminal cost C- = 1) matters (pole balancing)."""

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        return np.zeros(state.shape[0])


def _weights(name: str, values) -> tuple[float, ...]:
    """``values`` as a tuple of floats; a ValueError naming ``name`` unless all are finite >= 0."""
    weights = tuple(float(v) for v in values)
    if not all(np.isfinite(v) and v >= 0 for v in weights):
        raise ValueError(f"{name} must be finite and >= 0, got {weights}")
    return weights


@dataclass(frozen=True)
class QuadraticCost:
    """c(s, a) = sum_i q_i (s_i - target_i)^2 + sum_j r_j a_j^2, optionally capped.

    The classic LQ stage cost, on the state in which the action is taken. ``state_weights`` and
    ``target`` have one entry per state variable, ``input_weights`` one per plant input;
    ``scale`` multiplies the sum and ``cap`` (if given) bounds it, so that costs stay below the
    failure cost C- = 1 that a sigmoid Q network can represent.
    """

    state_weights: tuple[float, ...]
    input_weights: tuple[float, ...] = ()
    target: tuple[float, ...] | None = None
    scale: float = 1.0
    cap: float | None = None

    def __post_init__(self) -> None:
        for label in ("state_weights", "input_weights"):
            object.__setattr__(
                self, label, _weights(f"QuadraticCost.{label}", getattr(self, label))
            )
        if self.target is not None:
            target = tuple(float(v) for v in self.target)
            if len(target) != len(self.state_weights):
                raise ValueError(
                    f"QuadraticCost.target has {len(target)} entries, "
                    f"state_weights {len(self.state_weights)}"
                )
            object.__setattr__(self, "target", target)
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"QuadraticCost.scale must be a positive number, got {self.scale!r}")
        if self.cap is not None and not self.cap > 0:
            raise ValueError(f"QuadraticCost.cap must be positive, got {self.cap!r}")

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        err = state if self.target is None else state - np.asarray(self.target)
        cost = err**2 @ np.asarray(self.state_weights)
        if self.input_weights:
            cost = cost + np.asarray(action) ** 2 @ np.asarray(self.input_weights)
        cost = self.scale * cost
        return cost if self.cap is None else np.minimum(cost, self.cap)


@dataclass(frozen=True)
class AbsoluteInputCost:
    """c(a) = sum_j r_j abs(a_j): an L1 penalty on the action.

    Behind an integrating input (:func:`loopfit.tasks.integrating.with_integrating_input`) the
    action is the input's change, so this cost is the input's total variation per cycle times
    r: unlike a quadratic penalty, which lets many small steps through almost free (a +3, +3,
    +3, -10 sawtooth of the pwm, say), it charges every unit of input movement the same.
    """

    input_weights: tuple[float, ...]

    def __post_init__(self) -> None:
        weights = _weights("AbsoluteInputCost.input_weights", self.input_weights)
        if not weights:
            raise ValueError("AbsoluteInputCost.input_weights must hold one weight per input")
        object.__setattr__(self, "input_weights", weights)

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64).reshape(len(state), -1)
        if action.shape[1] != len(self.input_weights):
            raise ValueError(
                f"AbsoluteInputCost has {len(self.input_weights)} weight(s) for actions of "
                f"{action.shape[1]} input(s)"
            )
        return np.abs(action) @ np.asarray(self.input_weights)


@dataclass(frozen=True)
class Tanh2Cost:
    """c(s) = C tanh^2(abs(s_i - target) w), w = artanh(sqrt(0.95)) / mu.

    The smooth alternative to the minimum-time cost in Riedmiller, Neural RL for Control (lecture
    slides): the cost of the state in which the action is taken reaches 95 % of ``scale`` C at an
    error of ``mu`` (the tolerance parameter) and is zero only at the target, so it may need slight
    discounting. The slides use it for the magnetic levitation with x^e = (-, -, -, 0),
    mu = (0, 0, 0, 0.002), C = 0.01: only the error e (``index`` 3) is costed.

    The slides write x^e and mu as vectors over the state: give ``index``, ``mu`` (and
    ``target``) as tuples of equal length to cost several variables; the cost is then the
    *mean* of their tanh^2 terms times C, so it stays within [0, C] whatever their number
    (``double-cartpole-balance-tanh2`` costs x, theta1 and theta2 this way).
    """

    index: int | tuple[int, ...]
    mu: float | tuple[float, ...]
    scale: float = 0.01
    target: float | tuple[float, ...] = 0.0

    def __post_init__(self) -> None:
        indices = self.index if isinstance(self.index, tuple) else (self.index,)
        if not indices or not all(isinstance(i, int) and i >= 0 for i in indices):
            raise ValueError(f"Tanh2Cost.index must be state indices >= 0, got {self.index!r}")
        mus = self.mu if isinstance(self.mu, tuple) else (self.mu,) * len(indices)
        targets = self.target if isinstance(self.target, tuple) else (self.target,) * len(indices)
        if len(mus) != len(indices) or len(targets) != len(indices):
            raise ValueError(
                f"Tanh2Cost: index {self.index!r}, mu {self.mu!r} and target {self.target!r} "
                "must have the same number of entries"
            )
        if not all(np.isfinite(m) and m > 0 for m in mus):
            raise ValueError(f"Tanh2Cost.mu must be positive numbers, got {self.mu!r}")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"Tanh2Cost.scale must be a positive number, got {self.scale!r}")
        if not all(np.isfinite(t) for t in targets):
            raise ValueError(f"Tanh2Cost.target must be finite, got {self.target!r}")
        object.__setattr__(self, "_terms", (indices, np.asarray(mus), np.asarray(targets)))

    @property
    def width(self) -> float | np.ndarray:
        """w = artanh(sqrt(0.95)) / mu (one per costed variable when ``mu`` is a tuple)."""
        width = np.arctanh(np.sqrt(0.95)) / self._terms[1]
        return width if isinstance(self.mu, tuple) else float(width[0])

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        indices, mus, targets = self._terms
        error = np.abs(np.asarray(state)[:, list(indices)] - targets)
        width = np.arctanh(np.sqrt(0.95)) / mus
        return self.scale * np.mean(np.tanh(error * width) ** 2, axis=1)


@dataclass(frozen=True)
class SumCost:
    """c = the sum of ``terms``' costs: a state cost and an input penalty, say.

    ``quadrotor-altitude-delta-tanh2`` adds a quadratic penalty on the pwm increment (a
    :class:`QuadraticCost` on the action alone) to a :class:`Tanh2Cost` on the altitude error.
    """

    terms: tuple[Cost, ...]

    def __post_init__(self) -> None:
        if not self.terms or not all(callable(t) for t in self.terms):
            raise ValueError(f"SumCost.terms must be one or more costs, got {self.terms!r}")

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        return sum(term(state, action, next_state, goal) for term in self.terms)
