"""Magnetic levitation: a steel ball held below an electromagnet by the coil voltage.

Description
    The "Magnetic Floating" NFQCA case study of Riedmiller, Neural RL for Control (lecture slides)
    (state d, d_dot, I, e = d_d - d; voltage input; dt = 0.004 s). The slides give no physical
    parameters; this is the textbook ball-and-coil model of the Quanser MAGLEV laboratory rig
    (Quanser Inc., "Magnetic Levitation Plant (MAGLEV) User Manual" and "MAGLEV Student Workbook"):
    the magnetic force falls with the square of the air gap, the coil is a series R-L circuit (coil
    resistance plus a 1 Ohm current-sense resistor). The air gap d is measured downward from the
    electromagnet face; the ball rests on a post 14 mm below the face.

State (SI units)
    ``d`` air gap, ball position below the coil face [m]; ``d_dot`` [m/s] (positive downward);
    ``I`` coil current [A]; ``e`` = d_d - d, position error [m] for the set-point d_d.
    The set-point is constant (d_d = d + e, so e_dot = -d_dot); carrying the error instead of
    d_d keeps the state Markov, makes the observation exactly the slides' four variables and
    lets a goal box be drawn on e. A set-point change is a jump of e (Task.exogenous).

Input
    ``V`` coil voltage [V].

Dynamics
    m d_ddot = m g - K_m I^2 / (2 d^2)
    L dI/dt  = V - (R_c + R_s) I
    e_dot    = -d_dot
    Equilibrium at gap d: I_eq(d) = d sqrt(2 m g / K_m), V_eq = (R_c + R_s) I_eq
    (I_eq(6 mm) = 0.857 A). The linearised ball is unstable with a pole at sqrt(2 g / d)
    (41 rad/s at 12 mm, 57 rad/s at 6 mm); the coil's time constant is L / (R_c + R_s) = 37.5 ms.

Parameters
    Quanser MAGLEV (User Manual, model parameters table): ball mass m = 0.068 kg (steel ball of
    radius 12.7 mm), force constant K_m = 6.5308e-5 N m^2 / A^2, coil inductance L = 0.4125 H, coil
    resistance R_c = 10 Ohm, sense resistor R_s = 1 Ohm, travel 0 to 14 mm; g = 9.81 m/s^2. dt =
    0.004 s (the slides). RK4 with 4 substeps (checked
    against 64 substeps in the tests).

Tasks/Costs
    ``maglev-regulator`` (loopfit.tasks.maglev): bring the ball to d_d and hold it (NoTG),
    the slides' tanh^2 cost on e (mu = 0.002 m, C = 0.01).

Start
    See the task.

End
    Failure when the ball touches the coil (d < 1 mm, where the 1/d^2 force law breaks down) or
    falls onto the post (d > 14 mm); see the task.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np

from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class MaglevParams:
    """Physical parameters of the ball-and-coil levitation model (SI units), Quanser MAGLEV."""

    gravity_m_s2: float = 9.81
    ball_mass_kg: float = 0.068
    force_constant_n_m2_a2: float = 6.5308e-5
    inductance_h: float = 0.4125
    coil_resistance_ohm: float = 10.0
    sense_resistance_ohm: float = 1.0

    def __post_init__(self) -> None:
        for name, value in zip(
            (
                "gravity_m_s2",
                "ball_mass_kg",
                "force_constant_n_m2_a2",
                "inductance_h",
                "coil_resistance_ohm",
                "sense_resistance_ohm",
            ),
            astuple(self),
            strict=True,
        ):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"MaglevParams.{name} must be a positive number, got {value!r}")

    @property
    def resistance_ohm(self) -> float:
        """Total resistance of the coil circuit, R_c + R_s."""
        return self.coil_resistance_ohm + self.sense_resistance_ohm

    def equilibrium_current_a(self, gap_m: float | np.ndarray) -> float | np.ndarray:
        """The current that holds the ball still at air gap ``gap_m``: d sqrt(2 m g / K_m)."""
        return gap_m * np.sqrt(
            2.0 * self.ball_mass_kg * self.gravity_m_s2 / self.force_constant_n_m2_a2
        )

    def equilibrium_voltage_v(self, gap_m: float | np.ndarray) -> float | np.ndarray:
        """The voltage that holds that current: (R_c + R_s) I_eq(d)."""
        return self.resistance_ohm * self.equilibrium_current_a(gap_m)


class Maglev(Plant):
    """Magnetic levitation plant; see the module docstring for equations, units and sources."""

    name = "maglev"
    state_variables = (
        Variable("d", "m", "air gap: ball position below the coil face"),
        Variable("d_dot", "m/s", "ball velocity, positive downward"),
        Variable("I", "A", "coil current"),
        Variable("e", "m", "position error d_d - d"),
    )
    input_variables = (Variable("V", "V", "coil voltage"),)

    def __init__(
        self,
        params: MaglevParams | None = None,
        dt_s: float = 0.004,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or MaglevParams(), dt_s, integrator or Integrator("rk4", 4))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: MaglevParams) -> np.ndarray:
        d, d_dot, current = x[:, 0], x[:, 1], x[:, 2]
        m, g = params.ball_mass_kg, params.gravity_m_s2
        d_acc = g - params.force_constant_n_m2_a2 * current**2 / (2.0 * m * d**2)
        current_rate = (u[:, 0] - params.resistance_ohm * current) / params.inductance_h
        return np.stack([d_dot, d_acc, current_rate, -d_dot], axis=1)
