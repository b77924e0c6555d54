"""Quadrotor altitude: a level quadrotor whose four identical motors share one PWM command.

Description
    The vertical axis of the hector_quadrotor Gazebo model (Meyer et al. 2012, "Comprehensive
    simulation of quadrotor UAVs using ROS and Gazebo"; github tu-darmstadt-ros-pkg/
    hector_quadrotor, package hector_quadrotor_model, files quadrotor_propulsion.cpp and
    quadrotor_aerodynamics.cpp), as the quadrotor altitude thesis (ch. 4.2-4.3) uses it: the
    quadrotor starts level and all four motors get the same command, so it never tilts and only
    the altitude moves. The four motors are identical and see the same inflow, so one motor
    state stands for all four and the total thrust is four times one rotor's.

State (SI units)
    ``z_err`` altitude error z - z_d [m] (positive above the set-point), ``z_dot`` climb rate [m/s]
    (positive up), ``omega`` rotor speed of each motor [rad/s], ``z_d`` altitude set-point [m] (zero
    derivative: a per-episode constant; the thesis uses z_d = 3 m). The altitude
    is z = z_err + z_d. The plant integrates the error rather than z so that task regions on the
    error (the thesis terminates at abs(z - z_d) > 2 m) are boxes over the state
    whatever z_d is. The motor current is *not* a state: the hector model's brushless motor and
    speed controller give it algebraically from voltage and speed (see Dynamics);
    :meth:`Quadrotor.current` returns it.

Input
    ``pwm`` in [0, 255], the same 8-bit command for all four motors. The armature voltage is
    U = pwm * 14.8 / 255 V (hector's ``setVoltage`` with its default 14.8 V supply). Inputs
    outside [0, 255] are clipped, as hector clips its commands.

Dynamics (hector_quadrotor_model, motor "Roxxy 2827-34 with 10x4.5 propeller")
    inflow (climb) speed     v_1 = z_dot
    thrust of one rotor      T = CT0s omega^2 + CT1s v_1 omega -+ CT2s v_1^2
                             (- for v_1 >= 0, + for v_1 < 0; CT2s = 0 in this parameter set)
    motor current            a = (beta_m U - Psi omega) / (2 R_A),
                             I = a + sqrt(a^2 + alpha_m U / R_A)
                             (the positive root of R_A I^2 - (beta_m U - Psi omega) I
                             - alpha_m U = 0, an identified motor-and-controller model)
    electric torque          M_e = Psi I
    load torque              M_m = k_t T + k_m omega
    rotor speed              omega_dot = (M_e - M_m) / J_M
    vertical motion          z_ddot = (4 T - C_wz abs(z_dot) z_dot) / m - g
    set-point                z_d_dot = 0
    The thesis's eqs. (4.4)-(4.5) print the older linear motor law
    I = (U - Psi omega) / R_A, which hector keeps only as a comment; the hector code (the
    simulation the thesis ran) is the model here. Hector integrates the rotor speed with explicit
    Euler at the Gazebo step; here RK4 with 4 substeps over the 10 ms control period (tests check
    it against 64).

    Two properties of the identified model worth knowing: the current is never negative (the
    speed controller does not brake), and k_m < 0, so with U = 0 the rotor does not stop but
    settles at omega = -k_m / (k_t CT0s) = 297 rad/s when it was already turning (omega = 0 is
    an unstable equilibrium at U = 0). Hover (4 T = m g at z_dot = 0) needs pwm 121.1, as the
    thesis reports ("a voltage level of 121 is required").

Parameters
    Psi 0.0072422 V s, J_M 2.5730e-5 kg m^2, R_A 0.20108 ohm, k_t 0.015337 m, k_m -7.0116e-5 N m s,
    alpha_m 0.10486, beta_m 0.54926, CT0s 1.53819e-5 N s^2, CT1s -2.5224e-4 N s^2/m, CT2s 0, l_m
    0.275 m (hector_quadrotor_model/param/robbe_2827-34_epp1045.yaml; l_m only matters for rotations
    and is kept for completeness); mass 1.477 kg (hector quadrotor URDF); vertical drag C_wz 0.1 N
    s^2/m^2, F = -C_wz abs(v) v (hector quadrotor_aerodynamics form; loopfit's value, hector's
    shipped yaml has 0.0); supply 14.8 V (hector default); g 9.8 m/s^2 (Gazebo's default world); dt
    0.01 s (100 Hz, the thesis, sect. 4.3).

Tasks/Costs
    ``quadrotor-altitude`` in :mod:`loopfit.tasks.quadrotor` (the thesis's reward R1 as a cost).

Start
    Set by the task; :meth:`Quadrotor.hover` gives the hover rotor speed and pwm.

End
    Set by the task (the thesis: abs(z_err) > 2 m, or 500 cycles).

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from loopfit.plants._quadrotor_kernel import PARAMETER_ORDER, quadrotor_rk4_step
from loopfit.plants.base import Integrator, Plant, Variable

PWM_MAX = 255.0


@dataclass(frozen=True)
class QuadrotorParams:
    """Motor, propeller and airframe parameters of the hector quadrotor (SI units)."""

    psi_v_s: float = 0.007242179827506
    rotor_inertia_kg_m2: float = 2.573048063300000e-5
    armature_resistance_ohm: float = 0.201084219222241
    k_t_m: float = 0.015336864714397
    k_m_n_m_s: float = -7.011631909766668e-5
    alpha_m: float = 0.104863758313889
    beta_m: float = 0.549262344777900
    ct0s: float = 1.538190483976698e-5
    ct1s: float = -2.5224e-4
    ct2s: float = 0.0
    arm_length_m: float = 0.275
    mass_kg: float = 1.477
    drag_cwz: float = 0.1
    supply_voltage_v: float = 14.8
    gravity_m_s2: float = 9.8

    def __post_init__(self) -> None:
        positive = {
            "psi_v_s",
            "rotor_inertia_kg_m2",
            "armature_resistance_ohm",
            "ct0s",
            "arm_length_m",
            "mass_kg",
            "supply_voltage_v",
            "gravity_m_s2",
        }
        non_negative = {"k_t_m", "alpha_m", "beta_m", "drag_cwz"}
        for f in fields(self):
            value = getattr(self, f.name)
            if not np.isfinite(value):
                raise ValueError(f"QuadrotorParams.{f.name} must be finite, got {value!r}")
            if f.name in positive and not value > 0:
                raise ValueError(f"QuadrotorParams.{f.name} must be > 0, got {value!r}")
            if f.name in non_negative and value < 0:
                raise ValueError(f"QuadrotorParams.{f.name} must be >= 0, got {value!r}")


def rotor_thrust(omega: np.ndarray, climb: np.ndarray, p: QuadrotorParams) -> np.ndarray:
    """Thrust of one rotor [N] at rotor speed ``omega`` [rad/s] and climb rate ``climb`` [m/s]."""
    inflow = np.where(climb < 0.0, p.ct2s, -p.ct2s) * climb**2
    return p.ct0s * omega**2 + p.ct1s * climb * omega + inflow


def motor_current(voltage: np.ndarray, omega: np.ndarray, p: QuadrotorParams) -> np.ndarray:
    """Armature current [A] of the identified motor model at voltage [V] and speed [rad/s]."""
    a = (p.beta_m * voltage - p.psi_v_s * omega) / (2.0 * p.armature_resistance_ohm)
    return a + np.sqrt(a**2 + p.alpha_m * voltage / p.armature_resistance_ohm)


def rotor_acceleration(
    omega: np.ndarray, voltage: np.ndarray, climb: np.ndarray, p: QuadrotorParams
) -> np.ndarray:
    """omega_dot [rad/s^2] of one motor: (Psi I - k_t T - k_m omega) / J_M."""
    torque_e = p.psi_v_s * motor_current(voltage, omega, p)
    torque_m = p.k_t_m * rotor_thrust(omega, climb, p) + p.k_m_n_m_s * omega
    return (torque_e - torque_m) / p.rotor_inertia_kg_m2


def pwm_to_voltage(pwm: np.ndarray, p: QuadrotorParams) -> np.ndarray:
    """Armature voltage [V] of a pwm command, clipped to [0, 255] as hector does."""
    return np.clip(pwm, 0.0, PWM_MAX) * p.supply_voltage_v / PWM_MAX


@lru_cache(maxsize=8)
def _kernel_parameters(params: QuadrotorParams) -> np.ndarray:
    """The parameters the compiled step reads, in its order (once per parameter set: the
    dataclass is frozen, so the array cannot go stale)."""
    values = np.array([getattr(params, name) for name in PARAMETER_ORDER])
    values.flags.writeable = False
    return values


class Quadrotor(Plant):
    """Quadrotor altitude plant; see the module docstring for equations, units and sources."""

    name = "quadrotor"
    state_variables = (
        Variable("z_err", "m", "altitude error z - z_d, positive above the set-point"),
        Variable("z_dot", "m/s", "climb rate, positive up"),
        Variable("omega", "rad/s", "rotor speed of each of the four motors"),
        Variable("z_d", "m", "altitude set-point (constant during an episode)"),
    )
    input_variables = (Variable("pwm", "1", "8-bit motor command 0..255, all four motors"),)

    def __init__(
        self,
        params: QuadrotorParams | None = None,
        dt_s: float = 0.01,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or QuadrotorParams(), dt_s, integrator or Integrator("rk4", 4))

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States after one control period from ``x`` (B, 4) under held pwm ``u`` (B, 1).

        The RK4 step runs in a compiled loop (:mod:`loopfit.plants._quadrotor_kernel`) that
        gives the same bits as the generic RK4 over :meth:`derivatives`
        (:meth:`numpy_step`); other integrators, or a subclass with other dynamics, take
        the generic step.
        """
        if self.integrator.method != "rk4" or type(self).derivatives is not Quadrotor.derivatives:
            return super().step(x, u)
        x, u = self.check_batch(x, u)
        params = _kernel_parameters(self.params)
        return quadrotor_rk4_step(x, u[:, 0], params, self.dt_s, self.integrator.substeps)

    def numpy_step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The generic numpy RK4 step over :meth:`derivatives`: the reference that
        :meth:`step`'s compiled loop repeats to the last bit."""
        return super().step(x, u)

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: QuadrotorParams) -> np.ndarray:
        p = params
        z_dot, omega = x[:, 1], x[:, 2]
        voltage = pwm_to_voltage(u[:, 0], p)
        omega_dot = rotor_acceleration(omega, voltage, z_dot, p)
        z_ddot = Quadrotor._vertical_acceleration(z_dot, omega, p)
        zero = np.zeros_like(z_dot)
        return np.stack([z_dot, z_ddot, omega_dot, zero], axis=1)

    @staticmethod
    def _vertical_acceleration(
        z_dot: np.ndarray, omega: np.ndarray, p: QuadrotorParams
    ) -> np.ndarray:
        thrust = 4.0 * rotor_thrust(omega, z_dot, p)
        drag = p.drag_cwz * np.abs(z_dot) * z_dot
        return (thrust - drag) / p.mass_kg - p.gravity_m_s2

    def acceleration(self, x: np.ndarray) -> np.ndarray:
        """Vertical acceleration z_ddot [m/s^2] of states ``x`` (B, 4); independent of the input.

        The thrust depends on the rotor speed and the climb rate only (the input acts on the
        rotor speed), so z_ddot is a function of the state.
        """
        x = np.asarray(x, dtype=np.float64)
        return self._vertical_acceleration(x[:, 1], x[:, 2], self.params)

    def current(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Motor current [A] of each motor for states ``x`` (B, 4) under pwm ``u`` (B, 1)."""
        x, u = self.check_batch(x, u)
        return motor_current(pwm_to_voltage(u[:, 0], self.params), x[:, 2], self.params)

    def hover(self) -> tuple[float, float]:
        """(rotor speed [rad/s], pwm) at which the quadrotor hovers: z_ddot = 0 at z_dot = 0.

        The rotor speed gives 4 T = m g; the pwm is the root of omega_dot = 0 at that speed
        (the motor's steady state), found by bracketing on [0, 255].
        """
        p = self.params
        omega = float(np.sqrt(p.mass_kg * p.gravity_m_s2 / (4.0 * p.ct0s)))

        def speed_rate(pwm: float) -> float:
            volt = pwm_to_voltage(np.array([pwm]), p)
            return float(rotor_acceleration(np.array([omega]), volt, np.zeros(1), p)[0])

        if speed_rate(PWM_MAX) < 0:
            raise ValueError("the quadrotor cannot hover: full pwm does not hold the hover speed")
        return omega, float(brentq(speed_rate, 0.0, PWM_MAX, xtol=1e-10))

    def hover_state(self, z_err: float = 0.0, z_d: float = 3.0) -> np.ndarray:
        """State (4,) at rest at altitude error ``z_err`` with the rotors at hover speed."""
        return np.array([z_err, 0.0, self.hover()[0], z_d])
