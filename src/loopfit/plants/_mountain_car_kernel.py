"""Compiled batched RK4 step of the car on the hill (``MountainCar``).

Why this module exists
----------------------
The numpy step of :meth:`MountainCar.step` makes some forty small numpy calls per RK4 substep
(four stages of the branch-wise derivatives, the branch selection, the search for rows that
cross p = 0), about 5 ms per control cycle whatever the batch size. This module computes the
same step in one numba loop over the batch (the profile that asked for it:
docs/design-notes.md).

Same arithmetic, same result
----------------------------
Every operation is written in the order of the numpy path (``_branch_derivatives``,
``_rk4_branch`` and ``MountainCar._split_substep``), with no ``fastmath``, so that each
element goes through the same IEEE-754 operations: the two paths agree to the last bit
(tests/plants/test_mountain_car.py checks equality on random states, crossings of p = 0
included). That keeps runs recorded with the numpy path reproducible.

* Each substep integrates on the branch of H on which it starts (``left``: p < 0, the
  parabola), extended smoothly past p = 0.
* A substep that ends on the other side is split: the crossing time tau is guessed linearly
  and refined by four Newton steps on p(tau) = 0 of the same RK4 map (clipped to [0, h]; a
  step is skipped where the speed is below 1e-12), the state at tau is put at p = 0, and the
  rest of the substep, h - tau, continues on the other branch.

Dynamics (Ernst, Geurts & Wehenkel 2005, appendix C.2; see :mod:`loopfit.plants.mountain_car`)
----------------------------------------------------------------------------------------------
p_ddot = u / (m (1 + H'^2)) - H' (g + v^2 H'') / (1 + H'^2)   [m/s^2]

or, with ``force_along_track`` (CLS^2), u / (m sqrt(1 + H'^2)) as the first term; H'(p) = 2 p
+ 1 and H''(p) = 2 for p < 0, (1 + 5 p^2)^(-3/2) and -15 p (1 + 5 p^2)^(-5/2) for p >= 0.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from loopfit.plants._kernels import batch_arguments

__all__ = ["mountain_car_rk4_step"]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _acc(
    p: float, v: float, u: float, left: bool, gravity: float, mass: float, along: bool
) -> float:
    """p_ddot [m/s^2] on the branch ``left`` (as ``_branch_derivatives``, op for op)."""
    r = 1.0 + 5.0 * p * p
    r_m15 = 1.0 / (r * math.sqrt(r))
    if left:
        slope = 2.0 * p + 1.0
        curvature = 2.0
    else:
        slope = r_m15
        curvature = -15.0 * p * r_m15 / r
    stretch = 1.0 + slope * slope
    drive = u / (mass * math.sqrt(stretch)) if along else u / (mass * stretch)
    return drive - slope * (gravity + v * v * curvature) / stretch


@numba.njit(cache=True, error_model="numpy", inline="always")
def _rk4(
    p: float,
    v: float,
    u: float,
    left: bool,
    h: float,
    gravity: float,
    mass: float,
    along: bool,
) -> tuple[float, float]:
    """One classic RK4 step of length ``h`` [s] on a fixed branch (as ``_rk4_branch``)."""
    hh = 0.5 * h
    a1 = _acc(p, v, u, left, gravity, mass, along)
    p2, v2 = p + hh * v, v + hh * a1
    a2 = _acc(p2, v2, u, left, gravity, mass, along)
    p3, v3 = p + hh * v2, v + hh * a2
    a3 = _acc(p3, v3, u, left, gravity, mass, along)
    p4, v4 = p + h * v3, v + h * a3
    a4 = _acc(p4, v4, u, left, gravity, mass, along)
    h6 = h / 6.0
    return (
        p + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4),
        v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
    )


@numba.njit(cache=True, error_model="numpy")
def _step_jit(
    x: np.ndarray,
    force: np.ndarray,
    gravity: float,
    mass: float,
    along: bool,
    dt: float,
    substeps: int,
) -> np.ndarray:
    """Jitted driver: states (B, 2) [m, m/s], forces (B,) [N] -> new states (B, 2)."""
    n = x.shape[0]
    out = np.empty((n, 2), dtype=np.float64)
    h = dt / substeps
    for i in range(n):
        p, v, u = x[i, 0], x[i, 1], force[i]
        for _ in range(substeps):
            left = p < 0.0
            p1, v1 = _rk4(p, v, u, left, h, gravity, mass, along)
            if (p1 < 0.0) != left:  # crossed p = 0 within the substep: split it there
                tau = min(max(h * p / (p - p1), 0.0), h)
                for _ in range(4):
                    y0, speed = _rk4(p, v, u, left, tau, gravity, mass, along)
                    if abs(speed) > 1e-12:
                        tau = tau - y0 / speed
                    tau = min(max(tau, 0.0), h)
                _, v_zero = _rk4(p, v, u, left, tau, gravity, mass, along)
                p1, v1 = _rk4(0.0, v_zero, u, not left, h - tau, gravity, mass, along)
            p, v = p1, v1
        out[i, 0] = p
        out[i, 1] = v
    return out


def mountain_car_rk4_step(
    x: np.ndarray,
    force: np.ndarray,
    params: tuple[float, float, bool],
    dt: float,
    substeps: int,
) -> np.ndarray:
    """Advance a batch of car states by ``dt`` with ``substeps`` RK4 substeps, split at p = 0.

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 2)
        States ``(p [m], v [m/s])``; any layout and float dtype (copied where needed).
    force : numpy.ndarray, shape (B,)
        Engine force [N], held over ``dt``; a scalar is broadcast.
    params : (gravity [m/s^2], mass [kg], force_along_track)
        The fields of :class:`loopfit.plants.mountain_car.MountainCarParams` in order.
    dt : float
        Control period [s].
    substeps : int
        Number of equal RK4 substeps of length ``dt / substeps`` [s].

    Returns
    -------
    numpy.ndarray, shape (B, 2)
        New states (a new array; the inputs are not modified).
    """
    xa, fa, n_sub = batch_arguments(x, force, 2, substeps)
    gravity, mass, along = params
    return _step_jit(xa, fa, float(gravity), float(mass), bool(along), float(dt), n_sub)
