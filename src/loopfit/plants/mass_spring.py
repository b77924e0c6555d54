"""Mass-spring-damper: a block on a spring and a damper, pushed by a force.

Description
    The textbook second-order plant (Ogata, "Modern Control Engineering", the mechanical
    system of chapter 3), and the worked example of docs/adding-a-plant.md: a block of mass m
    on a frictionless floor, tied to a wall by a spring of stiffness k and a damper of damping
    c, pushed by a force F.

State (SI units)
    ``x`` displacement from the spring's rest length [m]; ``x_dot`` velocity [m/s].

Input
    ``F`` force on the block [N].

Dynamics
    x_ddot = (F - k x - c x_dot) / m
    Undamped and unforced (c = 0, F = 0): x(t) = x0 cos(w t) + (v0 / w) sin(w t), w = sqrt(k / m).

Parameters
    m = 1 kg, k = 4 N/m (natural frequency 2 rad/s), c = 0.4 N s/m (damping ratio 0.1: the
    free block rings for about ten periods); dt = 0.05 s, RK4 with 4 substeps.

Tasks/Costs
    ``mass-spring-regulator`` (loopfit.tasks.mass_spring): bring the block to rest at x = 0.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class MassSpringParams:
    """Mass [kg], spring stiffness [N/m] and damping [N s/m]."""

    mass_kg: float = 1.0
    stiffness_n_m: float = 4.0
    damping_n_s_m: float = 0.4

    def __post_init__(self) -> None:
        if not (np.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ValueError(f"MassSpringParams.mass_kg must be positive, got {self.mass_kg!r}")
        for label in ("stiffness_n_m", "damping_n_s_m"):
            value = getattr(self, label)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"MassSpringParams.{label} must be finite and >= 0, got {value!r}")


class MassSpringDamper(Plant):
    """Mass-spring-damper plant; see the module docstring for equations and units."""

    name = "mass_spring"
    state_variables = (
        Variable("x", "m", "displacement from the spring's rest length"),
        Variable("x_dot", "m/s", "velocity"),
    )
    input_variables = (Variable("F", "N", "force on the block"),)

    def __init__(
        self,
        params: MassSpringParams | None = None,
        dt_s: float = 0.05,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or MassSpringParams(), dt_s, integrator or Integrator("rk4", 4))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: MassSpringParams) -> np.ndarray:
        position, velocity = x[:, 0], x[:, 1]
        spring = params.stiffness_n_m * position + params.damping_n_s_m * velocity
        return np.stack([velocity, (u[:, 0] - spring) / params.mass_kg], axis=1)
