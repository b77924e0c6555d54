"""Robustness variants of a task: the same task with a changed plant, noisy sensors or a delay.

A controller (learned or designed for the nominal task) is judged on how its quality holds up
when the plant is not quite the one it was made for. Each transformation keeps the task's
starts (the same test set, seed and fixed starts), costs, goal and failure sets and what the
controller observes, so one controller runs unchanged on the nominal task and on every variant:

* :func:`with_parameter_change` multiplies one plant parameter by a factor (``+-30 %`` of the
  plant's main mass or gain, :attr:`~loopfit.tasks.profile.TaskProfile.main_parameter`);
* :func:`with_sensor_noise` adds Gaussian noise of a fraction of each observed variable's range
  (:func:`observation_ranges`) to what the controller sees, on top of the task's own;
* :func:`with_input_delay` makes the plant apply the input chosen ``cycles`` cycles earlier;
* :func:`robustness_variants` gives the standard four (parameter +-30 %, noise 1 %, a delay of
  one cycle), labelled, for a quality table.

Designed controllers
--------------------
Build the designed controllers on the *nominal* task and run them on the variants: that is the
robustness test (a design that knew the change would not be the same controller). The parameter
and noise variants keep the task's profile, so designs built on them are possible too, but they
are designed for the changed plant (an LQR re-linearised with the changed mass). The delayed
task keeps the PID (it acts on the observation only) and drops the state-feedback designs,
which are built from the plant and its state, and the delayed plant's state holds the queue.

Input delay
-----------
The delayed plant's state is ``[x | u_{t-1} | ... | u_{t-d}]`` (:class:`DelayPlant`, a
:class:`~loopfit.tasks.markov.HistoryPlant` of the inputs, built like
:func:`~loopfit.tasks.markov.with_history`), so stored transitions stay Markov; observation,
costs, goal and failure tests read ``x`` alone. At an episode's start the queue holds a
neutral input: the median of the task's action set per input (0 for every symmetric action
set, the hover pwm 121 for the quadrotor, 12 V for the maglev's 0..24 V), clipped into the
input bounds; ``start_input`` overrides it. Costs charge the input the controller chose in the
cycle it chose it (as with input noise, transitions keep the chosen input).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from loopfit.plants.base import Plant
from loopfit.tasks.base import Task
from loopfit.tasks.markov import HistoryPlant, extended_task, with_observation_noise

__all__ = [
    "DelayPlant",
    "neutral_input",
    "observation_ranges",
    "robustness_variants",
    "with_input_delay",
    "with_parameter_change",
    "with_sensor_noise",
]


def _positive_number(value: Any, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ValueError(f"{label} must be a positive number, got {value!r}")
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{label} must be a positive number, got {value!r}")
    return float(value)


def _scaled(value: Any, factor: float, parameter: str, plant: Plant) -> Any:
    """``value * factor`` for a number or a matrix of numbers (nested tuples), same type."""
    not_a_number = f"parameter {parameter!r} of plant {plant.name!r} is not a number: {value!r}"
    if isinstance(value, bool | str):
        raise ValueError(not_a_number)
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(not_a_number) from None
    scaled = array * factor
    if scaled.ndim == 0:
        return float(scaled)

    def as_tuples(a: np.ndarray) -> Any:
        return tuple(as_tuples(row) for row in a) if a.ndim > 1 else tuple(float(v) for v in a)

    return as_tuples(scaled)


def _rebound(part: Any, old: Plant, new: Plant) -> Any:
    """``part`` (an observation, cost, ...) with dataclass fields that hold ``old`` set to
    ``new``: an observation computed from the plant (the quadrotor's acceleration) must be
    computed from the changed plant, as a real sensor would measure it."""
    if not dataclasses.is_dataclass(part) or isinstance(part, type):
        return part
    fields = {f.name: new for f in dataclasses.fields(part) if getattr(part, f.name) is old}
    return dataclasses.replace(part, **fields) if fields else part


def _percent(factor: float) -> str:
    return f"{(factor - 1.0) * 100.0:+.4g} %"


def with_parameter_change(
    task: Task, factor: float, parameter: str | None = None, name: str | None = None
) -> Task:
    """``task`` with plant parameter ``parameter`` multiplied by ``factor`` (1.3: +30 %).

    ``parameter`` is a field of ``task.plant.parameters`` (a matrix such as a linear plant's
    ``B`` is scaled as a whole); ``None`` takes the profile's
    :attr:`~loopfit.tasks.profile.TaskProfile.main_parameter`. Everything else is the task's:
    starts, sets, costs, observation, profile. Dataclass observations, costs and exogenous
    updates that hold the plant are given the changed one; a closure over the plant (an
    observation stacked by :func:`~loopfit.tasks.markov.with_history` around one) keeps the
    nominal plant, so change the parameter before such transformations.
    """
    factor = _positive_number(factor, "the parameter factor")
    plant = task.plant
    names = plant.parameter_names
    if parameter is None:
        parameter = task.profile.main_parameter
        if parameter is None:
            raise ValueError(
                f"task {task.name!r} names no main parameter (TaskProfile.main_parameter); "
                f"name one of plant {plant.name!r}'s: {', '.join(names) or 'none'}"
            )
    if parameter not in names:
        raise ValueError(
            f"plant {plant.name!r} has no parameter {parameter!r}; "
            f"valid: {', '.join(names) or 'none'}"
        )
    value = _scaled(getattr(plant.parameters, parameter), factor, parameter, plant)
    changed = plant.with_parameters(**{parameter: value})
    return dataclasses.replace(
        task,
        name=name or f"{task.name}+{parameter}x{factor:g}",
        description=f"{task.description} ({parameter} {_percent(factor)})",
        plant=changed,
        observe=_rebound(task.observe, plant, changed),
        cost=_rebound(task.cost, plant, changed),
        exogenous=_rebound(task.exogenous, plant, changed),
    )


def observation_ranges(task: Task) -> tuple[float, ...]:
    """The range (max - min) of each observed column of ``task``.

    The profile's :attr:`~loopfit.tasks.profile.TaskProfile.observation_ranges`, or, for a task
    that observes its plant state, the widths of its working set; a ValueError where neither
    gives every column a finite range.
    """
    columns = task.observation(task.test_start_states(1, seed=0)).shape[1]
    declared = task.profile.observation_ranges
    if declared is not None:
        if len(declared) != columns:
            raise ValueError(
                f"task {task.name!r}: its profile gives {len(declared)} observation ranges for "
                f"{columns} observed columns"
            )
        return declared
    if task.observe is not None:
        raise ValueError(
            f"task {task.name!r} observes something other than its plant state and its profile "
            "declares no observation_ranges (TaskProfile.observation_ranges, one per column)"
        )
    widths = np.asarray(task.working.high) - np.asarray(task.working.low)
    names = task.plant.state_names
    unbounded = [v for v, w in zip(names, widths, strict=True) if not np.isfinite(w)]
    if unbounded:
        raise ValueError(
            f"task {task.name!r}: no range for {', '.join(unbounded)} (unbounded in the working "
            "set); declare TaskProfile.observation_ranges, one per observed column"
        )
    return tuple(float(w) for w in widths)


def with_sensor_noise(task: Task, fraction: float = 0.01, name: str | None = None) -> Task:
    """``task`` with Gaussian sensor noise of std ``fraction`` x range on each observed column.

    The ranges are :func:`observation_ranges`; the noise adds to the task's own observation
    noise (:func:`~loopfit.tasks.markov.with_observation_noise` with ``add``) and, like it,
    perturbs only what the controller sees, not the states stored in transitions.
    """
    fraction = _positive_number(fraction, "the noise fraction")
    std = tuple(fraction * r for r in observation_ranges(task))
    noisy = with_observation_noise(
        task, std, name=name or f"{task.name}+sensor-noise{fraction:g}", add=True
    )
    return dataclasses.replace(
        noisy,
        description=f"{task.description} (sensor noise {fraction * 100:g} % of each range)",
    )


class DelayPlant(HistoryPlant):
    """``base`` applying the input chosen ``cycles`` control cycles earlier.

    State ``[x | u_{t-1} | ... | u_{t-d}]`` (the pending inputs, newest first, named as a
    :class:`~loopfit.tasks.markov.HistoryPlant`'s ``<input>_prev<i>``); a step applies
    ``u_{t-d}`` to ``x`` and pushes the new input into the queue.
    """

    def __init__(self, base: Plant, cycles: int, start_input: np.ndarray | Sequence[float]) -> None:
        if isinstance(cycles, bool) or not isinstance(cycles, int | np.integer) or cycles < 1:
            raise ValueError(f"the input delay must be an integer >= 1 cycles, got {cycles!r}")
        super().__init__(base, 0, int(cycles), start_input)
        self.cycles = int(cycles)
        self.name = f"{base.name}+delay{self.cycles}"

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = self.check_batch(x, u)
        n, m = self.base.state_dim, self.base.input_dim
        queue = x[:, n:]
        current = self.base.step(x[:, :n], queue[:, -m:])
        return np.concatenate([current, u, queue[:, :-m]], axis=1)


def neutral_input(task: Task) -> np.ndarray:
    """The median of the task's action set per input, clipped into its input bounds (m,)."""
    bounds = task.input_bounds
    assert bounds is not None  # set by Task.__post_init__
    return np.clip(np.median(task.actions, axis=0), bounds.low, bounds.high)


def with_input_delay(
    task: Task,
    cycles: int = 1,
    name: str | None = None,
    start_input: float | Sequence[float] | None = None,
) -> Task:
    """``task`` whose plant applies the input chosen ``cycles`` control cycles earlier.

    The queue of pending inputs joins the state (:class:`DelayPlant`); the observation, costs,
    goal and failure tests are the task's on the plant state. Episodes start with the queue
    full of ``start_input`` (default :func:`neutral_input`, see the module docstring). The
    profile keeps the PID, the picture, the map variables, the main parameter and the
    observation ranges, and drops the designs built from the plant state.
    """
    m, n = task.plant.input_dim, task.plant.state_dim
    start = (
        neutral_input(task)
        if start_input is None
        else np.broadcast_to(np.asarray(start_input, dtype=np.float64), (m,))
    )
    plant = DelayPlant(task.plant, cycles, start)
    base_observe = task.observation

    def observe(x: np.ndarray) -> np.ndarray:
        return base_observe(x[:, :n])

    plural = "s" if plant.cycles > 1 else ""
    return extended_task(
        task,
        plant,
        name=name or f"{task.name}+delay{plant.cycles}",
        description=f"{task.description} (input delayed {plant.cycles} cycle{plural})",
        observe=observe,
        # the PID acts on the observation, which is the task's; designs read the plant state
        profile=dataclasses.replace(task.profile, designed=(), lqr=None),
    )


def robustness_variants(
    task: Task, change: float = 0.3, noise: float = 0.01, delay: int = 1
) -> dict[str, Task]:
    """The standard robustness variants of ``task``, by label, for a quality table.

    ``"<main parameter> +30 %"`` and ``"... -30 %"`` (:func:`with_parameter_change` by
    1 +- ``change``), ``"noise 1 %"`` (:func:`with_sensor_noise` of ``noise``) and
    ``"delay 1 cycle"`` (:func:`with_input_delay` by ``delay``). Raises where the task names no
    main parameter or has no observation ranges, rather than leave a row out.
    """
    change = _positive_number(change, "the parameter change")
    if change >= 1:
        raise ValueError(f"the parameter change must lie in (0, 1), got {change!r}")
    parameter = task.profile.main_parameter
    if parameter is None:
        raise ValueError(
            f"task {task.name!r} names no main parameter (TaskProfile.main_parameter) to vary"
        )
    variants = {}
    for factor in (1.0 + change, 1.0 - change):
        variants[f"{parameter} {_percent(factor)}"] = with_parameter_change(task, factor)
    variants[f"noise {noise * 100:g} %"] = with_sensor_noise(task, noise)
    variants[f"delay {delay} cycle{'s' if delay != 1 else ''}"] = with_input_delay(task, delay)
    return variants
