"""Compiled batched step of the LP03 pole (:class:`loopfit.plants.pole.Pole`).

Why this module exists
----------------------
The generic numpy RK4 of :mod:`loopfit.plants.base` costs ~16 ms per control cycle for a batch
of 1000 pole states (10 substeps x 4 stages, each a dozen numpy calls), so evaluating a policy on
1000 episodes of 3000 cycles takes about a minute. This module computes the same step in one
numba loop per substep that LLVM auto-vectorises, in the way of the cart-pole kernel
(:mod:`loopfit.plants._kernels`, whose module docstring has the details):

* sin/cos by the branch-free fdlibm polynomials :func:`loopfit.plants._kernels._sincos_poly`,
  valid for ``|theta| <= 1e5`` rad; :func:`loopfit.plants._kernels._fast_ok` flags the stage
  angles outside that range (and nan/inf), and a flagged element's substep is recomputed
  afterwards in a scalar pass with libm ``math.sin`` / ``math.cos`` (nan -> nan, inf -> nan);
* a (2, B) structure-of-arrays work buffer, double-buffered, so that a flagged element can be
  recomputed from its untouched substep input;
* the arithmetic in the order of ``Pole.derivatives`` and :func:`loopfit.plants.base.rk4_step` /
  :func:`loopfit.plants.base.euler_step`, so that the two paths differ only by the last bits of
  sin/cos (tests/plants/test_pole.py holds them together to 1e-12). ``sin(2 theta) / 2`` is
  computed as ``sin(theta) cos(theta)``, equal up to rounding.

Dynamics (LP03 sect. 5.1)
-------------------------
alpha      = 1 / (m + M)                                              [1/kg]
theta_ddot = (g sin(theta) - alpha m l theta_dot^2 sin(2 theta) / 2 - alpha cos(theta) u)
             / (4 l / 3 - alpha m l cos^2(theta))                     [rad/s^2]

with pole mass ``m`` [kg], cart mass ``M`` [kg], hinge-to-centre-of-mass length ``l`` [m],
gravity ``g`` [m/s^2] and the force ``u`` [N] on the cart held over the cycle (zero-order hold).

Sources
-------
* M. G. Lagoudakis and R. Parr, "Least-Squares Policy Iteration", JMLR 4, 2003, sect. 5.1
  (the model); H. O. Wang, K. Tanaka and M. F. Griffin, "An approach to fuzzy control of
  nonlinear systems: stability and design issues", IEEE Trans. Fuzzy Systems 4(1), 1996.
* Sun Microsystems fdlibm 5.3 / FreeBSD msun (the sin/cos kernels, see
  :mod:`loopfit.plants._kernels`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from loopfit.plants._kernels import _fast_ok, _sincos_poly, batch_arguments

__all__ = ["pole_step"]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _pole_acc(
    theta_dot: float,
    sin_th: float,
    cos_th: float,
    force: float,
    gravity: float,
    alpha: float,
    aml: float,
    four_l_3: float,
) -> float:
    """theta_ddot [rad/s^2] of one state; ``aml`` = alpha m l [m], ``four_l_3`` = 4 l / 3 [m].

    Same operation order as ``Pole.derivatives`` (``x * sin(2 theta) / 2`` is
    ``x * (sin theta cos theta)`` exactly when sin and cos are given, scaling by 2 being exact).
    """
    numerator = (
        gravity * sin_th
        - (aml * (theta_dot * theta_dot)) * (sin_th * cos_th)
        - (alpha * cos_th) * force
    )
    return numerator / (four_l_3 - aml * (cos_th * cos_th))


@numba.njit(cache=True, error_model="numpy", inline="always")
def _sc(theta: float, use_libm: bool) -> tuple[float, float]:
    """(sin, cos) of ``theta`` [rad]: libm when ``use_libm``, else the vectorisable polynomial."""
    if use_libm:
        return math.sin(theta), math.cos(theta)
    return _sincos_poly(theta)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _rk4_elem(
    th: float,
    th_dot: float,
    force: float,
    h: float,
    gravity: float,
    alpha: float,
    aml: float,
    four_l_3: float,
    use_libm: bool,
) -> tuple[float, float, bool]:
    """One classic RK4 substep of length ``h`` [s] for one state, and the sin/cos range flag.

    The flag is True if every stage angle lay in the range of the polynomial sin/cos.
    """
    hh = 0.5 * h
    s, c = _sc(th, use_libm)
    ok = _fast_ok(th)
    b1 = _pole_acc(th_dot, s, c, force, gravity, alpha, aml, four_l_3)
    th2 = th + hh * th_dot
    thd2 = th_dot + hh * b1
    s, c = _sc(th2, use_libm)
    ok = ok & _fast_ok(th2)
    b2 = _pole_acc(thd2, s, c, force, gravity, alpha, aml, four_l_3)
    th3 = th + hh * thd2
    thd3 = th_dot + hh * b2
    s, c = _sc(th3, use_libm)
    ok = ok & _fast_ok(th3)
    b3 = _pole_acc(thd3, s, c, force, gravity, alpha, aml, four_l_3)
    th4 = th + h * thd3
    thd4 = th_dot + h * b3
    s, c = _sc(th4, use_libm)
    ok = ok & _fast_ok(th4)
    b4 = _pole_acc(thd4, s, c, force, gravity, alpha, aml, four_l_3)
    h6 = h / 6.0
    th_new = th + h6 * (th_dot + 2.0 * thd2 + 2.0 * thd3 + thd4)
    thd_new = th_dot + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    return th_new, thd_new, ok


@numba.njit(cache=True, error_model="numpy", inline="always")
def _euler_elem(
    th: float,
    th_dot: float,
    force: float,
    h: float,
    gravity: float,
    alpha: float,
    aml: float,
    four_l_3: float,
    use_libm: bool,
) -> tuple[float, float, bool]:
    """One explicit Euler substep of length ``h`` [s] for one state, and the range flag."""
    s, c = _sc(th, use_libm)
    acc = _pole_acc(th_dot, s, c, force, gravity, alpha, aml, four_l_3)
    return th + h * th_dot, th_dot + h * acc, _fast_ok(th)


@numba.njit(cache=True, error_model="numpy")
def _substep_soa(
    th: np.ndarray,
    th_dot: np.ndarray,
    force: np.ndarray,
    th_out: np.ndarray,
    th_dot_out: np.ndarray,
    ok_flags: np.ndarray,
    h: float,
    gravity: float,
    alpha: float,
    aml: float,
    four_l_3: float,
    rk4: bool,
) -> int:
    """One substep over the batch, (th, th_dot) -> (th_out, th_dot_out); returns the fix-ups.

    The loops are branch- and call-free so that LLVM vectorises them; elements with an
    out-of-range stage angle (``ok_flags[i] == 0``, a scratch array) are recomputed with libm
    afterwards from the untouched inputs.
    """
    n = th.shape[0]
    nbad = 0
    if rk4:
        for i in range(n):
            a, b, ok = _rk4_elem(
                th[i], th_dot[i], force[i], h, gravity, alpha, aml, four_l_3, False
            )
            th_out[i] = a
            th_dot_out[i] = b
            ok_flags[i] = 1 if ok else 0
            nbad += 0 if ok else 1
    else:
        for i in range(n):
            a, b, ok = _euler_elem(
                th[i], th_dot[i], force[i], h, gravity, alpha, aml, four_l_3, False
            )
            th_out[i] = a
            th_dot_out[i] = b
            ok_flags[i] = 1 if ok else 0
            nbad += 0 if ok else 1
    if nbad > 0:  # rare: |theta| > 1e5 rad or non-finite somewhere
        for i in range(n):
            if ok_flags[i] == 0:
                if rk4:
                    a, b, _ = _rk4_elem(
                        th[i], th_dot[i], force[i], h, gravity, alpha, aml, four_l_3, True
                    )
                else:
                    a, b, _ = _euler_elem(
                        th[i], th_dot[i], force[i], h, gravity, alpha, aml, four_l_3, True
                    )
                th_out[i] = a
                th_dot_out[i] = b
    return nbad


@numba.njit(cache=True, error_model="numpy")
def _pole_step_jit(
    x: np.ndarray,
    force: np.ndarray,
    gravity: float,
    mass_pole: float,
    mass_cart: float,
    length: float,
    dt: float,
    substeps: int,
    rk4: bool,
) -> np.ndarray:
    """Jitted driver: (B, 2) -> SoA (2, B) double buffer -> new (B, 2) array.

    ``x`` (B, 2) C-contiguous float64 states [rad, rad/s], ``force`` (B,) contiguous [N];
    gravity [m/s^2], masses [kg], length [m] (hinge to centre of mass), ``dt`` [s].
    """
    nb = x.shape[0]
    buf_a = np.empty((2, nb), dtype=np.float64)
    buf_b = np.empty((2, nb), dtype=np.float64)
    ok_flags = np.empty(nb, dtype=np.uint8)
    for i in range(nb):
        buf_a[0, i] = x[i, 0]
        buf_a[1, i] = x[i, 1]
    # the scalars as Pole.derivatives / PoleParams.alpha_1_kg / rk4_step form them
    h = dt / substeps
    alpha = 1.0 / (mass_pole + mass_cart)
    aml = alpha * mass_pole * length
    four_l_3 = 4.0 * length / 3.0
    src = buf_a
    dst = buf_b
    for _ in range(substeps):
        _substep_soa(
            src[0], src[1], force, dst[0], dst[1], ok_flags,
            h, gravity, alpha, aml, four_l_3, rk4,
        )  # fmt: skip
        src, dst = dst, src
    out = np.empty((nb, 2), dtype=np.float64)
    for i in range(nb):
        out[i, 0] = src[0, i]
        out[i, 1] = src[1, i]
    return out


def pole_step(
    x: np.ndarray,
    force: np.ndarray,
    params: tuple[float, float, float, float],
    dt: float,
    substeps: int,
    method: str = "rk4",
) -> np.ndarray:
    """Advance a batch of pole states by ``dt`` with ``substeps`` RK4 or Euler substeps.

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 2)
        States ``(theta [rad], theta_dot [rad/s])``; any layout and float dtype (copied to a
        C-contiguous float64 array where needed).
    force : numpy.ndarray, shape (B,)
        Horizontal force on the cart [N], held constant over ``dt`` (zero-order hold); a
        positive force decreases theta_ddot. A scalar is broadcast.
    params : tuple of 4 floats
        ``(gravity [m/s^2], mass_pole [kg], mass_cart [kg], length [m])``, the fields of
        :class:`loopfit.plants.pole.PoleParams` in order, e.g. ``(9.8, 2.0, 8.0, 0.5)``.
    dt : float
        Control period [s].
    substeps : int
        Number of equal substeps of length ``dt / substeps`` [s].
    method : {"rk4", "euler"}
        Classic fourth-order Runge-Kutta or explicit Euler, as
        :func:`loopfit.plants.base.rk4_step` / :func:`loopfit.plants.base.euler_step`.

    Returns
    -------
    numpy.ndarray, shape (B, 2)
        New states (a new array; the inputs are not modified).
    """
    xa, fa, n_sub = batch_arguments(x, force, 2, substeps)
    if method not in ("rk4", "euler"):
        raise ValueError(f"method must be 'rk4' or 'euler', got {method!r}")
    g, m, mc, length = (float(v) for v in params)
    return _pole_step_jit(xa, fa, g, m, mc, length, float(dt), n_sub, method == "rk4")
