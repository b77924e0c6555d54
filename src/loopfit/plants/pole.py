"""The pole: an inverted pendulum on a cart, the cart's motion left out (Lagoudakis & Parr 2003).

Description
    A pole hinged on a cart that a horizontal force pushes; only the pole's angle and angular
    velocity are modelled (the cart may run freely, there is no track). This is the inverted
    pendulum of Wang, Tanaka & Griffin (1996) as used by Lagoudakis & Parr (2003) "Least-Squares
    Policy Iteration" (JMLR 4, sect. 5.1, "LP03" below) and, with the same numbers, by Riedmiller
    (2005) "Neural Fitted Q Iteration" (ECML, sect. 3.1, "NFQ 2005") for its pole-balancing
    (avoidance) benchmark. The pole is a uniform rod of length ``2 l`` (``l`` is the distance from
    the hinge to the centre of mass, hence the 4l/3 of a rod's inertia about its end).

State (SI units)
    ``theta`` pole angle from upright [rad], ``theta_dot`` pole angular velocity [rad/s].

Input
    ``force`` on the cart [N]. A positive force *decreases* theta_ddot (it pushes the cart under
    a pole that leans towards -theta). LP03's actions are -50, 0, +50 N with U[-10, 10] N noise
    added to the chosen force every cycle; the noise belongs to the task
    (:data:`loopfit.tasks.pole`, ``Task.input_noise``), not to the plant.

Dynamics
    alpha      = 1 / (m + M)
    theta_ddot = (g sin(theta) - alpha m l theta_dot^2 sin(2 theta) / 2 - alpha cos(theta) u)
                 / (4 l / 3 - alpha m l cos^2(theta))

    (LP03 sect. 5.1.) The input is held over the control cycle.

Parameters
    m = 2.0 kg pole mass, M = 8.0 kg cart mass, l = 0.5 m, g = 9.8 m/s^2, dt = 0.1 s
    (LP03 sect. 5.1; NFQ 2005 sect. 3.1). LP03 integrates with an ODE solver;
    the default here is RK4 with 10 substeps (h = 0.01 s), within 1e-7 rad of a 1000-substep RK4
    over one cycle (tests/plants/test_pole.py).

Integration speed
    :meth:`Pole.step` runs RK4 and Euler in a compiled, auto-vectorised numba kernel
    (:mod:`loopfit.plants._pole_kernel`, with the cart-pole kernel's sin/cos), which agrees with
    the generic numpy integration of :mod:`loopfit.plants.base` to 1e-12 (rtol and atol,
    tests/plants/test_pole.py), large and non-finite angles included. Measured on a loaded 2-core
    AMD EPYC (AVX2): one cycle of 1000 states ~0.7 ms instead of 7-14 ms, of one state ~15 us
    instead of ~2.7 ms; ``evaluate`` on ``pole-balance`` (1000 episodes x 3000 cycles) ~3 s
    instead of ~21 s. A subclass that overrides :meth:`Pole.derivatives` keeps the generic
    integration.

Tasks
    ``pole-balance`` (:mod:`loopfit.tasks.pole`): avoidance, failure abs(theta) > pi/2.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields

import numpy as np

from loopfit.plants import _pole_kernel
from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class PoleParams:
    """Physical parameters of the LP03 inverted pendulum (SI units)."""

    gravity_m_s2: float = 9.8
    mass_pole_kg: float = 2.0
    mass_cart_kg: float = 8.0
    length_m: float = 0.5

    def __post_init__(self) -> None:
        for f, value in zip(fields(self), astuple(self), strict=True):
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(
                    f"PoleParams.{f.name} must be a positive finite number, got {value!r}"
                )

    @property
    def alpha_1_kg(self) -> float:
        """alpha = 1 / (m + M) [1/kg]."""
        return 1.0 / (self.mass_pole_kg + self.mass_cart_kg)


class Pole(Plant):
    """LP03 inverted pendulum; see the module docstring for equations, units and sources."""

    name = "pole"
    state_variables = (
        Variable("theta", "rad", "pole angle from upright"),
        Variable("theta_dot", "rad/s", "pole angular velocity"),
    )
    input_variables = (
        Variable("force", "N", "horizontal force on the cart; positive decreases theta_ddot"),
    )

    def __init__(
        self,
        params: PoleParams | None = None,
        dt_s: float = 0.1,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or PoleParams(), dt_s, integrator or Integrator("rk4", 10))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: PoleParams) -> np.ndarray:
        g, m, l = params.gravity_m_s2, params.mass_pole_kg, params.length_m
        alpha = params.alpha_1_kg
        theta, theta_dot = x[:, 0], x[:, 1]
        sin, cos = np.sin(theta), np.cos(theta)
        numerator = (
            g * sin
            - alpha * m * l * theta_dot**2 * np.sin(2.0 * theta) / 2.0
            - alpha * cos * u[:, 0]
        )
        theta_acc = numerator / (4.0 * l / 3.0 - alpha * m * l * cos**2)
        return np.stack([theta_dot, theta_acc], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States after one control period ``dt_s`` from ``x`` (B, 2) under held input ``u``.

        Same result as :meth:`Plant.step` (the generic numpy RK4/Euler over
        :meth:`derivatives`, to 1e-12), computed by the compiled kernel
        :mod:`loopfit.plants._pole_kernel`; inputs are validated as there.
        """
        method = self.integrator.method
        if type(self).derivatives is not Pole.derivatives or method not in ("rk4", "euler"):
            return super().step(x, u)  # other dynamics or scheme: the generic integration
        p = self.params
        args = (
            float(p.gravity_m_s2),
            float(p.mass_pole_kg),
            float(p.mass_cart_kg),
            float(p.length_m),
            self.dt_s,
            self.integrator.substeps,
            method == "rk4",
        )
        if self.is_plain_batch(x, u):
            # the common case, validated above: straight to the compiled loop (batch-1 speed);
            # one array layout only, as each layout would cost a numba compilation
            return _pole_kernel._pole_step_jit(x, u.reshape(-1), *args)
        x, u = self.check_batch(x, u)
        return _pole_kernel._pole_step_jit(
            np.require(x, requirements=("C", "W")), np.require(u[:, 0], requirements=("C", "W")),
            *args,
        )  # fmt: skip
