"""Neural fitted value iteration (NFVI): model-based, on a set of states (Riedmiller et al. 2009,
sect. 3.2.1).

The experience set I is just states. Each iteration computes, for every s in I, the target

    J_{k+1}(s) = min_a  [C-            if s'_a in S-
                         c(s, a, s'_a)  if s'_a in S+ under TG
                         c(s, a, s'_a) + gamma J_k(s'_a)  otherwise],   s'_a = model(s, a)

from the plant model's successors of every discrete action (:mod:`loopfit.learn.lookahead`), and
fits the value network J to the pattern set {(s, J_{k+1}(s))} by full-batch Rprop. A state that is
itself in S- has target C-; a state in S+ under TG has target 0 (terminal, Riedmiller et al. 2009
eq. 8). The policy is the greedy look-ahead on J (Riedmiller et al. 2009, eq. 2).

Where the states come from (``NFVIConfig.state_source``), as sect. 3.2.1 lists:

* ``"transitions"``: the states s of the recorded transitions, "to focus on interesting parts
  of the state space"; with the outer loop (collecting episodes with the greedy policy) this is
  NFVI with the optional outer loop of fig. 2;
* ``"random"``: ``n_states`` uniform draws from a box, "completely without interaction with the
  system";
* ``"grid"``: a regular grid of ``points_per_dim`` points per state dimension over that box.

The box is ``state_low``/``state_high`` when given, else per dimension the task's working set
where it is bounded and its training-start box where not. A dimension of zero width (an
unbounded working set and a point start, e.g. the cart-pole's velocities) is refused: name the
box explicitly. Options: hint-to-goal (patterns (hint state, 0), repeated, NFQ 2005) and Qmin
(subtract the smallest target, Riedmiller, Neural RL for Control (lecture slides)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from loopfit.data.transitions import Transitions
from loopfit.learn.fitting import RpropFitter
from loopfit.learn.lookahead import (
    LookAheadLearner,
    ValueNetworkConfig,
    action_values,
    fit_network,
    require_state_observation,
)
from loopfit.tasks.base import Task

STATE_SOURCES = ("transitions", "random", "grid")
MAX_GRID_POINTS = 1_000_000
"""Largest grid NFVI builds (points_per_dim ** state_dim); each point costs K model steps."""


@dataclass(frozen=True)
class NFVIConfig(ValueNetworkConfig):
    """Settings of NFVI (the network settings are :class:`ValueNetworkConfig`'s).

    state_source
        ``"transitions"``, ``"random"`` or ``"grid"`` (see the module docstring).
    n_states
        Number of uniform draws for ``"random"``.
    max_states
        For ``"transitions"``: use at most this many recorded states, a uniform subset drawn
        anew every iteration (``None``: all of them).
    points_per_dim
        Grid points per state dimension for ``"grid"`` (end points included): one number for
        every dimension or one per dimension.
    state_low, state_high
        The box of ``"random"`` and ``"grid"`` in plant-state units, one bound per state
        variable; ``None``: derived from the task (see the module docstring).
    resample
        ``"random"``: draw fresh states every iteration instead of keeping the first draw (the
        fixed set I of fitted value iteration, Gordon 1995).
    hint_to_goal_repeat
        How often each hint pattern (hint state, target 0) is added; 0 (default) switches it
        off. Under TG the goal states of I already get target 0.
    qmin
        Subtract the smallest target of the pattern set from all targets (the lecture slides).
    """

    state_source: str = "random"
    n_states: int = 1000
    max_states: int | None = None
    points_per_dim: int | tuple[int, ...] = 21
    state_low: tuple[float, ...] | None = None
    state_high: tuple[float, ...] | None = None
    resample: bool = False
    hint_to_goal_repeat: int = 0
    qmin: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.state_source not in STATE_SOURCES:
            raise ValueError(
                f"state_source must be one of {', '.join(STATE_SOURCES)}, got {self.state_source!r}"
            )
        if not isinstance(self.n_states, int) or self.n_states < 1:
            raise ValueError(f"n_states must be an integer >= 1, got {self.n_states!r}")
        if self.max_states is not None and (
            not isinstance(self.max_states, int) or self.max_states < 1
        ):
            raise ValueError(f"max_states must be None or an integer >= 1, got {self.max_states!r}")
        points = np.atleast_1d(np.asarray(self.points_per_dim))
        if points.ndim != 1 or not np.issubdtype(points.dtype, np.integer) or np.any(points < 2):
            raise ValueError(
                f"points_per_dim must be an integer >= 2 or a tuple of them, "
                f"got {self.points_per_dim!r}"
            )
        if isinstance(self.points_per_dim, list | tuple):
            object.__setattr__(self, "points_per_dim", tuple(int(p) for p in points))
        if (self.state_low is None) != (self.state_high is None):
            raise ValueError("give both state_low and state_high, or neither")
        if self.state_low is not None and self.state_high is not None:
            low = tuple(float(v) for v in self.state_low)
            high = tuple(float(v) for v in self.state_high)
            if len(low) != len(high):
                raise ValueError(
                    f"state_low has {len(low)} entries, state_high {len(high)}; need one each "
                    "per state variable"
                )
            if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
                raise ValueError(f"state_low and state_high must be finite, got {low}, {high}")
            if any(lo >= hi for lo, hi in zip(low, high, strict=True)):
                raise ValueError(f"need state_low < state_high in every dimension: {low}, {high}")
            object.__setattr__(self, "state_low", low)
            object.__setattr__(self, "state_high", high)
        if self.hint_to_goal_repeat < 0:
            raise ValueError(f"hint_to_goal_repeat must be >= 0, got {self.hint_to_goal_repeat}")


class NFVI(LookAheadLearner):
    """Neural fitted value iteration with the plant as the model; see the module docstring."""

    name = "nfvi"

    def __init__(self, task: Task, config: NFVIConfig | None = None, seed: int = 0) -> None:
        require_state_observation(task, "NFVI")
        self.task = task
        self.config = config or NFVIConfig()
        self.generator = torch.Generator().manual_seed(int(seed))
        self.rng = np.random.default_rng(int(seed))
        self.net = self.config.network(task.plant.state_dim, self.generator)
        self.fitter = RpropFitter(self.config.rprop)
        self.iterations = 0
        self.box: tuple[np.ndarray, np.ndarray] | None = None
        self.fixed_states: np.ndarray | None = None
        if self.config.state_source != "transitions":
            self.box = state_box(task, self.config.state_low, self.config.state_high)
            if self.config.state_source == "grid":
                self.fixed_states = grid_states(*self.box, self.config.points_per_dim)
            elif not self.config.resample:
                self.fixed_states = self._random_states()

    # -- the experience set I -------------------------------------------------------------
    def _random_states(self) -> np.ndarray:
        assert self.box is not None
        low, high = self.box
        return self.rng.uniform(low, high, size=(self.config.n_states, len(low)))

    def states(self, transitions: Transitions) -> np.ndarray:
        """The states I of the next iteration, shape (N, n)."""
        cfg = self.config
        if cfg.state_source != "transitions":
            return self.fixed_states if self.fixed_states is not None else self._random_states()
        if len(transitions) == 0:
            raise ValueError("NFVI with state_source='transitions' needs at least one transition")
        states = transitions.state
        if cfg.max_states is not None and len(states) > cfg.max_states:
            states = states[self.rng.choice(len(states), cfg.max_states, replace=False)]
        return states

    # -- the pattern set ------------------------------------------------------------------
    def value_targets(self, states: np.ndarray) -> np.ndarray:
        """Targets J_{k+1}(s), shape (N,), for states (N, n) under the current network."""
        task = self.task
        states = np.asarray(states, dtype=np.float64)
        targets = action_values(task, self.state_values, states).min(axis=1)
        if task.terminate_at_goal:
            targets[task.is_goal(states)] = 0.0
        targets[task.is_failure(states)] = task.failure_cost
        return targets

    def pattern_set(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inputs (N', n) and targets (N',): the states, then the hint patterns if any."""
        cfg, task = self.config, self.task
        targets = self.value_targets(states)
        if cfg.qmin:
            targets = targets - targets.min()
        hints = task.hint_states
        if cfg.hint_to_goal_repeat > 0 and hints is not None and len(hints):
            hint_states = np.tile(np.asarray(hints, dtype=np.float64), (cfg.hint_to_goal_repeat, 1))
            states = np.concatenate([states, hint_states])
            targets = np.concatenate([targets, np.zeros(len(hint_states))])
        return states, targets

    # -- learning -------------------------------------------------------------------------
    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Run ``n`` value iterations; returns the last fit's final MSE.

        ``transitions`` supply the states for ``state_source='transitions'`` and are otherwise
        unused (they may be empty).
        """
        mse = float("nan")
        for _ in range(n):
            inputs, targets = self.pattern_set(self.states(transitions))
            mse = fit_network(
                self.net, self.fitter, inputs, targets, self.config.reinitialise, self.generator
            )
            self.iterations += 1
        return mse


def state_box(
    task: Task, low: tuple[float, ...] | None = None, high: tuple[float, ...] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The box (low, high) of plant states that ``"random"`` and ``"grid"`` cover.

    Given bounds are checked against the state dimension; otherwise the working set's bounds
    where finite, the training-start box's elsewhere (see the module docstring).
    """
    n = task.plant.state_dim
    names = task.plant.state_names
    if low is not None and high is not None:
        lo, hi = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        if len(lo) != n:
            raise ValueError(
                f"state_low/state_high have {len(lo)} entries, task {task.name!r} has {n} state "
                f"variables ({', '.join(names)})"
            )
        return lo, hi
    work_lo, work_hi = np.asarray(task.working.low), np.asarray(task.working.high)
    start_lo, start_hi = np.asarray(task.train_starts.low), np.asarray(task.train_starts.high)
    lo = np.where(np.isfinite(work_lo), work_lo, start_lo)
    hi = np.where(np.isfinite(work_hi), work_hi, start_hi)
    bad = ~(np.isfinite(lo) & np.isfinite(hi) & (hi > lo))
    if bad.any():
        which = ", ".join(f"{names[i]} [{lo[i]}, {hi[i]}]" for i in np.flatnonzero(bad))
        raise ValueError(
            f"task {task.name!r}: no finite box of positive width for NFVI's states in {which} "
            "(the working set is unbounded there and the training starts are a point or "
            "unbounded); give NFVIConfig.state_low and state_high"
        )
    return lo, hi


def grid_states(
    low: np.ndarray, high: np.ndarray, points_per_dim: int | tuple[int, ...]
) -> np.ndarray:
    """A regular grid over the box [low, high], end points included: (prod points, n)."""
    n = len(low)
    points = np.atleast_1d(np.asarray(points_per_dim, dtype=np.int64))
    if len(points) not in (1, n):
        raise ValueError(f"points_per_dim has {len(points)} entries for {n} state dimensions")
    points = np.broadcast_to(points, (n,))
    total = int(np.prod(points.astype(np.float64)))
    if total > MAX_GRID_POINTS:
        raise ValueError(
            f"a grid of {' x '.join(map(str, points))} = {total} states is larger than "
            f"{MAX_GRID_POINTS}; use fewer points_per_dim or state_source='random'"
        )
    axes = [np.linspace(lo, hi, int(p)) for lo, hi, p in zip(low, high, points, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
