"""Discrete PID control, batched, with anti-windup, output limits, quantisation and feed-forward.

For each channel j, with error e_j = setpoint_j - y_j on observed variable y_j (one column of
the observation) and control period dt:

    I_j(t)   = clip(I_j(t-1) + e_j(t) dt, -windup_j, +windup_j)           (clamping anti-windup)
    D_j(t)   = (e_j(t) - e_j(t-1)) / dt        derivative on the error, or
             = -(y_j(t) - y_j(t-1)) / dt       derivative on the measurement (no set-point kick)
    u(t)     = bias + sum_j (kp_j e_j(t) + ki_j I_j(t) + kd_j D_j(t))
    u(t)     = quantise(clip(u(t), u_min, u_max))

The derivative is zero in an episode's first cycle. One channel is the classic PID (the quadrotor
altitude thesis, sect. 4.3: the altitude PID with the integrator clamped at 0.5 and the hover input
v_g as feed-forward bias); several channels give PID-style state feedback such as a PD on the pole
angle plus a PD on the cart position.

Gains may be given per episode (arrays of shape (B,) per gain), so a whole population of gain
sets is evaluated in one batched closed-loop run (see :mod:`loopfit.learn.pid_tuning`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from loopfit.control.base import Controller, IncrementalOutput
from loopfit.tasks.profile import PIDChannel, PIDStructure

__all__ = ["PID", "PIDChannel", "PIDSetup"]


class PID(Controller):
    """Batched discrete PID over one or more channels (see the module doc).

    Parameters
    ----------
    gains
        (kp, ki, kd) per channel: shape (3,) for one channel, (C, 3) for C channels, or with a
        leading episode axis (B, C, 3) for per-episode gains.
    channels
        The :class:`PIDChannel` of each gain row.
    dt_s
        Control period [s].
    bias
        Feed-forward input added to the PID output (the quadrotor altitude thesis's hover pwm v_g).
    u_min, u_max
        Output limits.
    quantum
        If given, the output is rounded to the grid ``u_min + k * quantum`` (an 8-bit pwm:
        ``u_min=0, quantum=1``).
    """

    def __init__(
        self,
        gains: np.ndarray | Sequence[float],
        channels: Sequence[PIDChannel] | PIDChannel,
        dt_s: float,
        bias: float = 0.0,
        u_min: float = -np.inf,
        u_max: float = np.inf,
        quantum: float | None = None,
    ) -> None:
        self.channels = (channels,) if isinstance(channels, PIDChannel) else tuple(channels)
        C = len(self.channels)
        g = np.asarray(gains, dtype=np.float64)
        if g.shape == (3,) and C == 1:
            g = g[None, :]
        if g.shape[-2:] != (C, 3) or g.ndim not in (2, 3):
            raise ValueError(
                f"gains must have shape ({C}, 3) or (B, {C}, 3) for {C} channel(s), got {g.shape}"
            )
        if not np.all(np.isfinite(g)):
            raise ValueError("gains must be finite")
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        if quantum is not None and not (quantum > 0 and np.isfinite(u_min)):
            raise ValueError(f"quantum needs a positive step and a finite u_min, got {quantum!r}")
        if not u_min < u_max:
            raise ValueError(f"need u_min < u_max, got {u_min!r}, {u_max!r}")
        self.gains = g
        self.dt_s, self.bias = float(dt_s), float(bias)
        self.u_min, self.u_max, self.quantum = float(u_min), float(u_max), quantum
        self.index = np.array([c.index for c in self.channels])
        self.setpoint = np.array([c.setpoint for c in self.channels])
        self.windup = np.array([c.windup for c in self.channels])
        self.on_measurement = np.array([c.derivative_on == "measurement" for c in self.channels])
        self.reset(g.shape[0] if g.ndim == 3 else 1)

    def reset(self, n_episodes: int) -> None:
        if self.gains.ndim == 3 and n_episodes != self.gains.shape[0]:
            raise ValueError(
                f"per-episode gains are for {self.gains.shape[0]} episodes, got {n_episodes}"
            )
        C = len(self.channels)
        self._gains = (
            self.gains.copy()
            if self.gains.ndim == 3
            else np.repeat(self.gains[None], n_episodes, 0)
        )
        self.integral = np.zeros((n_episodes, C))
        self._last_error = np.zeros((n_episodes, C))
        self._last_y = np.zeros((n_episodes, C))
        self._started = np.zeros(n_episodes, bool)

    def select(self, keep: np.ndarray) -> None:
        self._gains = self._gains[keep]
        self.integral = self.integral[keep]
        self._last_error = self._last_error[keep]
        self._last_y = self._last_y[keep]
        self._started = self._started[keep]

    def act(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] <= self.index.max():
            raise ValueError(
                f"observations must have shape (B, > {self.index.max()}), got {obs.shape}"
            )
        if len(obs) != len(self.integral):
            raise ValueError(f"expected {len(self.integral)} observations, got {len(obs)}")
        y = obs[:, self.index]
        error = self.setpoint - y
        self.integral = np.clip(self.integral + error * self.dt_s, -self.windup, self.windup)
        d_error = (error - self._last_error) / self.dt_s
        d_measurement = -(y - self._last_y) / self.dt_s
        derivative = np.where(self.on_measurement, d_measurement, d_error)
        derivative[~self._started] = 0.0
        self._last_error, self._last_y = error, y
        self._started[:] = True
        kp, ki, kd = self._gains[..., 0], self._gains[..., 1], self._gains[..., 2]
        u = self.bias + np.sum(kp * error + ki * self.integral + kd * derivative, axis=1)
        u = np.clip(u, self.u_min, self.u_max)
        if self.quantum is not None:
            u = self.u_min + np.round((u - self.u_min) / self.quantum) * self.quantum
            u = np.clip(u, self.u_min, self.u_max)
        return u[:, None]


@dataclass(frozen=True)
class PIDSetup(PIDStructure):
    """A :class:`~loopfit.tasks.profile.PIDStructure` that builds its controller."""

    @classmethod
    def of(cls, structure: PIDStructure) -> PIDSetup:
        """The setup of a structure recorded in a task profile."""
        return cls(**{f.name: getattr(structure, f.name) for f in fields(structure)})

    def controller(self, gains: np.ndarray, dt_s: float) -> Controller:
        """The PID with ``gains`` (C, 3) or (B, C, 3) at control period ``dt_s`` [s]."""
        pid = PID(gains, self.channels, dt_s, self.bias, self.u_min, self.u_max, self.quantum)
        if self.increment_of is None:
            return pid
        return IncrementalOutput(pid, self.increment_of, self.max_step)
