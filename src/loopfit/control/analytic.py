"""Analytical nonlinear controllers derived from a plant's equations.

:class:`CstrLinearisingController` is the reactor's analytical nonlinear controller of Riedmiller,
Neural RL for Control (lecture slides) ("Control of a chemical reaction by heating/cooling",
compared there with a linear and a neural RL controller). The slides' formula u = -k(y) y leaves its
constants C_0, C_1, C_2 unstated, so we derive the controller of the same kind for our reactor model
(Uppal, Ray & Poore 1974 with Hoo & Kantor's parameters, :mod:`loopfit.plants.cstr`) by exact
linearisation of the temperature dynamics, the construction of Hoo & Kantor (1985) "An exothermic
continuous stirred tank reactor is feedback equivalent to a linear system":

    x2_dot = -x2 + B r(x1, x2) - beta (x2 - h)   and we ask for   x2_dot = -lambda (x2 - x2_d)
    =>  h* = x2 + (x2 - B r(x1, x2) - lambda (x2 - x2_d)) / beta

The plant's input is the increment of h, so the controller returns dh = h* - h, limited to the
largest increment of the action set (and mapped onto it by
:class:`~loopfit.control.base.NearestAction` for the discrete task).

:class:`MaglevScheduledLQR` is the magnetic levitation's designed baseline: a discrete LQR on the
ball-and-coil model linearised at one air gap, applied around the equilibrium of whatever
set-point the observation carries (gain fixed, operating point scheduled on d_d = d + e).
"""

from __future__ import annotations

import control
import numpy as np

from loopfit.control.base import Controller
from loopfit.control.designed import register_designed
from loopfit.plants.cstr import CstrParams
from loopfit.plants.maglev import MaglevParams
from loopfit.tasks.base import Task


class CstrLinearisingController(Controller):
    """dh = clip(h* - h, -max_step, max_step) on observations (x1, x2, h) (see module doc).

    ``rate`` is lambda [1 / residence time], the closed-loop rate of the temperature error.
    The default 0.3 respects the slides' slew limit of 0.05 per cycle of 0.1 residence times
    (at lambda = 1 the limited increments cannot follow h*: docs/design-notes.md).
    """

    def __init__(
        self, params: CstrParams, x2_d: float, rate: float = 0.3, max_step: float = 0.05
    ) -> None:
        if not (rate > 0 and max_step > 0):
            raise ValueError(f"rate and max_step must be positive, got {rate!r}, {max_step!r}")
        self.params, self.x2_d, self.rate, self.max_step = params, float(x2_d), rate, max_step

    def heating_target(self, observations: np.ndarray) -> np.ndarray:
        """h* that makes the temperature error decay at ``rate``, shape (B,)."""
        p = self.params
        x1, x2 = observations[:, 0], observations[:, 1]
        r = p.damkoehler * x1 * np.exp(x2 / (1.0 + x2 / p.activation_energy))
        wanted = -self.rate * (x2 - self.x2_d)
        return x2 + (x2 - p.heat_of_reaction * r + wanted) / p.heat_transfer

    def act(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        step = self.heating_target(obs) - obs[:, 2]
        return np.clip(step, -self.max_step, self.max_step)[:, None]


class MaglevScheduledLQR(Controller):
    """V = V_eq(d_d) - K (d - d_d, d_dot, I - I_eq(d_d)) on observations (d, d_dot, I, e).

    ``K`` is the discrete LQR gain (``control.dlqr``, zero-order hold at ``dt_s``) of the
    three-state ball-and-coil model (:mod:`loopfit.plants.maglev`) linearised at the air gap
    ``design_gap_m``:

        d_ddot = (K_m I0^2 / (m d0^3)) (d - d0) - (K_m I0 / (m d0^2)) (I - I0)
        I_dot  = (V - V0) / L - (R / L) (I - I0)

    The set-point d_d = d + e moves only the operating point (I_eq(d_d), V_eq(d_d)), not the
    gain. The error e is left out of the design: with e_dot = -d_dot it adds an uncontrollable
    mode (d + e is constant), which the Riccati equation does not admit. Weights in SI units
    (m, m/s, A; V): defaults Q = diag(1e4, 1e2, 1), R = 0.01 (chosen by a scan,
    docs/design-notes.md). The output is clipped to [u_min, u_max].
    """

    def __init__(
        self,
        params: MaglevParams,
        dt_s: float,
        design_gap_m: float = 0.007,
        state_weights: tuple[float, float, float] = (1e4, 1e2, 1.0),
        input_weight: float = 0.01,
        u_min: float = 0.0,
        u_max: float = np.inf,
    ) -> None:
        if not (np.isfinite(design_gap_m) and design_gap_m > 0):
            raise ValueError(f"design_gap_m must be a positive gap in m, got {design_gap_m!r}")
        if u_min > u_max:
            raise ValueError(f"need u_min <= u_max, got {u_min!r} > {u_max!r}")
        self.params, self.u_min, self.u_max = params, float(u_min), float(u_max)
        m, k_m = params.ball_mass_kg, params.force_constant_n_m2_a2
        d0, i0 = design_gap_m, float(params.equilibrium_current_a(design_gap_m))
        inductance, resistance = params.inductance_h, params.resistance_ohm
        a = np.array(
            [
                [0.0, 1.0, 0.0],
                [k_m * i0**2 / (m * d0**3), 0.0, -k_m * i0 / (m * d0**2)],
                [0.0, 0.0, -resistance / inductance],
            ]
        )
        b = np.array([[0.0], [0.0], [1.0 / inductance]])
        discrete = control.c2d(control.ss(a, b, np.eye(3), np.zeros((3, 1))), dt_s)
        gain, _, _ = control.dlqr(
            discrete.A, discrete.B, np.diag(state_weights), np.array([[input_weight]])
        )
        self.K = np.asarray(gain, dtype=np.float64)[0]

    def act(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        gap, speed, current, error = obs.T
        set_point = gap + error
        current_eq = self.params.equilibrium_current_a(set_point)
        deviation = np.stack([gap - set_point, speed, current - current_eq], axis=1)
        voltage = self.params.resistance_ohm * current_eq - deviation @ self.K
        return np.clip(voltage, self.u_min, self.u_max)[:, None]


@register_designed("cstr-linearising", "analytical nonlinear")
def cstr_linearising_for(task: Task) -> CstrLinearisingController:
    """The reactor's linearising controller towards the centre of the task's goal in x2."""
    if task.goal is None:
        raise ValueError(f"task {task.name!r} has no goal set to take the set-point x2_d from")
    x2_d = float(task.goal.centre()[task.plant.state_index("x2")])
    return CstrLinearisingController(task.plant.params, x2_d)


@register_designed("maglev-scheduled-lqr", "LQR (set-point scheduled)", lqr=True)
def maglev_scheduled_lqr_for(task: Task) -> MaglevScheduledLQR:
    """The maglev's set-point-scheduled LQR, its voltage clipped to the task's action span."""
    u_min, u_max = task.actions.min(axis=0), task.actions.max(axis=0)
    return MaglevScheduledLQR(
        task.plant.params, task.plant.dt_s, u_min=float(u_min[0]), u_max=float(u_max[0])
    )
