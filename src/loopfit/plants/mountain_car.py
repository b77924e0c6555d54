"""The mountain car (car on the hill): a point mass pushed along a hill-shaped track.

Description
    Moore (1990) "Efficient memory-based learning for robot control" (PhD thesis, Cambridge),
    in the form of Ernst, Geurts & Wehenkel (2005) "Tree-based batch mode reinforcement learning"
    (JMLR 6, appendix C.2, "car on the hill") and of the CLS^2 ``MountainCar`` plant used by
    Riedmiller (2005) "Neural Fitted Q Iteration" (ECML, sect. 3.2). A car, modelled as a point
    mass, moves on the curve y = H(p); its engine is too weak to climb the right-hand hill
    directly, so it must first swing back up the left slope.

State (SI units)
    ``p`` horizontal position [m], ``v`` = dp/dt horizontal velocity [m/s].

Input
    ``force`` [N]; NFQ 2005 and Ernst 2005 use u in {-4, +4}.

Dynamics
    H(p)   = p^2 + p               for p < 0
           = p / sqrt(1 + 5 p^2)   for p >= 0
    H'(p)  = 2 p + 1               for p < 0,   (1 + 5 p^2)^(-3/2)        for p >= 0
    H''(p) = 2                     for p < 0,   -15 p (1 + 5 p^2)^(-5/2)  for p >= 0

    p_ddot = u / (m (1 + H'^2)) - g H' / (1 + H'^2) - v^2 H' H'' / (1 + H'^2)

    (Ernst 2005, appendix C.2.) This is Lagrange's equation of a point mass on the curve with
    kinetic energy m v^2 (1 + H'^2) / 2 and potential energy m g H(p), and u the generalised
    force on p (a horizontal force). With u = 0 the energy

        E = m v^2 (1 + H'(p)^2) / 2 + m g H(p)

    is conserved (:meth:`MountainCar.energy`; checked in tests/plants/test_mountain_car.py).
    The CLS^2 header (``MountainCar::f``) writes the input term as F cos(a) / m with
    tan(a) = H', i.e. F / (m sqrt(1 + H'^2)): a force along the track.
    ``MountainCarParams(force_along_track=True)`` selects that form; the default is Ernst's.
    H'' jumps from 2 to 0 at p = 0 (H and H' are continuous), so p_ddot jumps by v^2 / 2 there.
    A plain fixed-step RK4 loses its order on a substep across p = 0 (energy drifts by about
    2e-3 in 10 s); :meth:`MountainCar.step` splits such substeps at the crossing and keeps
    the energy to 1e-7 (tests/plants/test_mountain_car.py).

Parameters
    m = 1 kg, g = 9.81 m/s^2 (Ernst 2005 appendix C.2), dt = 0.05 s (CLS^2
    ``MountainCar`` default ``delta_t``; NFQ 2005). Ernst 2005 uses dt = 0.1 s, integrated by
    Euler steps of 0.001 s. Default integration: RK4 with 10 substeps (h = 5 ms), split at
    p = 0; within 1e-7 of an adaptive DOP853 integration over one period.

Tasks
    ``mountaincar`` (:mod:`loopfit.tasks.mountain_car`): minimum time to p >= 0.7, failure
    p < -1; ``mountaincar-speed-limit`` also fails abs(v) > 3 (Ernst 2005).

Version history
    v0: first version (loopfit 0.1). The RK4 step became a compiled loop with the same bits
    (2026-12-18).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopfit.plants._mountain_car_kernel import mountain_car_rk4_step
from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class MountainCarParams:
    """Physical parameters of the car on the hill (SI units)."""

    gravity_m_s2: float = 9.81
    mass_kg: float = 1.0
    force_along_track: bool = False

    def __post_init__(self) -> None:
        for name in ("gravity_m_s2", "mass_kg"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(
                    f"MountainCarParams.{name} must be a positive finite number, got {value!r}"
                )
        if not isinstance(self.force_along_track, bool):
            raise ValueError(
                "MountainCarParams.force_along_track must be True (force along the track, "
                f"CLS^2) or False (horizontal force, Ernst 2005), got {self.force_along_track!r}"
            )


def hill(p: np.ndarray) -> np.ndarray:
    """Track height H(p) [m]."""
    p = np.asarray(p, dtype=np.float64)
    return np.where(p < 0.0, p**2 + p, p / np.sqrt(1.0 + 5.0 * p**2))


def hill_slope(p: np.ndarray) -> np.ndarray:
    """H'(p) [1]."""
    p = np.asarray(p, dtype=np.float64)
    return np.where(p < 0.0, 2.0 * p + 1.0, (1.0 + 5.0 * p**2) ** -1.5)


def hill_curvature(p: np.ndarray) -> np.ndarray:
    """H''(p) [1/m]."""
    p = np.asarray(p, dtype=np.float64)
    return np.where(p < 0.0, 2.0, -15.0 * p * (1.0 + 5.0 * p**2) ** -2.5)


class MountainCar(Plant):
    """Car on the hill; see the module docstring for equations, units and sources."""

    name = "mountain_car"
    state_variables = (
        Variable("p", "m", "horizontal position of the car"),
        Variable("v", "m/s", "horizontal velocity of the car"),
    )
    input_variables = (Variable("force", "N", "engine force, positive towards +p"),)

    def __init__(
        self,
        params: MountainCarParams | None = None,
        dt_s: float = 0.05,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or MountainCarParams(), dt_s, integrator or Integrator("rk4", 10))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: MountainCarParams) -> np.ndarray:
        return _branch_derivatives(x, u, params, x[:, 0] < 0.0)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """One control period; RK4 substeps that cross p = 0 are split at the crossing.

        The acceleration jumps at p = 0 (by v^2 H'/(1 + H'^2) = v^2 / 2, from the jump of H''),
        so a substep that straddles p = 0 would lose RK4's order (errors of order 1e-3 m/s per
        crossing at the default step). Each substep therefore integrates with the branch of H on
        which it starts, extended smoothly past p = 0; where it ends on the other side, the
        crossing time is found by Newton's method on the same RK4 map, and the rest of the
        substep continues from p = 0 with the other branch. Other integrators step as usual.
        The RK4 step runs in a compiled loop (:mod:`loopfit.plants._mountain_car_kernel`) that
        gives the same bits as :meth:`numpy_step`.
        """
        if self.integrator.method != "rk4":
            return super().step(x, u)
        x, u = self.check_batch(x, u)
        params = (self.params.gravity_m_s2, self.params.mass_kg, self.params.force_along_track)
        return mountain_car_rk4_step(x, u[:, 0], params, self.dt_s, self.integrator.substeps)

    def numpy_step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """:meth:`step` in numpy (RK4 only): the reference that the compiled loop
        (:mod:`loopfit.plants._mountain_car_kernel`) repeats to the last bit, about 5 ms per
        control cycle whatever the batch size."""
        x, u = self.check_batch(x, u)
        h = self.dt_s / self.integrator.substeps
        s = x
        for _ in range(self.integrator.substeps):
            left = s[:, 0] < 0.0
            s_new = _rk4_branch(s, u, self.params, left, h)
            cross = np.flatnonzero((s_new[:, 0] < 0.0) != left)
            if cross.size:
                s_new[cross] = self._split_substep(s[cross], u[cross], left[cross], h)
            s = s_new
        return s

    def _split_substep(
        self, s: np.ndarray, u: np.ndarray, left: np.ndarray, h: float
    ) -> np.ndarray:
        """Integrate rows that cross p = 0 within a substep: to the crossing, then beyond."""
        p0 = s[:, 0]
        p1 = _rk4_branch(s, u, self.params, left, h)[:, 0]
        tau = np.clip(h * p0 / (p0 - p1), 0.0, h)  # linear guess, then Newton on p(tau) = 0
        for _ in range(4):
            y = _rk4_branch(s, u, self.params, left, tau)
            speed = y[:, 1]
            ok = np.abs(speed) > 1e-12
            tau = np.where(ok, tau - y[:, 0] / np.where(ok, speed, 1.0), tau)
            tau = np.clip(tau, 0.0, h)
        at_zero = _rk4_branch(s, u, self.params, left, tau)
        at_zero[:, 0] = 0.0
        return _rk4_branch(at_zero, u, self.params, ~left, h - tau)

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Mechanical energy [J] of each state of a batch (B, 2); zero at rest at p = 0."""
        x = np.asarray(x, dtype=np.float64)
        g, m = self.params.gravity_m_s2, self.params.mass_kg
        p, v = x[:, 0], x[:, 1]
        return 0.5 * m * v**2 * (1.0 + hill_slope(p) ** 2) + m * g * hill(p)


def _branch_derivatives(
    x: np.ndarray, u: np.ndarray, params: MountainCarParams, left: np.ndarray
) -> np.ndarray:
    """Dynamics with the branch of H chosen per row (``left``: p < 0's parabola), not by p."""
    g, m = params.gravity_m_s2, params.mass_kg
    p, v = x[:, 0], x[:, 1]
    r = 1.0 + 5.0 * p * p
    r_m15 = 1.0 / (r * np.sqrt(r))  # (1 + 5 p^2)^(-3/2)
    slope = np.where(left, 2.0 * p + 1.0, r_m15)
    curvature = np.where(left, 2.0, -15.0 * p * r_m15 / r)
    stretch = 1.0 + slope**2
    if params.force_along_track:
        drive = u[:, 0] / (m * np.sqrt(stretch))
    else:
        drive = u[:, 0] / (m * stretch)
    acc = drive - slope * (g + v * v * curvature) / stretch
    return np.stack([v, acc], axis=1)


def _rk4_branch(
    x: np.ndarray, u: np.ndarray, params: MountainCarParams, left: np.ndarray, h: float | np.ndarray
) -> np.ndarray:
    """One classic RK4 step of length ``h`` (scalar or per row) on fixed branches of H."""
    h = np.asarray(h, dtype=np.float64).reshape(-1, 1) if np.ndim(h) else h
    k1 = _branch_derivatives(x, u, params, left)
    k2 = _branch_derivatives(x + 0.5 * h * k1, u, params, left)
    k3 = _branch_derivatives(x + 0.5 * h * k2, u, params, left)
    k4 = _branch_derivatives(x + h * k3, u, params, left)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
