"""DC motor speed: a brushed DC motor driven through an integrating voltage output.

Description
    Riedmiller et al. 2009, sect. 5 (case study II; Hafner & Riedmiller 2007): a controller
    regulates the speed of a DC motor to arbitrary set-points under changing loads. It does not
    choose the voltage but an increment Delta U each cycle (an *integrating output*, Riedmiller
    1997), so the applied voltage U is part of the state. The paper's motors (on a RoboCup MidSize
    robot) are not specified; the motor here is the classic textbook DC motor of the University of
    Michigan Control Tutorials for MATLAB & Simulink, "DC Motor Speed: System Modeling" (Messner &
    Tilbury), whose time constants (0.1 s mechanical, 0.5 s electrical) suit the paper's 30 Hz
    control loop.

State (SI units)
    ``I`` armature current [A], ``U`` applied armature voltage [V] (the integrating output), ``E``
    speed error w_d - w [rad/s], ``w`` shaft speed [rad/s], ``T_L`` load torque [N m] (positive
    opposes positive rotation; constant during an episode, drawn per episode). The set-point is w_d
    = E + w, constant while the motor runs (its derivative is zero, so E_dot = -w_dot). The first
    four are the controller input of Riedmiller et al. 2009 (I, U, E, w); the plant carries the
    error rather than w_d so that the paper's goal abs(E) < delta is a box over the state for every
    set-point.

Input
    ``delta_U`` [V], the voltage increment (Riedmiller et al. 2009: {-0.3, -0.1, -0.01, 0, 0.01,
    0.1, 0.3}).

Dynamics
    At the start of each cycle the increment is applied exactly,
        U <- clip(U + delta_U, -U_max, U_max),
    then the motor is integrated over the cycle with U held (zero-order hold, as a PWM
    driver holds its duty cycle):
        L I_dot = U - R I - K w
        J w_dot = K I - b w - T_L
        E_dot   = -w_dot,   U_dot = 0,   T_L_dot = 0.
    :meth:`DCMotor.derivatives` therefore does not depend on the input; the input enters
    only through :meth:`DCMotor.step`, and ``linearize`` gives B = 0 (the column of A for U
    is the textbook input matrix B = (1/L, 0) of the (I, w) motor). The steady state at
    constant U is w_ss = (K U - R T_L) / (R b + K^2), I_ss = (U - K w_ss) / R.

Parameters
    J 0.01 kg m^2, b 0.1 N m s, K 0.01 V s/rad (= N m/A), R 1 ohm, L 0.5 H (Michigan Control
    Tutorials, "DC Motor Speed: System Modeling"); supply limit U_max 24 V (a choice: the usual 24 V
    of MidSize robots; holding 1 rad/s against 0.02 N m needs 12 V); dt 1/30 s (Riedmiller et al.
    2009, sect. 6: the robot's 30 Hz sense-act loop). RK4 with 4 substeps per cycle (tests check it
    against 64).

Tasks/Costs
    ``dcmotor-speed`` and ``dcmotor-speed-tracking`` in :mod:`loopfit.tasks.dc_motor`.

Start, End
    Set by the tasks (regulation without terminal states, Riedmiller et al. 2009, sect. 5.2).

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class DCMotorParams:
    """Electrical and mechanical constants of the DC motor (SI units)."""

    inertia_kg_m2: float = 0.01
    damping_n_m_s: float = 0.1
    motor_constant: float = 0.01
    resistance_ohm: float = 1.0
    inductance_h: float = 0.5
    voltage_limit_v: float = 24.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "damping_n_m_s":
                ok, valid = np.isfinite(value) and value >= 0, ">= 0"
            else:
                ok, valid = np.isfinite(value) and value > 0, "> 0"
            if not ok:
                raise ValueError(f"DCMotorParams.{f.name} must be a number {valid}, got {value!r}")

    def steady_speed(self, voltage: np.ndarray, load: np.ndarray) -> np.ndarray:
        """w_ss [rad/s] at constant ``voltage`` [V] and ``load`` torque [N m]."""
        K, R, b = self.motor_constant, self.resistance_ohm, self.damping_n_m_s
        return (K * np.asarray(voltage) - R * np.asarray(load)) / (R * b + K**2)

    def equilibrium(self, speed: np.ndarray, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Current I [A] and voltage U [V] that hold ``speed`` [rad/s] against ``load`` [N m].

        From dw/dt = 0: I = (b w + T_L) / K; from dI/dt = 0: U = R I + K w.
        """
        K, R, b = self.motor_constant, self.resistance_ohm, self.damping_n_m_s
        current = (b * np.asarray(speed) + np.asarray(load)) / K
        return current, R * current + K * np.asarray(speed)

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """Textbook (A, B) of the motor with state (w, I) and input voltage U."""
        J, b, K = self.inertia_kg_m2, self.damping_n_m_s, self.motor_constant
        R, L = self.resistance_ohm, self.inductance_h
        return np.array([[-b / J, K / J], [-K / L, -R / L]]), np.array([[0.0], [1.0 / L]])


class DCMotor(Plant):
    """DC motor with an integrating voltage output; see the module docstring."""

    name = "dc_motor"
    state_variables = (
        Variable("I", "A", "armature current"),
        Variable("U", "V", "applied armature voltage (integrated increments)"),
        Variable("E", "rad/s", "speed error w_d - w"),
        Variable("w", "rad/s", "shaft speed"),
        Variable("T_L", "N m", "load torque, positive opposes positive rotation"),
    )
    input_variables = (Variable("delta_U", "V", "voltage increment applied at the cycle start"),)

    def __init__(
        self,
        params: DCMotorParams | None = None,
        dt_s: float = 1.0 / 30.0,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or DCMotorParams(), dt_s, integrator or Integrator("rk4", 4))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: DCMotorParams) -> np.ndarray:
        p = params
        current, voltage, w, load = x[:, 0], x[:, 1], x[:, 3], x[:, 4]
        di = (voltage - p.resistance_ohm * current - p.motor_constant * w) / p.inductance_h
        dw = (p.motor_constant * current - p.damping_n_m_s * w - load) / p.inertia_kg_m2
        zero = np.zeros_like(di)
        return np.stack([di, zero, -dw, dw, zero], axis=1)

    def apply_increment(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States with U <- clip(U + delta_U, -U_max, U_max); nothing else changes."""
        x, u = self.check_batch(x, u)
        out = x.copy()
        limit = self.params.voltage_limit_v
        out[:, 1] = np.clip(x[:, 1] + u[:, 0], -limit, limit)
        return out

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Apply the increment exactly, then integrate one cycle with the voltage held."""
        held = self.apply_increment(x, u)
        return self.integrator.step(
            self.derivatives, held, np.zeros((len(held), 1)), self.params, self.dt_s
        )

    def set_point(self, x: np.ndarray) -> np.ndarray:
        """Speed set-point w_d = E + w [rad/s] of states ``x`` (B, 5)."""
        x = np.asarray(x, dtype=np.float64)
        return x[:, 2] + x[:, 3]
