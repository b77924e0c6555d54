"""Underwater vehicle: the surge speed of a vehicle with nonlinear drag, mass and thrust.

Description
    The benchmark of Hafner & Riedmiller (2011) "Reinforcement learning in feedback control:
    challenges and benchmarks from technical process control" (Machine Learning 84), as
    implemented in ReLe (github AIRLab-POLIMI/ReLe, ``UnderwaterVehicle``): one velocity state
    whose drag coefficient and effective mass depend on the speed, and a thruster whose
    efficiency drops when the commanded thrust is far from the drag.

State (SI units)
    ``v`` surge velocity [m/s].

Input
    ``u`` thrust [N], in [-30, 30] (ReLe ``thrustRange``).

Dynamics
    v_dot = (u k - c v abs(v)) / m
    c = 1.2 + 0.2 sin(abs(v))            drag coefficient
    m = 3 + 1.5 sin(abs(v))              effective mass [kg]
    k = 0.5 - 0.5 tanh(0.1 (abs(c v abs(v) - u) - 30))   thruster efficiency, in (0, 1)
    A steady state v* needs u k = c v* abs(v*); at v* = 4 m/s, c = 1.0486, c v*^2 = 16.78 N and
    the holding thrust solves u k(u) = 16.78 N: u = 16.82 N
    (:meth:`UnderwaterVehicle.holding_thrust`).

Parameters
    The constants of the equations above and dt = 0.03 s (Hafner & Riedmiller
    2011; ReLe ``UWVSettings``). ReLe integrates with an adaptive Runge-Kutta stepper
    (tolerance 1e-6); here RK4 with 10 substeps: within 1e-12 m/s of a fine integration away
    from v = 0, within about 1e-5 m/s on a step that crosses v = 0 (sin(abs(v)) has a kink
    there, which lowers the order of any fixed-step scheme).

Tasks/Costs
    ``underwater-vehicle`` (loopfit.tasks.underwater_vehicle): reach v = 4 +- 0.3 m/s and hold
    it, minimum-time cost C = 0.01 (ReLe), NoTG.

Start
    v uniform in [-5, 5] m/s (ReLe ``velocityRange``).

End
    No failure; episodes end at the time limit (ReLe horizon 800 cycles).

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np
from scipy.optimize import brentq

from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class UnderwaterVehicleParams:
    """Constants of the underwater vehicle model (Hafner & Riedmiller 2011; ReLe).

    Drag c = drag_base + drag_amplitude sin(abs(v)); mass m = mass_base_kg + mass_amplitude_kg
    sin(abs(v)); thruster efficiency k = 0.5 - 0.5 tanh(efficiency_slope (abs(c v abs(v) - u)
    - efficiency_threshold_n)).
    """

    drag_base: float = 1.2
    drag_amplitude: float = 0.2
    mass_base_kg: float = 3.0
    mass_amplitude_kg: float = 1.5
    efficiency_slope: float = 0.1
    efficiency_threshold_n: float = 30.0

    def __post_init__(self) -> None:
        values = dict(zip(self.__dataclass_fields__, astuple(self), strict=True))
        for name, value in values.items():
            if not np.isfinite(value):
                raise ValueError(
                    f"UnderwaterVehicleParams.{name} must be a finite number, got {value!r}"
                )
        for name in ("drag_base", "mass_base_kg", "efficiency_slope"):
            if not values[name] > 0:
                raise ValueError(
                    f"UnderwaterVehicleParams.{name} must be positive, got {values[name]!r}"
                )
        if not 0 <= values["drag_amplitude"] < values["drag_base"]:
            raise ValueError(
                "UnderwaterVehicleParams.drag_amplitude must lie in [0, drag_base) so that the "
                f"drag stays positive, got {values['drag_amplitude']!r}"
            )
        if not 0 <= values["mass_amplitude_kg"] < values["mass_base_kg"]:
            raise ValueError(
                "UnderwaterVehicleParams.mass_amplitude_kg must lie in [0, mass_base_kg) so "
                f"that the mass stays positive, got {values['mass_amplitude_kg']!r}"
            )


class UnderwaterVehicle(Plant):
    """Underwater vehicle plant; see the module docstring for equations, units and sources."""

    name = "underwater_vehicle"
    state_variables = (Variable("v", "m/s", "surge velocity"),)
    input_variables = (Variable("u", "N", "thrust"),)

    def __init__(
        self,
        params: UnderwaterVehicleParams | None = None,
        dt_s: float = 0.03,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(
            params or UnderwaterVehicleParams(), dt_s, integrator or Integrator("rk4", 10)
        )

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: UnderwaterVehicleParams) -> np.ndarray:
        v, thrust = x[:, 0], u[:, 0]
        speed = np.abs(v)
        drag = (params.drag_base + params.drag_amplitude * np.sin(speed)) * v * speed
        mass = params.mass_base_kg + params.mass_amplitude_kg * np.sin(speed)
        efficiency = 0.5 - 0.5 * np.tanh(
            params.efficiency_slope * (np.abs(drag - thrust) - params.efficiency_threshold_n)
        )
        return ((thrust * efficiency - drag) / mass)[:, None]

    def holding_thrust(self, v: float) -> float:
        """The thrust u with u k(u) = c v abs(v): it holds the speed ``v`` constant.

        On the branch where the thrust has the drag's sign and is within 30 N of it (k > 0.5),
        u k(u) increases with u, so the root is unique there (for drags below
        30 N, i.e. abs(v) up to about 5.3 m/s); found with Brent's method.
        """
        p = self.params
        drag = (p.drag_base + p.drag_amplitude * np.sin(abs(v))) * v * abs(v)
        if drag == 0.0:
            return 0.0

        def residual(thrust: float) -> float:
            k = 0.5 - 0.5 * np.tanh(
                p.efficiency_slope * (abs(drag - thrust) - p.efficiency_threshold_n)
            )
            return thrust * k - drag

        return float(brentq(residual, drag, drag + np.sign(drag) * p.efficiency_threshold_n))
