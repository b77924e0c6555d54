"""The integrating output as a wrapper any task can take (Riedmiller et al. 2009, case study II).

Instead of choosing the plant input u directly, the controller chooses an increment and the input is
held between cycles: u_t = clip(u_{t-1} + delta_t, u_min, u_max). The DC motor of Riedmiller et al.
2009 learns this way (delta U in {-0.3, -0.1, -0.01, 0, 0.01, 0.1, 0.3} V): a small action set then
reaches fine input levels, and the learned input is smooth. The held input becomes part of the state
(and of the observation), so the stored transitions stay Markov.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from loopfit.plants.base import Plant, Variable
from loopfit.tasks.base import Task
from loopfit.tasks.markov import BaseStateCost, extend_box, shift_exogenous
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box


class IntegratingPlant(Plant):
    """``base`` with its input held in the state and driven by increments (see module doc)."""

    def __init__(self, base: Plant, low: np.ndarray, high: np.ndarray) -> None:
        self.base = base
        self.low, self.high = np.asarray(low, np.float64), np.asarray(high, np.float64)
        if self.low.shape != (base.input_dim,) or np.any(self.low >= self.high):
            raise ValueError(f"need input bounds low < high per input, got {low}, {high}")
        self.name = f"{base.name}+integrating"
        self.state_variables = (
            *base.state_variables,
            *(
                Variable(f"{v.name}_held", v.unit, f"held {v.description}")
                for v in base.input_variables
            ),
        )
        self.input_variables = tuple(
            Variable(f"delta_{v.name}", v.unit, f"increment of {v.name}")
            for v in base.input_variables
        )
        super().__init__(base.params, base.dt_s, base.integrator)

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        raise TypeError("use the base plant's derivatives (IntegratingPlant.base)")

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, du = self.check_batch(x, u)
        n = self.base.state_dim
        held = np.clip(x[:, n:] + du, self.low, self.high)
        return np.concatenate([self.base.step(x[:, :n], held), held], axis=1)

    def linearize(
        self, x0: np.ndarray, u0: np.ndarray, eps: float = 1e-6
    ) -> tuple[np.ndarray, np.ndarray]:
        raise TypeError("linearise the base plant (IntegratingPlant.base) instead")


def with_integrating_input(
    task: Task,
    increments: Sequence[float] | np.ndarray,
    start_input: tuple[float, float] | None = None,
    name: str | None = None,
) -> Task:
    """``task`` controlled through input increments; ``increments`` is the new action set.

    The held input is clipped to ``task.input_bounds``; episodes start with it drawn from
    ``start_input`` (low, high) for a one-input plant, the midpoint of the bounds by default.
    Fixed test starts and hint states hold the centre of ``start_input`` (the quadrotor's test
    cases start at its hover pwm, not at the middle of 0..255).
    """
    bounds = task.input_bounds
    assert bounds is not None
    low, high = np.array(bounds.low), np.array(bounds.high)
    plant = IntegratingPlant(task.plant, low, high)
    m, n = task.plant.input_dim, task.plant.state_dim
    actions = np.asarray(increments, dtype=np.float64)
    actions = actions[:, None] if actions.ndim == 1 else actions
    if actions.ndim != 2 or actions.shape[1] != m:
        raise ValueError(
            f"increments must have shape (K, {m}) for {task.name!r}, got {np.shape(increments)}"
        )
    mid = 0.5 * (low + high)
    lo0, hi0 = (
        (mid, mid)
        if start_input is None
        else (np.full(m, start_input[0]), np.full(m, start_input[1]))
    )
    base_observe = task.observation

    centre = 0.5 * (lo0 + hi0)

    def lift(x: np.ndarray) -> np.ndarray:
        return np.concatenate([x, np.tile(centre, (len(x), 1))], axis=1)

    def observe(x: np.ndarray) -> np.ndarray:
        return np.concatenate([base_observe(x[:, :n]), x[:, n:]], axis=1)

    def starts(box: Box) -> Box:
        return Box(box.low + tuple(lo0), box.high + tuple(hi0), box.angles)

    span = np.abs(actions).max(axis=0)
    return dataclasses.replace(
        task,
        name=name or f"{task.name}+integrating",
        description=f"{task.description} (input driven by increments)",
        plant=plant,
        actions=actions,
        train_starts=starts(task.train_starts),
        test_starts=starts(task.test_starts),
        working=extend_box(task.working, m),
        goal=extend_box(task.goal, m),
        failure_regions=tuple(extend_box(b, m) for b in task.failure_regions),  # type: ignore[misc]
        cost=BaseStateCost(task.cost, n, task.goal),
        observe=observe,
        hint_states=None if task.hint_states is None else lift(np.asarray(task.hint_states)),
        input_bounds=Box(tuple(-span), tuple(span)),
        start_sampler=None,
        fixed_test_starts=None if task.fixed_test_starts is None else lift(task.fixed_test_starts),
        exogenous=shift_exogenous(task.exogenous, n),
        profile=_integrating_profile(task, float(span.max())),
    )


def _integrating_profile(task: Task, max_step: float) -> TaskProfile:
    """The base task's profile behind the integrating input: picture and map variables, and
    its PID (one input) with an incremental output from the held input, at most ``max_step``
    per cycle; the state-feedback designs do not apply to the increments."""
    profile = task.profile.without_designs()
    pid = task.profile.pid
    if pid is None or task.plant.input_dim != 1 or pid.structure.increment_of is not None:
        return profile
    held_column = task.observation(task.test_start_states(1, seed=0)).shape[1]
    return dataclasses.replace(profile, pid=pid.incremental(held_column, max_step))
