"""The double cart-pole: two poles in series on a cart that a DC motor drives along a track.

Description
    A double inverted pendulum on a cart: pole 1 is hinged on the cart, pole 2 is hinged at the tip
    of pole 1, both swing in the vertical plane of the track. The cart is driven by a DC motor
    through a pinion and rack, so the input is the armature voltage (Riedmiller, Neural RL for
    Control (lecture slides), "Double cart pole" slide: u = voltage in [-6, 6] V);
    ``input_mode="force"`` drives the cart by a force instead, as the CLS^2 ``CartDoublePole`` plant
    of the NFQ authors does.

    The mechanics follow Bogdanov (2004) "Optimal control of a double inverted pendulum on a
    cart", OGI School of Science & Engineering, OHSU, Tech. Rep. CSE-04-006, which CLS^2
    ``CartDoublePole`` implements (same masses and lengths, same matrix form). Both poles are
    **uniform rigid rods**: the mass m_i of pole i is spread evenly over its full length L_i, so
    its centre of mass sits at l_i = L_i / 2 from its lower hinge and its moment of inertia
    about the centre of mass is J_i = m_i L_i^2 / 12. "Length" always means the full length,
    hinge to tip (CLS^2 passes L_i / 2 to its dynamics as the half length). Hinges and track
    are frictionless unless ``cart_friction_n_s_m`` > 0; the cable, the rotor inertia of the
    motor and the armature inductance are neglected.

State (SI units)
    ``x`` cart position [m], ``x_dot`` cart velocity [m/s], ``theta1`` angle of pole 1 from
    upright [rad], ``theta1_dot`` [rad/s], ``theta2`` angle of pole 2 from upright [rad] (an
    absolute angle, not relative to pole 1), ``theta2_dot`` [rad/s]. Positive angles tilt a
    pole towards +x. (CLS^2 orders the state theta1, theta1_dot, theta2, theta2_dot, x, x_dot.)

Input
    ``voltage`` [V] on the motor (default ``input_mode="voltage"``), or ``force`` [N] on the
    cart (``input_mode="force"``), positive towards +x.

Dynamics
    Generalised coordinates q = (x, theta1, theta2); s_i = sin theta_i, c_i = cos theta_i,
    c_12 = cos(theta1 - theta2), s_12 = sin(theta1 - theta2). The centres of mass are at
    p1 = (x + l1 s1, l1 c1) and p2 = (x + L1 s1 + l2 s2, L1 c1 + l2 c2). Kinetic energy

        T = m0 x_dot^2 / 2 + sum_i (m_i |p_i_dot|^2 + J_i theta_i_dot^2) / 2
          = q_dot^T M(q) q_dot / 2,

    potential energy V = g (d2 c1 + d3 c2) (zero at the hinge height of the cart), and the
    Euler-Lagrange equations d/dt dT/dq_dot - dT/dq + dV/dq = Q give

        M(q) q_ddot = f(q, q_dot, F)

        M = [[d1,      d2 c1,   d3 c2 ],       f = [F + d2 s1 theta1_dot^2 + d3 s2 theta2_dot^2
             [d2 c1,   d4,      d5 c_12],            - b_c x_dot,
             [d3 c2,   d5 c_12, d6    ]]            g d2 s1 - d5 s_12 theta2_dot^2,
                                                     g d3 s2 + d5 s_12 theta1_dot^2]

        d1 = m0 + m1 + m2,  d2 = m1 l1 + m2 L1,  d3 = m2 l2,
        d4 = m1 l1^2 + m2 L1^2 + J1,  d5 = m2 L1 l2,  d6 = m2 l2^2 + J2

    (Bogdanov 2004, eq. 2 with D = M, C q_dot and G moved to the right-hand side; CLS^2
    ``cartdoublepole_dynamics.h`` solves the same system by Cramer's rule). M is symmetric
    positive definite; it is inverted here in closed form through its adjugate, for the whole
    batch at once.

    DC motor (voltage mode). With the armature inductance neglected the armature current is
    I = (V - K_m omega_m) / R_m, the motor shaft turns at omega_m = K_g x_dot / r_mp, and the
    force on the cart is F = K_g K_t I / r_mp, so

        F = k_F V - k_v x_dot,  k_F = K_g K_t / (R_m r_mp),  k_v = K_g^2 K_t K_m / (R_m r_mp^2)

    (the standard model of the Quanser IP02 linear servo cart, efficiencies 1). The back-EMF
    term k_v x_dot is a velocity damping that is present at every voltage, 0 V included.

Parameters
    m0 = 1.5 kg (cart), m1 = 0.5 kg, m2 = 0.75 kg, L1 = 0.5 m, L2 = 0.75 m, g = 9.81 m/s^2:
    CLS^2 ``CartDoublePole`` defaults, taken there from Bogdanov (2004).
    Control period dt = 0.02 s (CLS^2 ``CartDoublePole``; the lecture slides do not state it),
    integrated by RK4 in 20 substeps of 1 ms (CLS^2 uses 5 explicit Euler substeps). With 20
    substeps the frictionless, unforced plant keeps its energy to better than 1e-6 of
    g (d2 + d3) over 10 s even while both poles fall and whirl (10 substeps: ~7e-6); see
    the tests. A compiled loop (numba) does the RK4 step; ``derivatives`` is the reference.
    Motor: Quanser IP02 cart motor and gearbox, as in Quanser's published model files
    (``config_ip02`` / ``setup_ip02_configuration``): R_m = 2.6 Ohm, K_t = 7.67e-3 N m/A,
    K_m = 7.67e-3 V s/rad, K_g = 3.71, r_mp = 6.35e-3 m, which gives k_F = 1.7235 N/V and
    k_v = 7.7236 N s/m: at most 10.3 N at standstill from 6 V, and a no-load speed of
    1.34 m/s. The lecture slides give only the voltage range; the motor is our documented choice.

Tasks/Costs
    See :mod:`loopfit.tasks.double_cartpole` (``double-cartpole-balance``,
    ``double-cartpole-regulator``): working set abs(x) <= 0.3 m, abs(theta_i) <= 0.25 rad as on
    the slides' "Double cart pole" slide.

Start
    Set by the task.

End
    Set by the task (leaving the working set is a failure).

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np

from loopfit.plants.base import Integrator, Plant, Variable

InputMode = Literal["voltage", "force"]

# Quanser IP02 cart motor (see the module docstring, Parameters).
_R_M_OHM = 2.6
_K_T_NM_A = 7.67e-3
_K_M_V_S_RAD = 7.67e-3
_K_G = 3.71
_R_MP_M = 6.35e-3
MOTOR_FORCE_CONSTANT_N_V = _K_G * _K_T_NM_A / (_R_M_OHM * _R_MP_M)
MOTOR_BACK_EMF_DAMPING_N_S_M = _K_G**2 * _K_T_NM_A * _K_M_V_S_RAD / (_R_M_OHM * _R_MP_M**2)


@dataclass(frozen=True)
class DoubleCartPoleParams:
    """Physical parameters of the double cart-pole (SI units); poles are uniform rods.

    ``length_pole*_m`` are full lengths (hinge to tip). ``input_mode`` says whether the input
    is the motor voltage [V] (force k_F V - k_v x_dot on the cart) or the force [N] itself.
    """

    gravity_m_s2: float = 9.81
    mass_cart_kg: float = 1.5
    mass_pole1_kg: float = 0.5
    mass_pole2_kg: float = 0.75
    length_pole1_m: float = 0.5
    length_pole2_m: float = 0.75
    cart_friction_n_s_m: float = 0.0
    input_mode: InputMode = "voltage"
    motor_force_constant_n_v: float = MOTOR_FORCE_CONSTANT_N_V
    motor_back_emf_damping_n_s_m: float = MOTOR_BACK_EMF_DAMPING_N_S_M

    def __post_init__(self) -> None:
        for name in (
            "gravity_m_s2",
            "mass_cart_kg",
            "mass_pole1_kg",
            "mass_pole2_kg",
            "length_pole1_m",
            "length_pole2_m",
            "motor_force_constant_n_v",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(
                    f"DoubleCartPoleParams.{name} must be a positive number, got {value!r}"
                )
        for name in ("cart_friction_n_s_m", "motor_back_emf_damping_n_s_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(
                    f"DoubleCartPoleParams.{name} must be a number >= 0, got {value!r}"
                )
        if self.input_mode not in ("voltage", "force"):
            raise ValueError(
                f"DoubleCartPoleParams.input_mode must be 'voltage' or 'force', "
                f"got {self.input_mode!r}"
            )

    def inertia_constants(self) -> tuple[float, float, float, float, float, float]:
        """(d1, ..., d6) of the mass matrix (module docstring, Dynamics)."""
        m0, m1, m2 = self.mass_cart_kg, self.mass_pole1_kg, self.mass_pole2_kg
        L1, L2 = self.length_pole1_m, self.length_pole2_m
        l1, l2 = 0.5 * L1, 0.5 * L2
        J1, J2 = m1 * L1**2 / 12.0, m2 * L2**2 / 12.0
        return (
            m0 + m1 + m2,
            m1 * l1 + m2 * L1,
            m2 * l2,
            m1 * l1**2 + m2 * L1**2 + J1,
            m2 * L1 * l2,
            m2 * l2**2 + J2,
        )


class DoubleCartPole(Plant):
    """Double inverted pendulum on a motor-driven cart; see the module docstring."""

    name = "double_cartpole"
    state_variables = (
        Variable("x", "m", "cart position"),
        Variable("x_dot", "m/s", "cart velocity"),
        Variable("theta1", "rad", "angle of the lower pole from upright, positive towards +x"),
        Variable("theta1_dot", "rad/s", "angular velocity of the lower pole"),
        Variable("theta2", "rad", "angle of the upper pole from upright (absolute)"),
        Variable("theta2_dot", "rad/s", "angular velocity of the upper pole"),
    )
    input_variables: tuple[Variable, ...] = (
        Variable("voltage", "V", "motor armature voltage, positive drives the cart towards +x"),
    )

    def __init__(
        self,
        params: DoubleCartPoleParams | None = None,
        dt_s: float = 0.02,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(
            params or DoubleCartPoleParams(), dt_s, integrator or Integrator("rk4", 20)
        )
        if self.params.input_mode == "force":
            self.input_variables = (
                Variable("force", "N", "horizontal force on the cart, positive towards +x"),
            )

    @staticmethod
    def cart_force(x_dot: np.ndarray, u: np.ndarray, params: DoubleCartPoleParams) -> np.ndarray:
        """Force [N] on the cart from the input ``u`` (B,) at cart velocities ``x_dot`` (B,)."""
        if params.input_mode == "force":
            return u
        return params.motor_force_constant_n_v * u - params.motor_back_emf_damping_n_s_m * x_dot

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: DoubleCartPoleParams) -> np.ndarray:
        d1, d2, d3, d4, d5, d6 = params.inertia_constants()
        g = params.gravity_m_s2
        x_dot, th1, w1, th2, w2 = x[:, 1], x[:, 2], x[:, 3], x[:, 4], x[:, 5]
        force = DoubleCartPole.cart_force(x_dot, u[:, 0], params)
        s1, c1, s2, c2 = np.sin(th1), np.cos(th1), np.sin(th2), np.cos(th2)
        s12, c12 = np.sin(th1 - th2), np.cos(th1 - th2)
        # right-hand side f(q, q_dot, F)
        r0 = force + d2 * s1 * w1**2 + d3 * s2 * w2**2 - params.cart_friction_n_s_m * x_dot
        r1 = g * d2 * s1 - d5 * s12 * w2**2
        r2 = g * d3 * s2 + d5 * s12 * w1**2
        # symmetric M = [[a, b, c], [b, d, e], [c, e, f]]; q_ddot = adj(M) r / det(M)
        a, b, c, d, e, f = d1, d2 * c1, d3 * c2, d4, d5 * c12, d6
        A11 = d * f - e * e
        A12 = c * e - b * f
        A13 = b * e - c * d
        A22 = a * f - c * c
        A23 = b * c - a * e
        A33 = a * d - b * b
        det = a * A11 + b * A12 + c * A13
        x_acc = (A11 * r0 + A12 * r1 + A13 * r2) / det
        th1_acc = (A12 * r0 + A22 * r1 + A23 * r2) / det
        th2_acc = (A13 * r0 + A23 * r1 + A33 * r2) / det
        return np.stack([x_dot, x_acc, w1, th1_acc, w2, th2_acc], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        if self.integrator.method != "rk4":
            return super().step(x, u)
        x, u = self.check_batch(x, u)
        # The compiled loop computes the same RK4 over the same equations as the generic path
        # (``rk4_step`` over ``derivatives``); the tests hold the two together to 1e-12.
        return _rk4_step_jit(
            np.require(x, dtype=np.float64, requirements=("C", "W")),
            np.require(u[:, 0], dtype=np.float64, requirements=("C", "W")),
            _kernel_constants(self.params),
            self.dt_s,
            self.integrator.substeps,
        )

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Total mechanical energy [J] of each state in a batch, zero at rest upright.

        T = q_dot^T M(q) q_dot / 2 plus V = g (d2 (cos theta1 - 1) + d3 (cos theta2 - 1)).
        """
        d1, d2, d3, d4, d5, d6 = self.params.inertia_constants()
        g = self.params.gravity_m_s2
        v, th1, w1, th2, w2 = x[:, 1], x[:, 2], x[:, 3], x[:, 4], x[:, 5]
        kinetic = 0.5 * (d1 * v**2 + d4 * w1**2 + d6 * w2**2) + (
            d2 * np.cos(th1) * v * w1 + d3 * np.cos(th2) * v * w2 + d5 * np.cos(th1 - th2) * w1 * w2
        )
        potential = g * (d2 * (np.cos(th1) - 1.0) + d3 * (np.cos(th2) - 1.0))
        return kinetic + potential


# -- compiled RK4 step (one scalar loop per state; numpy's per-call overhead dominates otherwise)


def _kernel_constants(params: DoubleCartPoleParams) -> np.ndarray:
    """(d1..d6, g, cart friction, k_F, k_v, voltage flag) as a float64 array for the kernel."""
    voltage = params.input_mode == "voltage"
    return np.array(
        [
            *params.inertia_constants(),
            params.gravity_m_s2,
            params.cart_friction_n_s_m,
            params.motor_force_constant_n_v if voltage else 1.0,
            params.motor_back_emf_damping_n_s_m if voltage else 0.0,
        ],
        dtype=np.float64,
    )


@numba.njit(cache=True, inline="always")
def _accelerations(
    x_dot: float, th1: float, w1: float, th2: float, w2: float, u: float, k: np.ndarray
) -> tuple[float, float, float]:
    """(x_ddot, theta1_ddot, theta2_ddot) for one state; same equations as ``derivatives``."""
    d1, d2, d3, d4, d5, d6, g, b_c, k_f, k_v = (
        k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8], k[9]
    )  # fmt: skip
    force = k_f * u - k_v * x_dot
    s1, c1, s2, c2 = math.sin(th1), math.cos(th1), math.sin(th2), math.cos(th2)
    s12, c12 = math.sin(th1 - th2), math.cos(th1 - th2)
    r0 = force + d2 * s1 * w1 * w1 + d3 * s2 * w2 * w2 - b_c * x_dot
    r1 = g * d2 * s1 - d5 * s12 * w2 * w2
    r2 = g * d3 * s2 + d5 * s12 * w1 * w1
    a, b, c, d, e, f = d1, d2 * c1, d3 * c2, d4, d5 * c12, d6
    A11 = d * f - e * e
    A12 = c * e - b * f
    A13 = b * e - c * d
    A22 = a * f - c * c
    A23 = b * c - a * e
    A33 = a * d - b * b
    inv_det = 1.0 / (a * A11 + b * A12 + c * A13)
    return (
        (A11 * r0 + A12 * r1 + A13 * r2) * inv_det,
        (A12 * r0 + A22 * r1 + A23 * r2) * inv_det,
        (A13 * r0 + A23 * r1 + A33 * r2) * inv_det,
    )


@numba.njit(cache=True)
def _rk4_step_jit(
    x: np.ndarray, u: np.ndarray, k: np.ndarray, dt: float, substeps: int
) -> np.ndarray:
    """Classic RK4 over ``dt`` in ``substeps`` steps, input held, for a batch (B, 6)."""
    out = np.empty_like(x)
    h = dt / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    for i in range(x.shape[0]):
        p, v, t1, w1, t2, w2 = x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5]
        ui = u[i]
        for _ in range(substeps):
            a1, b1, c1 = _accelerations(v, t1, w1, t2, w2, ui, k)
            v2, t12, w12, t22, w22 = (
                v + hh * a1,
                t1 + hh * w1,
                w1 + hh * b1,
                t2 + hh * w2,
                w2 + hh * c1,
            )
            a2, b2, c2 = _accelerations(v2, t12, w12, t22, w22, ui, k)
            v3, t13, w13, t23, w23 = (
                v + hh * a2,
                t1 + hh * w12,
                w1 + hh * b2,
                t2 + hh * w22,
                w2 + hh * c2,
            )
            a3, b3, c3 = _accelerations(v3, t13, w13, t23, w23, ui, k)
            v4, t14, w14, t24, w24 = (
                v + h * a3,
                t1 + h * w13,
                w1 + h * b3,
                t2 + h * w23,
                w2 + h * c3,
            )
            a4, b4, c4 = _accelerations(v4, t14, w14, t24, w24, ui, k)
            p = p + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            t1 = t1 + h6 * (w1 + 2.0 * w12 + 2.0 * w13 + w14)
            w1 = w1 + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            t2 = t2 + h6 * (w2 + 2.0 * w22 + 2.0 * w23 + w24)
            w2 = w2 + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = p, v, t1, w1, t2, w2
    return out
