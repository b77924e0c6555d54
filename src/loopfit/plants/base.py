"""Plants: pure, batched dynamics of a physical system and fixed-step integrators.

A plant is the physical system alone (state, input, dynamics). What the controller must achieve
lives in a :class:`loopfit.tasks.Task`. Plants are pure: ``derivatives(x, u, params)`` maps a
batch of states ``x`` of shape ``(B, n)`` and inputs ``u`` of shape ``(B, m)`` to the time
derivatives ``dx/dt`` of shape ``(B, n)``; parameters are a frozen dataclass so a variant is one
``dataclasses.replace`` away (the gymnax convention): :meth:`Plant.with_parameters` gives the
plant with some of them changed (a plant variant for robustness tests).

A plant that wraps another (a history, a delay, an integrating input, an action repeat) keeps
it as ``base``; its parameters are the base plant's, and changing them rebuilds the wrapper on
the changed base plant.
"""

from __future__ import annotations

import copy
import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

DerivativesFn = Callable[[np.ndarray, np.ndarray, Any], np.ndarray]


@dataclass(frozen=True)
class Variable:
    """A named scalar quantity with its unit, e.g. ``Variable("theta", "rad", "pole angle")``."""

    name: str
    unit: str
    description: str = ""


def rk4_step(
    derivatives: DerivativesFn,
    x: np.ndarray,
    u: np.ndarray,
    params: Any,
    dt_s: float,
    substeps: int,
) -> np.ndarray:
    """Classic fourth-order Runge-Kutta over ``dt_s`` in ``substeps`` equal steps, u held.

    The input is held constant over the control cycle (zero-order hold), as CLS^2 does.
    """
    h = dt_s / substeps
    s = x
    for _ in range(substeps):
        k1 = derivatives(s, u, params)
        k2 = derivatives(s + 0.5 * h * k1, u, params)
        k3 = derivatives(s + 0.5 * h * k2, u, params)
        k4 = derivatives(s + h * k3, u, params)
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return s


def euler_step(
    derivatives: DerivativesFn,
    x: np.ndarray,
    u: np.ndarray,
    params: Any,
    dt_s: float,
    substeps: int,
) -> np.ndarray:
    """Explicit Euler over ``dt_s`` in ``substeps`` equal steps (Gymnasium's classic control)."""
    h = dt_s / substeps
    s = x
    for _ in range(substeps):
        s = s + h * derivatives(s, u, params)
    return s


IntegratorName = Literal["rk4", "euler"]
_INTEGRATORS: dict[str, Callable[..., np.ndarray]] = {"rk4": rk4_step, "euler": euler_step}


@dataclass(frozen=True)
class Integrator:
    """A fixed-step integration scheme: ``method`` ('rk4' or 'euler') with ``substeps`` >= 1."""

    method: IntegratorName = "rk4"
    substeps: int = 10

    def __post_init__(self) -> None:
        if self.method not in _INTEGRATORS:
            raise ValueError(
                f"unknown integrator {self.method!r}; valid: {', '.join(sorted(_INTEGRATORS))}"
            )
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps!r}")

    def step(
        self, derivatives: DerivativesFn, x: np.ndarray, u: np.ndarray, params: Any, dt_s: float
    ) -> np.ndarray:
        return _INTEGRATORS[self.method](derivatives, x, u, params, dt_s, self.substeps)


class Plant(ABC):
    """A continuous-time plant sampled at a fixed control period.

    Subclasses set :attr:`name`, :attr:`state_variables`, :attr:`input_variables` and implement
    :meth:`derivatives`. ``params`` is a frozen dataclass instance; ``dt_s`` is the control
    period in seconds; ``integrator`` says how one period is integrated.
    """

    name: str
    state_variables: tuple[Variable, ...]
    input_variables: tuple[Variable, ...]

    def __init__(self, params: Any, dt_s: float, integrator: Integrator) -> None:
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        self.params = params
        self.dt_s = float(dt_s)
        self.integrator = integrator

    @property
    def state_dim(self) -> int:
        return len(self.state_variables)

    @property
    def input_dim(self) -> int:
        return len(self.input_variables)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.state_variables)

    def state_index(self, name: str) -> int:
        """Index of the state variable called ``name``."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(
                f"plant {self.name!r} has no state variable {name!r}; "
                f"valid: {', '.join(self.state_names)}"
            ) from None

    # -- named parameters -------------------------------------------------------------------
    @property
    def parameters(self) -> Any:
        """The frozen dataclass of named physical parameters (``params``, a wrapper's base
        plant's, or what a plant derives ``params`` from, e.g. the bus suspension's masses)."""
        base = getattr(self, "base", None)
        return base.parameters if isinstance(base, Plant) else self.params

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the fields of :attr:`parameters` (empty for a plant without named ones)."""
        parameters = self.parameters
        if not dataclasses.is_dataclass(parameters) or isinstance(parameters, type):
            return ()
        return tuple(f.name for f in dataclasses.fields(parameters))

    def with_parameters(self, **values: Any) -> Plant:
        """This plant (same period, integrator and variables) with the named parameters replaced.

        A copy whose ``params`` is ``dataclasses.replace(params, **values)`` (validated by the
        parameter dataclass); a wrapper is rebuilt on its base plant's ``with_parameters``.
        Subclasses that derive ``params`` from other parameters override it. Anything a step
        computes from the parameters must therefore be read from ``params`` at step time.
        """
        plant = copy.copy(self)
        base = getattr(self, "base", None)
        if isinstance(base, Plant):
            plant.base = base.with_parameters(**values)  # type: ignore[attr-defined]
            plant.params = plant.base.params  # type: ignore[attr-defined]
        else:
            plant.params = replace_parameters(self, self.params, values)
        return plant

    @staticmethod
    @abstractmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        """Time derivative of a batch of states ``x`` (B, n) under inputs ``u`` (B, m)."""

    def is_plain_batch(self, x: np.ndarray, u: np.ndarray) -> bool:
        """True when ``x`` (B, n) and ``u`` (B, m) are float64 ndarrays, C-contiguous and
        writeable: what a compiled step kernel takes as it is, without :meth:`check_batch`."""
        return (
            type(x) is np.ndarray
            and type(u) is np.ndarray
            and x.dtype == np.float64
            and u.dtype == np.float64
            and x.ndim == 2
            and x.shape[1] == self.state_dim
            and u.shape == (x.shape[0], self.input_dim)
            and x.flags.c_contiguous
            and x.flags.writeable
            and u.flags.c_contiguous
            and u.flags.writeable
        )

    def check_batch(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Validate and convert a state batch (B, n) and input batch (B, m) to float64."""
        x = np.asarray(x, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.state_dim:
            raise ValueError(
                f"{self.name}: states must have shape (B, {self.state_dim}) "
                f"({', '.join(self.state_names)}), got {x.shape}"
            )
        if u.ndim == 1 and self.input_dim == 1:
            u = u[:, None]
        if u.shape != (x.shape[0], self.input_dim):
            raise ValueError(
                f"{self.name}: inputs must have shape ({x.shape[0]}, {self.input_dim}), "
                f"got {u.shape}"
            )
        return x, u

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States after one control period ``dt_s`` from ``x`` (B, n) under held input ``u``."""
        x, u = self.check_batch(x, u)
        return self.integrator.step(self.derivatives, x, u, self.params, self.dt_s)

    def linearize(
        self, x0: np.ndarray, u0: np.ndarray, eps: float = 1e-6
    ) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians A = df/dx, B = df/du at (x0, u0) by central differences."""
        x0 = np.asarray(x0, dtype=np.float64).reshape(1, self.state_dim)
        u0 = np.asarray(u0, dtype=np.float64).reshape(1, self.input_dim)
        n, m = self.state_dim, self.input_dim
        ex = np.eye(n) * eps
        eu = np.eye(m) * eps
        fxp = self.derivatives(x0 + ex, np.repeat(u0, n, 0), self.params)
        fxm = self.derivatives(x0 - ex, np.repeat(u0, n, 0), self.params)
        fup = self.derivatives(np.repeat(x0, m, 0), u0 + eu, self.params)
        fum = self.derivatives(np.repeat(x0, m, 0), u0 - eu, self.params)
        A = ((fxp - fxm) / (2 * eps)).T
        B = ((fup - fum) / (2 * eps)).T
        return A, B

    def linearize_step(
        self, x0: np.ndarray, u0: np.ndarray, eps: float = 1e-6
    ) -> tuple[np.ndarray, np.ndarray]:
        """Discrete-time Jacobians Ad = dx+/dx, Bd = dx+/du of :meth:`step` at (x0, u0).

        Central differences of the one-cycle map itself, so inputs that act as jumps at the
        start of a cycle (an integrating input such as the CSTR's heating increment, whose flow
        Jacobian :meth:`linearize` finds zero) are linearised as the controller sees them.
        """
        x0 = np.asarray(x0, dtype=np.float64).reshape(1, self.state_dim)
        u0 = np.asarray(u0, dtype=np.float64).reshape(1, self.input_dim)
        n, m = self.state_dim, self.input_dim
        ex = np.eye(n) * eps
        eu = np.eye(m) * eps
        uu = np.repeat(u0, n, 0)
        xx = np.repeat(x0, m, 0)
        Ad = ((self.step(x0 + ex, uu) - self.step(x0 - ex, uu)) / (2 * eps)).T
        Bd = ((self.step(xx, u0 + eu) - self.step(xx, u0 - eu)) / (2 * eps)).T
        return Ad, Bd


def replace_parameters(plant: Plant, parameters: Any, values: dict[str, Any]) -> Any:
    """``dataclasses.replace(parameters, **values)``, with one-line errors for unknown names."""
    names = plant.parameter_names
    if not names:
        raise ValueError(f"plant {plant.name!r} has no named parameters to change")
    unknown = [key for key in values if key not in names]
    if unknown:
        raise ValueError(
            f"plant {plant.name!r} has no parameter {unknown[0]!r}; valid: {', '.join(names)}"
        )
    return dataclasses.replace(parameters, **values)
