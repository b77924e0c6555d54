"""Bus suspension: a quarter-bus model with an active suspension actuator.

Description
    The classic model of the University of Michigan "Control Tutorials for MATLAB and Simulink",
    page "Suspension: System Modeling" (the bus suspension example): a quarter of a bus, body mass
    M1 on a suspension (spring K1, damper b1) over the wheel mass M2, which stands on the road
    through the tyre (spring K2, damper b2). An actuator between body and wheel applies the force U.
    Riedmiller, Neural RL for Control (lecture slides) names it among the NFQCA examples
    ("Bus-Suspension: ohne Regelung / NFQCA"). A linear plant
    (:class:`loopfit.plants.linear.LinearPlant`).

State
    The tutorial's state x1..x4 plus the road height:
    ``x1`` = X1, body position [m]; ``x2`` = X1_dot, body velocity [m/s]; ``y1`` = Y1 =
    X1 - X2, body-wheel displacement [m], the output the tutorial controls; ``x4`` [m/s], the
    tutorial's fourth state, x4 = Y1_dot + s Y1 - (b2/M2)(X1 - W) with s = b1/M1 + b1/M2 +
    b2/M2 (the realisation keeps dW/dt out of the equations, so x4 is not Y1_dot); ``w`` road
    height W [m], an exogenous state with zero derivative (a road step is a jump of ``w``: a
    start state, or Task.exogenous during an episode). Positions are deviations from the
    static equilibrium, positive upwards.

Input
    ``force`` U, actuator force between body and wheel [N].

Dynamics
    x_dot = A x + B U with the tutorial's 4-state matrices A (4x4) and B = [B_U, B_W] (4x2),
    augmented by the road state: d/dt (x1, x2, y1, x4, w) = [[A, B_W], [0, 0]] (x, w)
    + [B_U; 0] U. Because W enters the tutorial's realisation only through B_W (no derivative
    of W), a road step W(t) = w0 for t >= 0 and this plant started at (0, 0, 0, 0, w0) give the
    same response; it equals the physical two-mass model (Newton's law for X1 and X2) in
    which the step also gives the wheel the tyre-damper impulse, X2_dot(0+) = b2 w0 / M2 (the
    tests check both). Transfer functions (tutorial, re-derived in the tests from Newton's law):
    Y1/U = ((M1 + M2) s^2 + b2 s + K2) / Delta, Y1/W = (-M1 b2 s^3 - M1 K2 s^2) / Delta,
    Delta = (M1 s^2 + b1 s + K1)(M2 s^2 + (b1 + b2) s + K1 + K2) - (b1 s + K1)^2.

Parameters
    M1 = 2500 kg (1/4 bus body), M2 = 320 kg (suspension mass), K1 = 80,000 N/m, K2 = 500,000 N/m,
    b1 = 350 N s/m, b2 = 15,020 N s/m (Control Tutorials for MATLAB and Simulink, "Suspension:
    System Modeling", ctms.engin.umich.edu). Control period dt = 0.01 s (our choice); the
    wheel-hop mode (eigenvalues -24.0 +- 35.2j) needs RK4 with 40 substeps for the integrator to
    match the exact discretisation to 1e-9 m.

Tasks/Costs
    ``bus-suspension`` (loopfit.tasks.bus_suspension): after a road step, bring the body-wheel
    displacement Y1 within 5 mm and keep it there (the tutorial's 5% overshoot of a 10 cm step).

Start
    At rest, with a road step ``w`` drawn per episode (see the task).

End
    See the task (suspension travel limit).

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass
from typing import Any

import numpy as np

from loopfit.plants.base import Integrator, Variable, replace_parameters
from loopfit.plants.linear import LinearParams, LinearPlant


@dataclass(frozen=True)
class BusSuspensionParams:
    """Physical parameters of the quarter-bus model (SI units), Control Tutorials values."""

    body_mass_kg: float = 2500.0
    wheel_mass_kg: float = 320.0
    suspension_stiffness_n_m: float = 80000.0
    tyre_stiffness_n_m: float = 500000.0
    suspension_damping_n_s_m: float = 350.0
    tyre_damping_n_s_m: float = 15020.0

    def __post_init__(self) -> None:
        for name, value in zip(
            (
                "body_mass_kg",
                "wheel_mass_kg",
                "suspension_stiffness_n_m",
                "tyre_stiffness_n_m",
                "suspension_damping_n_s_m",
                "tyre_damping_n_s_m",
            ),
            astuple(self),
            strict=True,
        ):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(
                    f"BusSuspensionParams.{name} must be a positive number, got {value!r}"
                )

    def tutorial_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """The tutorial's 4-state A (4, 4) and B = [B_U, B_W] (4, 2)."""
        M1, M2 = self.body_mass_kg, self.wheel_mass_kg
        K1, K2 = self.suspension_stiffness_n_m, self.tyre_stiffness_n_m
        b1, b2 = self.suspension_damping_n_s_m, self.tyre_damping_n_s_m
        s = b1 / M1 + b1 / M2 + b2 / M2
        A = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-b1 * b2 / (M1 * M2), 0.0, (b1 / M1) * s - K1 / M1, -b1 / M1],
                [b2 / M2, 0.0, -s, 1.0],
                [K2 / M2, 0.0, -(K1 / M1 + K1 / M2 + K2 / M2), 0.0],
            ]
        )
        B = np.array(
            [
                [0.0, 0.0],
                [1.0 / M1, b1 * b2 / (M1 * M2)],
                [0.0, -b2 / M2],
                [1.0 / M1 + 1.0 / M2, -K2 / M2],
            ]
        )
        return A, B

    def linear_params(self) -> LinearParams:
        """The road-augmented (A, B) of the 5-state plant (x1, x2, y1, x4, w), input U."""
        A4, B4 = self.tutorial_matrices()
        A = np.zeros((5, 5))
        A[:4, :4] = A4
        A[:4, 4] = B4[:, 1]
        B = np.zeros((5, 1))
        B[:4, 0] = B4[:, 0]
        return LinearParams(A, B)  # type: ignore[arg-type]  (validated and converted)


class BusSuspension(LinearPlant):
    """Bus suspension plant; see the module docstring for equations, units and sources."""

    name = "bus_suspension"
    state_variables = (
        Variable("x1", "m", "body position X1"),
        Variable("x2", "m/s", "body velocity X1_dot"),
        Variable("y1", "m", "body-wheel displacement Y1 = X1 - X2"),
        Variable("x4", "m/s", "tutorial state 4: Y1_dot + s Y1 - (b2/M2)(X1 - W)"),
        Variable("w", "m", "road height W (exogenous, zero derivative)"),
    )
    input_variables = (Variable("force", "N", "actuator force U between body and wheel"),)

    def __init__(
        self,
        params: BusSuspensionParams | None = None,
        dt_s: float = 0.01,
        integrator: Integrator | None = None,
    ) -> None:
        self.physical_params = params or BusSuspensionParams()
        super().__init__(
            self.physical_params.linear_params(), dt_s, integrator or Integrator("rk4", 40)
        )

    @property
    def parameters(self) -> BusSuspensionParams:
        """The masses, stiffnesses and dampings from which ``params`` (A, B) is derived."""
        return self.physical_params

    def with_parameters(self, **values: Any) -> BusSuspension:
        """The bus suspension with physical parameters replaced and (A, B) derived anew."""
        changed = replace_parameters(self, self.physical_params, values)
        return BusSuspension(changed, self.dt_s, self.integrator)
