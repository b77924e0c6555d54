"""The compiled forward of K small Q networks over row blocks (``nfq.GreedyQStack``).

Why: evaluating K = 20 policies on 1000 test starts each means 20,000 rows x 2 actions through
a 5-5-5-1 network every control cycle. Torch's per-network ``mm`` on 1000 x 5 matrices is far
from the arithmetic's cost (about 70 us per network), and ``bmm`` over (K, ...) weights only
loops the same per-matrix kernels. This pass does all blocks in one call, in float64, with
every loop running over the rows innermost so that LLVM vectorises it (as the cart-pole step in
:mod:`loopfit.plants._kernels`, whose llvmlite has no SVML: no libm calls in the hot loops).

Activations use exp(y) = (exp(y / 64))^64 with the Taylor polynomial of degree 15 on
|y / 64| <= 0.625 (|y| clamped to 40): relative error about 1e-13, far below the float32
rounding of the networks it stands in for (this pass's Q lies within 1e-10 of exact). The
argmin over actions goes to the lowest index on ties, as ``torch.argmin``.
"""

from __future__ import annotations

import numba
import numpy as np

_SIGMOID, _TANH = 0, 1
ACTIVATION_CODES = {"sigmoid": _SIGMOID, "tanh": _TANH}
_U = 2.0**-24  # unit roundoff of float32
_ACT_ERROR = 4 * _U  # a float32 sigmoid or tanh within 4 u of exact at its own input


@numba.njit(cache=True, inline="always")
def _gamma(n: int) -> float:
    """Higham's gamma_n = n u / (1 - n u): the relative error bound of an n-term float32 sum
    of products in any order, with or without FMA (Higham 2002, sect. 3.1)."""
    return n * _U / (1.0 - n * _U)


@numba.njit(cache=True, error_model="numpy", fastmath={"contract"}, inline="always")
def _exp_clamped(y: float) -> float:
    """exp(y) for |y| <= 40 (clamped), arithmetic only: (Taylor_15(y / 64))^64."""
    y = min(max(y, -40.0), 40.0) * (1.0 / 64.0)
    p = 1.0 / 1307674368000.0
    p = p * y + 1.0 / 87178291200.0
    p = p * y + 1.0 / 6227020800.0
    p = p * y + 1.0 / 479001600.0
    p = p * y + 1.0 / 39916800.0
    p = p * y + 1.0 / 3628800.0
    p = p * y + 1.0 / 362880.0
    p = p * y + 1.0 / 40320.0
    p = p * y + 1.0 / 5040.0
    p = p * y + 1.0 / 720.0
    p = p * y + 1.0 / 120.0
    p = p * y + 1.0 / 24.0
    p = p * y + 1.0 / 6.0
    p = p * y + 0.5
    p = p * y + 1.0
    p = p * y + 1.0
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    return p * p


@numba.njit(cache=True, error_model="numpy", fastmath={"contract"}, inline="always")
def _activate(h: np.ndarray, n: int, code: int) -> None:
    if code == _SIGMOID:
        for r in range(n):
            h[r] = 1.0 / (1.0 + _exp_clamped(-h[r]))
    else:  # tanh(z) = 2 sigma(2 z) - 1
        for r in range(n):
            h[r] = 2.0 / (1.0 + _exp_clamped(-2.0 * h[r])) - 1.0


@numba.njit(cache=True, error_model="numpy", fastmath={"contract"}, inline="always")
def _activate_with_bound(h: np.ndarray, dh: np.ndarray, n: int, code: int) -> None:
    """h <- act(h), dh <- a bound on |act32(z~) - act(z)| given |z~ - z| <= dh.

    The float32 activation is within 4 u of act at its own input (|act| <= 1); the rest is
    the slope's maximum over [z - dh, z + dh]: sigma' = s (1 - s) changes by at most a factor
    exp(dz) (|(log sigma')'| <= 1), tanh' = 1 - t^2 by exp(2 dz); capped at 1/4 and 1.
    """
    if code == _SIGMOID:
        for r in range(n):
            s = 1.0 / (1.0 + _exp_clamped(-h[r]))
            dz = dh[r]
            slope = min(s * (1.0 - s) * (1.0 + 2.0 * dz) + 1e-12, 0.25)
            slope = slope if dz < 1.0 else 0.25
            h[r] = s
            dh[r] = slope * dz + _ACT_ERROR
    else:
        for r in range(n):
            t = 2.0 / (1.0 + _exp_clamped(-2.0 * h[r])) - 1.0
            dz = dh[r]
            slope = min((1.0 - t * t) * (1.0 + 4.0 * dz) + 1e-12, 1.0)
            slope = slope if dz < 0.5 else 1.0
            h[r] = t
            dh[r] = slope * dz + _ACT_ERROR


@numba.njit(cache=True, error_model="numpy", fastmath={"contract"})
def stacked_greedy(
    obs: np.ndarray,
    lows: np.ndarray,
    highs: np.ndarray,
    nets: np.ndarray,
    W_obs: np.ndarray,
    pre_act: np.ndarray,
    W: np.ndarray,
    b: np.ndarray,
    sizes: np.ndarray,
    codes: np.ndarray,
    safety: float,
    index: np.ndarray,
    sure: np.ndarray,
) -> None:
    """Greedy actions of row blocks ``obs[lows[j]:highs[j]]`` under network ``nets[j]``.

    obs (N, d) float64, rounded to float32 here as the torch networks round them; W_obs
    (K, d, H1) and pre_act (K, A, H1) the first layer split as in ``StateActionQ``; W (L-1,
    K, Hmax, Hmax) and b (L-1, K, Hmax) the later layers as (out, in), zero padded, ``sizes``
    their true widths (H1, ..., 1); ``codes`` the L activations. Writes those blocks'
    ``index``, and ``sure[j]``: every row's best action leads every other by more than
    ``safety`` times the sum of their error bounds (plus this pass's own 2e-10).

    The bounds follow the float32 evaluation of ``StateActionQ`` row by row (Higham 2002,
    sect. 3.1): the first layer's obs . W_obs within gamma_d sum |o| |W_obs|, its add of
    pre_act within u; each later layer's addmm within gamma_(n+1) (sum |W| |h| + |b|) plus
    the propagated sum |W| dh; each activation as :func:`_activate_with_bound`.
    """
    d = obs.shape[1]
    A, H1 = pre_act.shape[1], pre_act.shape[2]
    n_later = W.shape[0]
    R_max = 0
    for j in range(len(nets)):
        R_max = max(R_max, highs[j] - lows[j])
    H_max = max(H1, W.shape[2])
    g1 = _gamma(d) + _U
    o_t = np.empty((d, R_max))
    base = np.empty((H1, R_max))
    mag = np.empty((H1, R_max))
    h = np.empty((H_max, R_max))
    dh = np.empty((H_max, R_max))
    g = np.empty((H_max, R_max))
    dg = np.empty((H_max, R_max))
    acc = np.empty(R_max)
    q = np.empty((A, R_max))
    dq = np.empty((A, R_max))
    for j in range(len(nets)):
        k, lo, R = nets[j], lows[j], highs[j] - lows[j]
        for i in range(d):
            for r in range(R):
                o_t[i, r] = np.float64(np.float32(obs[lo + r, i]))
        for u in range(H1):
            for r in range(R):
                base[u, r] = 0.0
                mag[u, r] = 0.0
            for i in range(d):
                w = W_obs[k, i, u]
                aw = abs(w)
                for r in range(R):
                    base[u, r] += o_t[i, r] * w
                    mag[u, r] += abs(o_t[i, r]) * aw
        for a in range(A):
            for u in range(H1):
                p = pre_act[k, a, u]
                ap = _U * abs(p)
                for r in range(R):
                    h[u, r] = base[u, r] + p
                    dh[u, r] = (g1 * mag[u, r] + ap) * (1.0 + 1e-6)
                _activate_with_bound(h[u], dh[u], R, codes[0])
            n_in = H1
            for m in range(n_later):
                n_out = sizes[m + 1]
                gm = _gamma(n_in + 1) * (1.0 + 1e-6)
                for u in range(n_out):
                    bias = b[m, k, u]
                    for r in range(R):
                        g[u, r] = bias
                        dg[u, r] = 0.0
                    mag_b = abs(bias)
                    for r in range(R):
                        acc[r] = mag_b
                    for i in range(n_in):
                        w = W[m, k, u, i]
                        aw = abs(w)
                        for r in range(R):
                            g[u, r] += h[i, r] * w
                            dg[u, r] += aw * dh[i, r]
                            acc[r] += aw * (abs(h[i, r]) + dh[i, r])
                    for r in range(R):
                        dg[u, r] += gm * acc[r]
                    _activate_with_bound(g[u], dg[u], R, codes[m + 1])
                h, g = g, h
                dh, dg = dg, dh
                n_in = n_out
            for r in range(R):
                q[a, r] = h[0, r]
                dq[a, r] = dh[0, r]
        ok = True
        for r in range(R):
            best, arg = q[0, r], 0
            for a in range(1, A):
                if q[a, r] < best:
                    best, arg = q[a, r], a
            index[lo + r] = arg
            for a in range(A):
                if a != arg and not q[a, r] - best > safety * (dq[a, r] + dq[arg, r]) + 2e-10:
                    ok = False
        sure[j] = ok
