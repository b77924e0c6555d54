"""A task's profile: what is known about it beside its definition, as plain data.

A task family declares the profile of each task beside its factory (``Task.profile``): the
designed controllers it is compared against and their design settings, the two variables of
its value map and its picture. The tasks layer sits below the controllers, so the profile holds
numbers and names only: designed controllers are named by a *kind* that
:mod:`loopfit.control.designed` maps to a constructor (``"lqr"`` designs from :class:`LQRWeights`),
and a GA-tuned PID is a :class:`PIDPreset` from which :mod:`loopfit.control.presets` builds
the controller.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:
    from loopfit.tasks.base import Task

Picture = Callable[[Any], None]
"""Draws one :class:`loopfit.tasks.picture.Frame` (the canvas, the task, the state, the input)."""


@dataclass(frozen=True, eq=False)
class LQRWeights:
    """How a task's LQR is designed: weights, operating point and linearisation.

    ``Q`` (n, n) weights the state error, ``R`` (m, m) the input; the operating point is the
    origin, or the task's first hint state with ``at_hint_state`` (the set-point of a NoTG task
    whose hint state is its steady state); ``linearisation`` as in
    :func:`loopfit.control.lqr.design_lqr` ("flow": the continuous-time Jacobians discretised
    with a zero-order hold; "step": the Jacobians of the one-cycle map).

    ``coordinates`` T (k, n), if given, makes the LQR regulate z = T (x - x0) instead of the
    state: for a plant with an exogenous state that no input moves (a road height), whose
    equilibrium moves with it, so that the full state cannot be regulated to one point. The
    rows of T must span coordinates that evolve on their own (T A = A_z T); ``Q`` is then
    (k, k), on z.
    """

    Q: np.ndarray
    R: np.ndarray
    at_hint_state: bool = False
    linearisation: Literal["flow", "step"] = "flow"
    coordinates: np.ndarray | None = None

    def __post_init__(self) -> None:
        for label in ("Q", "R"):
            value = np.atleast_2d(np.array(getattr(self, label), dtype=np.float64))
            if value.ndim != 2 or value.shape[0] != value.shape[1]:
                raise ValueError(f"LQR weight {label} must be a square matrix, got {value.shape}")
            value.flags.writeable = False
            object.__setattr__(self, label, value)
        if self.coordinates is not None:
            T = np.atleast_2d(np.array(self.coordinates, dtype=np.float64))
            if T.ndim != 2 or T.shape[0] != self.Q.shape[0]:
                raise ValueError(
                    f"LQR coordinates must be a (k, n) matrix with k = {self.Q.shape[0]} rows, "
                    f"one per row of Q; got {T.shape}"
                )
            T.flags.writeable = False
            object.__setattr__(self, "coordinates", T)
        if self.linearisation not in ("flow", "step"):
            raise ValueError(f"linearisation must be 'flow' or 'step', got {self.linearisation!r}")


@dataclass(frozen=True)
class PIDChannel:
    """One error channel: observation column ``index``, its set-point and how to differentiate."""

    index: int
    setpoint: float = 0.0
    derivative_on: str = "measurement"
    windup: float = np.inf

    def __post_init__(self) -> None:
        if self.derivative_on not in ("measurement", "error"):
            raise ValueError(
                f"derivative_on must be 'measurement' or 'error', got {self.derivative_on!r}"
            )
        if not self.windup > 0:
            raise ValueError(f"windup must be positive (inf: no clamp), got {self.windup!r}")


@dataclass(frozen=True)
class PIDStructure:
    """Everything but the gains of a PID for a task: channels, bias, limits, quantisation.

    ``scale`` maps a GA genome to gains (gains = genome * scale, per (channel, gain));
    ``increment_of`` says that the task integrates its input: the output is the step
    u - obs[increment_of], at most ``max_step`` in magnitude.
    """

    channels: tuple[PIDChannel, ...]
    bias: float = 0.0
    u_min: float = -np.inf
    u_max: float = np.inf
    quantum: float | None = None
    scale: tuple[float, ...] | None = None
    increment_of: int | None = None
    max_step: float = np.inf

    def gains(self, genomes: np.ndarray) -> np.ndarray:
        """Genomes (P, 3C) -> per-episode gains (P, C, 3)."""
        g = np.asarray(genomes, dtype=np.float64)
        scale = np.ones(g.shape[-1]) if self.scale is None else np.asarray(self.scale)
        return (g * scale).reshape(*g.shape[:-1], len(self.channels), 3)

    def as_dict(self) -> dict[str, Any]:
        return {
            "channels": [vars(c) for c in self.channels],
            "bias": self.bias,
            "u_min": self.u_min,
            "u_max": self.u_max,
            "quantum": self.quantum,
            "increment_of": self.increment_of,
            "max_step": self.max_step,
        }


@dataclass(frozen=True)
class PIDPreset:
    """A PID structure with the gains recorded for it: (kp, ki, kd) per channel."""

    structure: PIDStructure
    gains: tuple[tuple[float, float, float], ...]

    def __post_init__(self) -> None:
        gains = tuple(tuple(float(g) for g in row) for row in self.gains)
        if len(gains) != len(self.structure.channels) or any(len(row) != 3 for row in gains):
            raise ValueError(
                f"need (kp, ki, kd) for each of {len(self.structure.channels)} channel(s), "
                f"got {self.gains!r}"
            )
        object.__setattr__(self, "gains", gains)

    def incremental(self, held_column: int, max_step: float) -> PIDPreset:
        """The same PID behind an integrating input: the output is the step from the held
        input (observation column ``held_column``) to the PID's, at most ``max_step``."""
        if self.structure.increment_of is not None:
            raise ValueError("the PID's output is already an increment")
        structure = dataclasses.replace(
            self.structure, increment_of=held_column, max_step=float(max_step)
        )
        return dataclasses.replace(self, structure=structure)


@dataclass(frozen=True)
class TaskProfile:
    """Designed controllers, value-map variables and picture of one task (module doc).

    ``designed`` lists the kinds of designed controllers in the order of a comparison table
    (``"lqr"`` among them exactly when ``lqr`` gives its weights); ``pid`` is the GA-tuned PID
    recorded for the task; ``map_variables`` the two state variables of its value map (default:
    the first two); ``picture`` draws one frame of its plant (``None``: no picture).

    For the robustness variants (:mod:`loopfit.tasks.robustness`): ``main_parameter`` names the
    plant parameter (a field of ``Plant.parameters``) that a parameter change varies, the
    plant's main mass or gain; ``observation_ranges`` gives the range (max - min, in the
    variable's unit) of each observed column, which scales the sensor noise; 0 marks a column
    that is not measured (the controller's own held input), so it gets no noise. Without
    ranges, a task that observes its plant state takes the widths of its working set.
    """

    designed: tuple[str, ...] = ()
    lqr: LQRWeights | None = None
    pid: PIDPreset | None = None
    map_variables: tuple[str, str] | None = None
    picture: Picture | None = None
    main_parameter: str | None = None
    observation_ranges: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.observation_ranges is not None:
            ranges = tuple(float(r) for r in np.atleast_1d(self.observation_ranges))
            if not ranges or not all(np.isfinite(r) and r >= 0 for r in ranges):
                raise ValueError(
                    "observation_ranges must be finite numbers >= 0, one per observed column; "
                    f"got {self.observation_ranges!r}"
                )
            object.__setattr__(self, "observation_ranges", ranges)
        object.__setattr__(self, "designed", tuple(self.designed))
        if len(set(self.designed)) != len(self.designed):
            raise ValueError(f"designed controller kinds repeat: {self.designed}")
        if ("lqr" in self.designed) != (self.lqr is not None):
            raise ValueError(
                "a profile lists the designed kind 'lqr' exactly when it gives LQR weights; "
                f"got designed={self.designed}, lqr={'set' if self.lqr else 'None'}"
            )

    def value_map(self, state_names: Sequence[str]) -> tuple[str, str] | None:
        """The value map's two variables among ``state_names``; ``None`` for one state."""
        chosen = self.map_variables
        if chosen is not None and all(v in state_names for v in chosen):
            return chosen
        return (state_names[0], state_names[1]) if len(state_names) >= 2 else None

    def without_designs(self) -> TaskProfile:
        """Only the picture, the map variables and the main parameter: the profile of a task
        whose plant or observation a transformation changed, so that no design (and no range of
        the observed columns) applies as it stands; the wrapped plant's parameters stay."""
        return TaskProfile(
            map_variables=self.map_variables,
            picture=self.picture,
            main_parameter=self.main_parameter,
        )


def profile_problems(task: Task) -> list[str]:
    """What does not fit between ``task`` and its profile (empty when all is consistent).

    The map variables must be state variables of the plant, the LQR weights must match the
    state and input dimensions (and a design at the hint state needs one), the PID's channel
    and held-input columns must lie in the observation, a PID drives one input, the main
    parameter is one of the plant's and there is one observation range per observed column
    (with LQR coordinates, Q matches their number and they act on the plant's state).
    """
    profile, plant = task.profile, task.plant
    found = []
    names = plant.state_names
    if profile.map_variables is not None:
        missing = [v for v in profile.map_variables if v not in names]
        if missing or len(profile.map_variables) != 2:
            found.append(f"map variables {profile.map_variables} not two of {names}")
    if profile.lqr is not None:
        n, m = plant.state_dim, plant.input_dim
        T = profile.lqr.coordinates
        k = n if T is None else T.shape[0]
        if profile.lqr.Q.shape != (k, k) or profile.lqr.R.shape != (m, m):
            found.append(
                f"LQR weights Q {profile.lqr.Q.shape}, R {profile.lqr.R.shape}; the plant needs "
                f"({k}, {k}) and ({m}, {m})"
            )
        if T is not None and T.shape[1] != n:
            found.append(f"LQR coordinates {T.shape}; the plant's state needs ({k}, {n})")
        if profile.lqr.at_hint_state and task.hint_states is None:
            found.append("LQR at the hint state, but the task has no hint state")
    if profile.pid is not None:
        columns = task.observation(task.test_start_states(1, seed=0)).shape[1]
        structure = profile.pid.structure
        used = [c.index for c in structure.channels]
        if structure.increment_of is not None:
            used.append(structure.increment_of)
        if any(not 0 <= i < columns for i in used):
            found.append(f"PID columns {used} outside the observation's {columns}")
        if plant.input_dim != 1:
            found.append(f"a PID drives one input; the plant has {plant.input_dim}")
    if profile.main_parameter is not None and profile.main_parameter not in (plant.parameter_names):
        found.append(
            f"main parameter {profile.main_parameter!r} not one of plant {plant.name!r}'s "
            f"parameters {plant.parameter_names}"
        )
    if profile.observation_ranges is not None:
        columns = task.observation(task.test_start_states(1, seed=0)).shape[1]
        if len(profile.observation_ranges) != columns:
            found.append(
                f"{len(profile.observation_ranges)} observation ranges for an observation of "
                f"{columns} columns"
            )
    if profile.picture is not None and not callable(profile.picture):
        found.append(f"picture {profile.picture!r} is not callable")
    return found
