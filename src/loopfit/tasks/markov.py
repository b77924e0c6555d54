"""Making a task's observation Markov (Riedmiller, Neural RL for Control (lecture slides), part
III "practical issues"; NFQ2.0's lookback).

A controller that sees only positions cannot tell a pole swinging up from one falling down; a
plant with dead time or a slow actuator needs the inputs already on their way. The remedies
are built here as task transformations that keep every stored transition Markov: the history
goes into the (plant) state, so learners, costs and datasets work on the result unchanged.

* :func:`with_history` stacks the last ``k`` states' observations and the last ``j`` inputs
  (NFQ2.0's lookback; the "previous input" of the quadrotor altitude thesis);
* :func:`with_velocity_estimates` observes only chosen positions and their finite differences
  over a lag (velocity estimates when only positions are measured);
* :func:`with_action_repeat` decides every ``k``-th cycle and holds the input in between;
* :func:`with_observation_noise` adds Gaussian measurement noise.

The robustness variants (a changed plant parameter, sensor noise scaled to each variable's
range, an input delay) are in :mod:`loopfit.tasks.robustness`; the delay is a
:class:`HistoryPlant` of the pending inputs built with :func:`extended_task`, as the history is.

History states are laid out as ``[x_t | x_{t-1} | ... | x_{t-k} | u_{t-1} | ... | u_{t-j}]``;
at the start of an episode the past states equal the start state and the past inputs are zero.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopfit.plants.base import Plant, Variable
from loopfit.tasks.base import Exogenous, Noise, Task
from loopfit.tasks.costs import Cost
from loopfit.tasks.noise import GaussianNoise, NoiseSum
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box


class HistoryPlant(Plant):
    """A plant whose state also holds its last ``lags`` states and last ``input_lags`` inputs.

    ``start_input`` (m,) is what the past inputs hold at an episode's start (default 0).
    """

    def __init__(
        self,
        base: Plant,
        lags: int,
        input_lags: int,
        start_input: np.ndarray | Sequence[float] | None = None,
    ) -> None:
        if lags < 0 or input_lags < 0 or lags + input_lags == 0:
            raise ValueError(
                f"need lags >= 0 and input_lags >= 0, not both 0; got {lags}, {input_lags}"
            )
        self.base, self.lags, self.input_lags = base, lags, input_lags
        self.start_input = (
            np.zeros(base.input_dim)
            if start_input is None
            else np.asarray(start_input, dtype=np.float64).reshape(base.input_dim)
        )
        self.name = f"{base.name}+history"
        self.state_variables = (
            *base.state_variables,
            *(
                Variable(f"{v.name}_lag{i}", v.unit, f"{v.description}, {i} cycle(s) ago")
                for i in range(1, lags + 1)
                for v in base.state_variables
            ),
            *(
                Variable(f"{v.name}_prev{i}", v.unit, f"input {i} cycle(s) ago")
                for i in range(1, input_lags + 1)
                for v in base.input_variables
            ),
        )
        self.input_variables = base.input_variables
        super().__init__(base.params, base.dt_s, base.integrator)

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        raise TypeError("a history plant is a discrete-time shift register; use step()")

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = self.check_batch(x, u)
        n, m = self.base.state_dim, self.base.input_dim
        states_end = n * (self.lags + 1)
        current = self.base.step(x[:, :n], u)
        past_states = x[:, : states_end - n]  # x_t .. x_{t-k+1} become the lags
        past_inputs = np.concatenate([u, x[:, states_end:]], axis=1)[:, : m * self.input_lags]
        return np.concatenate([current, past_states, past_inputs], axis=1)

    def lift(self, x: np.ndarray) -> np.ndarray:
        """History states for base states ``x`` at an episode's start (past states = now, past
        inputs = ``start_input``)."""
        inputs = np.tile(self.start_input, (len(x), self.input_lags))
        return np.concatenate([np.tile(x, (1, self.lags + 1)), inputs], axis=1)

    def linearize(
        self, x0: np.ndarray, u0: np.ndarray, eps: float = 1e-6
    ) -> tuple[np.ndarray, np.ndarray]:
        raise TypeError("linearise the base plant (HistoryPlant.base) instead")


class RepeatPlant(Plant):
    """A plant whose control period is ``repeat`` base periods with the input held.

    A row whose state fails (``is_failure``) in between stops there, so no failure is stepped
    over.
    """

    def __init__(
        self, base: Plant, repeat: int, is_failure: Callable[[np.ndarray], np.ndarray]
    ) -> None:
        if not isinstance(repeat, int) or repeat < 1:
            raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
        self.base, self.repeat, self.is_failure = base, repeat, is_failure
        self.name = f"{base.name}x{repeat}"
        self.state_variables, self.input_variables = base.state_variables, base.input_variables
        super().__init__(base.params, base.dt_s * repeat, base.integrator)

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        raise TypeError("use the base plant's derivatives (RepeatPlant.base)")

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = self.check_batch(x, u)
        running = np.ones(len(x), bool)
        for _ in range(self.repeat):
            x = x.copy()
            x[running] = self.base.step(x[running], u[running])
            running &= ~self.is_failure(x)
            if not running.any():
                break
        return x

    def linearize(
        self, x0: np.ndarray, u0: np.ndarray, eps: float = 1e-6
    ) -> tuple[np.ndarray, np.ndarray]:
        return self.base.linearize(x0, u0, eps)


@dataclass(frozen=True)
class BaseStateCost:
    """A cost of the base task evaluated on the base part of extended states."""

    cost: Cost
    n: int
    goal: Box | None

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        return self.cost(state[:, : self.n], action, next_state[:, : self.n], self.goal)


def extend_box(box: Box | None, extra: int) -> Box | None:
    """``box`` with ``extra`` unbounded dimensions appended (``None`` stays ``None``)."""
    if box is None:
        return None
    return Box(box.low + (-np.inf,) * extra, box.high + (np.inf,) * extra, box.angles)


def shift_exogenous(exogenous: Exogenous | None, n: int) -> Exogenous | None:
    """An exogenous update of the first ``n`` state columns, for extended states."""
    if exogenous is None:
        return None
    base = exogenous

    def shifted(x: np.ndarray, t: int, rng: np.random.Generator) -> np.ndarray:
        x = x.copy()
        x[:, :n] = base(x[:, :n], t, rng)
        return x

    return shifted


def extended_task(
    task: Task,
    plant: HistoryPlant,
    *,
    name: str,
    description: str,
    observe: Callable[[np.ndarray], np.ndarray],
    profile: TaskProfile,
) -> Task:
    """``task`` on ``plant``, whose state is ``task``'s plant state with columns appended.

    The starts (boxes, sampler, fixed test starts) and hint states are the task's, lifted by
    ``plant.lift``; the sets are the task's, unbounded in the new columns; the cost and the
    exogenous updates act on the first n columns, the task's plant state. Shared by
    :func:`with_history` and :func:`loopfit.tasks.robustness.with_input_delay`.
    """
    n, extra = task.plant.state_dim, plant.state_dim - task.plant.state_dim

    def starts(rng: np.random.Generator, count: int, test: bool) -> np.ndarray:
        base = task.test_starts if test else task.train_starts
        drawn = (
            task.start_sampler(rng, count, test)
            if task.start_sampler is not None
            else base.sample(rng, count)
        )
        return plant.lift(drawn)

    hints = None if task.hint_states is None else plant.lift(np.asarray(task.hint_states))
    return dataclasses.replace(
        task,
        name=name,
        description=description,
        plant=plant,
        train_starts=extend_box(task.train_starts, extra),
        test_starts=extend_box(task.test_starts, extra),
        working=extend_box(task.working, extra),
        goal=extend_box(task.goal, extra),
        failure_regions=tuple(extend_box(b, extra) for b in task.failure_regions),  # type: ignore[misc]
        cost=BaseStateCost(task.cost, n, task.goal),
        observe=observe,
        hint_states=hints,
        exogenous=shift_exogenous(task.exogenous, n),
        start_sampler=starts,
        fixed_test_starts=(
            None if task.fixed_test_starts is None else plant.lift(task.fixed_test_starts)
        ),
        profile=profile,
    )


def with_history(task: Task, lags: int = 1, input_lags: int = 0, name: str | None = None) -> Task:
    """``task`` observing its last ``lags`` states and ``input_lags`` inputs as well."""
    plant = HistoryPlant(task.plant, lags, input_lags)
    n = task.plant.state_dim
    base_observe = task.observation

    def observe(x: np.ndarray) -> np.ndarray:
        parts = [base_observe(x[:, i * n : (i + 1) * n]) for i in range(lags + 1)]
        return np.concatenate([*parts, x[:, n * (lags + 1) :]], axis=1)

    return extended_task(
        task,
        plant,
        name=name or f"{task.name}+history{lags}-{input_lags}",
        description=f"{task.description} (observing {lags} past state(s), {input_lags} input(s))",
        observe=observe,
        profile=task.profile.without_designs(),  # designed for the plant state, not the history
    )


def with_velocity_estimates(
    task: Task, positions: Sequence[str], lag: int = 1, name: str | None = None
) -> Task:
    """Observe only ``positions`` and their finite-difference velocities over ``lag`` cycles.

    The observation is ``(p_t, (p_t - p_{t-lag}) / (lag dt))`` per named position (of the plant
    state, not of the task's observation); the first cycles of an episode see velocity 0.
    """
    if lag < 1:
        raise ValueError(f"lag must be >= 1, got {lag!r}")
    index = [task.plant.state_index(p) for p in positions]
    if not index:
        raise ValueError("name at least one measured position")
    lagged = with_history(task, lags=lag, name=name or f"{task.name}+velocity{lag}")
    n, dt = task.plant.state_dim, task.plant.dt_s

    def observe(x: np.ndarray) -> np.ndarray:
        now, then = x[:, index], x[:, [lag * n + i for i in index]]
        return np.concatenate([now, (now - then) / (lag * dt)], axis=1)

    return dataclasses.replace(
        lagged,
        description=f"{task.description} (measuring {', '.join(positions)} only)",
        observe=observe,
    )


def with_action_repeat(task: Task, repeat: int, name: str | None = None) -> Task:
    """Decide every ``repeat``-th cycle; episode lengths shrink by the same factor."""
    plant = RepeatPlant(task.plant, repeat, task.is_failure)
    return dataclasses.replace(
        task,
        name=name or f"{task.name}+repeat{repeat}",
        description=f"{task.description} (input held for {repeat} cycles)",
        plant=plant,
        train_cycles=max(1, task.train_cycles // repeat),
        test_cycles=max(1, task.test_cycles // repeat),
        profile=task.profile.without_designs(),  # designed for the base control period
    )


def with_observation_noise(
    task: Task, std: float | tuple[float, ...], name: str | None = None, add: bool = False
) -> Task:
    """``task`` with Gaussian measurement noise of ``std`` on each observed value.

    The noise replaces the task's own observation noise, or with ``add`` adds to it (drawn
    independently after it).
    """
    noise: Noise = GaussianNoise(std)
    if add and task.observation_noise is not None:
        noise = NoiseSum((task.observation_noise, noise))
    return dataclasses.replace(
        task,
        name=name or f"{task.name}+noise",
        observation_noise=noise,
    )
