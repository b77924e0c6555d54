"""The cart-pole: a pole hinged on a cart that a horizontal force pushes along a track.

Description
    Barto, Sutton & Anderson (1983) "Neuronlike adaptive elements that can solve difficult
    learning control problems", with the frictionless equations of Florian (2007) "Correct
    equations for the dynamics of the cart-pole system" as used by Gymnasium CartPole-v1 and the
    CLS^2 ``CartPole`` plant of the NFQ authors. The pole is a uniform rod of half-length ``l``.

State (SI units)
    ``x`` cart position [m], ``x_dot`` cart velocity [m/s], ``theta`` pole angle from upright
    [rad] (positive tilts the pole towards +x), ``theta_dot`` [rad/s]. This is Gymnasium's
    order; CLS^2 orders the state (theta, theta_dot, x, x_dot).

Input
    ``force`` on the cart [N], positive towards +x. A positive force *decreases* theta_ddot.

Dynamics
    temp        = (F + m_p l theta_dot^2 sin theta) / (m_c + m_p)
    theta_ddot  = (g sin theta - cos theta temp) / (l (4/3 - m_p cos^2 theta / (m_c + m_p)))
    x_ddot      = temp - m_p l theta_ddot cos theta / (m_c + m_p)

Parameters
    m_c = 1.0 kg, m_p = 0.1 kg, l = 0.5 m, g = 9.8 m/s^2, dt = 0.02 s (Gymnasium
    CartPole-v1; CLS^2 CartPole). CLS^2 integrates with RK4 in 10 substeps, which is the default
    here; ``Integrator("euler", 1)`` reproduces Gymnasium's explicit Euler step exactly.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np

from loopfit.plants import _kernels
from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class CartPoleParams:
    """Physical parameters of the cart-pole (SI units)."""

    gravity_m_s2: float = 9.8
    mass_cart_kg: float = 1.0
    mass_pole_kg: float = 0.1
    half_length_m: float = 0.5

    def __post_init__(self) -> None:
        for name, value in zip(
            ("gravity_m_s2", "mass_cart_kg", "mass_pole_kg", "half_length_m"),
            astuple(self),
            strict=True,
        ):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"CartPoleParams.{name} must be a positive number, got {value!r}")

    def as_array(self) -> np.ndarray:
        """(gravity, mass_cart, mass_pole, half_length) as a float64 array for the kernels."""
        return np.array(astuple(self), dtype=np.float64)


class CartPole(Plant):
    """Cart-pole plant; see the module docstring for equations, units and sources."""

    name = "cartpole"
    state_variables = (
        Variable("x", "m", "cart position"),
        Variable("x_dot", "m/s", "cart velocity"),
        Variable("theta", "rad", "pole angle from upright, positive towards +x"),
        Variable("theta_dot", "rad/s", "pole angular velocity"),
    )
    input_variables = (Variable("force", "N", "horizontal force on the cart, positive towards +x"),)

    def __init__(
        self,
        params: CartPoleParams | None = None,
        dt_s: float = 0.02,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or CartPoleParams(), dt_s, integrator or Integrator("rk4", 10))
        self._kernel_parameters()

    def _kernel_parameters(self) -> tuple[float, ...]:
        """``params`` as the compiled step reads them, derived again whenever ``params`` is
        another object (a plant from :meth:`with_parameters`): never stale, one identity check
        per step."""
        if getattr(self, "_kernel_params_of", None) is not self.params:
            self._param_array = self.params.as_array()
            self._param_floats = tuple(float(v) for v in self._param_array)
            self._kernel_params_of = self.params
        return self._param_floats

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: CartPoleParams) -> np.ndarray:
        g, m_c, m_p, l = (
            params.gravity_m_s2,
            params.mass_cart_kg,
            params.mass_pole_kg,
            (params.half_length_m),
        )
        force = u[:, 0]
        x_dot, theta, theta_dot = x[:, 1], x[:, 2], x[:, 3]
        total_mass = m_c + m_p
        sin, cos = np.sin(theta), np.cos(theta)
        temp = (force + m_p * l * theta_dot**2 * sin) / total_mass
        theta_acc = (g * sin - cos * temp) / (l * (4.0 / 3.0 - m_p * cos**2 / total_mass))
        x_acc = temp - m_p * l * theta_acc * cos / total_mass
        return np.stack([x_dot, x_acc, theta_dot, theta_acc], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        # The compiled kernels compute the same RK4 and Euler steps as the generic path (see
        # loopfit.plants._kernels); tests hold them together to 1e-12 and to Gymnasium's step.
        rk4 = self.integrator.method == "rk4"
        floats = self._kernel_parameters()  # read at every step, so a changed plant steps as such
        if self.is_plain_batch(x, u):
            # the common case, validated above: straight to the compiled loop (batch-1 speed)
            jit = _kernels._cartpole_rk4_step_jit if rk4 else _kernels._cartpole_euler_step_jit
            return jit(x, u.reshape(-1), *floats, self.dt_s, self.integrator.substeps)
        x, u = self.check_batch(x, u)
        kernel = _kernels.cartpole_rk4_step if rk4 else _kernels.cartpole_euler_step
        return kernel(
            np.ascontiguousarray(x),
            np.ascontiguousarray(u[:, 0]),
            self._param_array,
            self.dt_s,
            self.integrator.substeps,
        )

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Total mechanical energy [J] of each state in a batch, zero at rest upright at x=0.

        Kinetic energy of the cart and of the rod (centre-of-mass motion plus rotation about the
        centre, inertia m_p l^2 / 3) plus the rod's potential energy relative to upright.
        """
        p = self.params
        m_c, m_p, l, g = p.mass_cart_kg, p.mass_pole_kg, p.half_length_m, p.gravity_m_s2
        x_dot, theta, theta_dot = x[:, 1], x[:, 2], x[:, 3]
        kinetic = (
            0.5 * (m_c + m_p) * x_dot**2
            + m_p * l * x_dot * theta_dot * np.cos(theta)
            + 0.5 * (4.0 / 3.0) * m_p * l**2 * theta_dot**2
        )
        potential = m_p * g * l * (np.cos(theta) - 1.0)
        return kinetic + potential
