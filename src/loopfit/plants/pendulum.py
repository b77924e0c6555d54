"""The pendulum: a rod on an actuated, frictionless joint, to be swung up and balanced.

Description
    Gymnasium's ``Pendulum-v1`` (``gymnasium/envs/classic_control/pendulum.py``; the quadrotor
    altitude thesis, sect. 3.2.3 and table 3.2, as Pendulum-v0, which behaves the same). The
    pendulum is a uniform rod of mass m and length l turning about one end; theta = 0 is upright.
    The torque is too small to lift the rod from hanging in one go, so it must be swung up.

State (SI units)
    ``theta`` angle from upright [rad], counter-clockwise positive and not wrapped (as in
    Gymnasium's internal state), ``theta_dot`` angular velocity [rad/s]. Tasks observe
    (cos theta, sin theta, theta_dot) as Gymnasium does.

Input
    ``torque`` at the joint [N m], counter-clockwise positive, clipped to +-``max_torque``.

Dynamics
    Continuous (:meth:`Pendulum.derivatives`): a rod with inertia m l^2 / 3 about its end and
    gravity torque m g (l/2) sin(theta):

        theta_ddot = 3 g / (2 l) sin(theta) + 3 / (m l^2) u

    With ``update="gymnasium"`` one control period is Gymnasium's semi-implicit Euler step,
    reproduced operation for operation:

        theta_dot' = clip(theta_dot + (3 g / (2 l) sin(theta) + 3 / (m l^2) u) dt, +-max_speed)
        theta'     = theta + theta_dot' dt

    With ``update="integrator"`` (the default) the period is integrated by ``integrator`` (RK4,
    10 substeps) and theta_dot is then clipped to +-max_speed, so both updates share Gymnasium's
    state space. Without input the rod conserves E = m l^2 theta_dot^2 / 6 + m g (l/2) cos(theta)
    (:meth:`Pendulum.energy`); from rest upright it reaches 7.75 rad/s hanging, below the limit.

Parameters
    g = 10 m/s^2, m = 1 kg, l = 1 m, max_speed = 8 rad/s, max_torque = 2 N m, dt = 0.05 s
    (Gymnasium Pendulum-v1 ``__init__``; the quadrotor altitude thesis, table 3.2).

Tasks
    ``pendulum-swingup`` (:mod:`loopfit.tasks.pendulum`): Gymnasium's cost, 200-cycle episodes.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields
from typing import Literal

import numpy as np

from loopfit.plants.base import Integrator, Plant, Variable

PendulumUpdate = Literal["integrator", "gymnasium"]


@dataclass(frozen=True)
class PendulumParams:
    """Physical parameters of Gymnasium's pendulum (SI units)."""

    gravity_m_s2: float = 10.0
    mass_kg: float = 1.0
    length_m: float = 1.0
    max_speed_rad_s: float = 8.0
    max_torque_n_m: float = 2.0

    def __post_init__(self) -> None:
        for f, value in zip(fields(self), astuple(self), strict=True):
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(
                    f"PendulumParams.{f.name} must be a positive finite number, got {value!r}"
                )


def angle_normalize(theta: np.ndarray) -> np.ndarray:
    """Wrap angles to [-pi, pi) as Gymnasium's ``angle_normalize`` does."""
    return ((np.asarray(theta) + np.pi) % (2.0 * np.pi)) - np.pi


class Pendulum(Plant):
    """Gymnasium's pendulum; see the module docstring for equations, units and sources."""

    name = "pendulum"
    state_variables = (
        Variable("theta", "rad", "angle from upright, counter-clockwise, not wrapped"),
        Variable("theta_dot", "rad/s", "angular velocity"),
    )
    input_variables = (Variable("torque", "N m", "joint torque, counter-clockwise positive"),)

    def __init__(
        self,
        params: PendulumParams | None = None,
        dt_s: float = 0.05,
        integrator: Integrator | None = None,
        update: PendulumUpdate = "integrator",
    ) -> None:
        if update not in ("integrator", "gymnasium"):
            raise ValueError(f"Pendulum update must be 'integrator' or 'gymnasium', got {update!r}")
        super().__init__(params or PendulumParams(), dt_s, integrator or Integrator("rk4", 10))
        self.update: PendulumUpdate = update

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: PendulumParams) -> np.ndarray:
        g, m, l = params.gravity_m_s2, params.mass_kg, params.length_m
        theta, theta_dot = x[:, 0], x[:, 1]
        theta_acc = 3.0 * g / (2.0 * l) * np.sin(theta) + 3.0 / (m * l**2) * u[:, 0]
        return np.stack([theta_dot, theta_acc], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = self.check_batch(x, u)
        p = self.params
        u = np.clip(u, -p.max_torque_n_m, p.max_torque_n_m)
        if self.update == "gymnasium":
            g, m, l, dt = p.gravity_m_s2, p.mass_kg, p.length_m, self.dt_s
            th, thdot = x[:, 0], x[:, 1]
            # Same operations in the same order as Gymnasium's PendulumEnv.step.
            new_thdot = thdot + (3 * g / (2 * l) * np.sin(th) + 3.0 / (m * l**2) * u[:, 0]) * dt
            new_thdot = np.clip(new_thdot, -p.max_speed_rad_s, p.max_speed_rad_s)
            new_th = th + new_thdot * dt
            return np.stack([new_th, new_thdot], axis=1)
        x_next = self.integrator.step(self.derivatives, x, u, p, self.dt_s)
        x_next[:, 1] = np.clip(x_next[:, 1], -p.max_speed_rad_s, p.max_speed_rad_s)
        return x_next

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Mechanical energy [J] of each state of a batch (B, 2); m g l / 2 at rest upright."""
        x = np.asarray(x, dtype=np.float64)
        g, m, l = self.params.gravity_m_s2, self.params.mass_kg, self.params.length_m
        return m * l**2 * x[:, 1] ** 2 / 6.0 + m * g * l / 2.0 * np.cos(x[:, 0])
