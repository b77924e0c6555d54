"""The compiled forward of K small Q networks over row blocks (``nfq.GreedyQStack``).

Why: evaluating K = 20 policies on 1000 test starts each means 20,000 rows x 2 actions through
a 5-5-5-1 network every control cycle. Torch's per-network ``mm`` on 1000 x 5 matrices is far
from the arithmetic's cost (about 70 us per network), and ``bmm`` over (K, ...) weights only
loops the same per-matrix kernels. This pass does all blocks in one call, in float64, with
every loop running over the rows innermost so that LLVM vectorises it (as the cart-pole step in
:mod:`loopfit.plants._kernels`, whose llvmlite has no SVML: no libm calls in the hot loops).

Activations use exp(y) = (exp(y / 64))^64 with the Taylor polynomial of degree 15 on
|y / 64| <= 0.625 (|y| clamped to 40): relative error about 1e-13, far below the float32
rounding of the networks it stands in for. The argmin over actions goes to the lowest index
on ties, as ``torch.argmin``.
"""

from __future__ import annotations

import numba
import numpy as np

_SIGMOID, _TANH = 0, 1
ACTIVATION_CODES = {"sigmoid": _SIGMOID, "tanh": _TANH}
FLOAT64_ERROR = 1e-10
"""A bound on |Q_kernel - Q_exact| (absolute; outputs of sigmoid or tanh layers, |Q| <= 1)."""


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
    bound_obs: np.ndarray,
    bound_const: np.ndarray,
    index: np.ndarray,
    sure: np.ndarray,
) -> None:
    """Greedy actions of row blocks ``obs[lows[j]:highs[j]]`` under network ``nets[j]``.

    obs (N, d) float64, rounded to float32 here as the torch networks round them; W_obs
    (K, d, H1) and pre_act (K, A, H1) the first layer split as in ``StateActionQ``; W (L-1,
    K, Hmax, Hmax) and b (L-1, K, Hmax) the later layers as (out, in), zero padded, ``sizes``
    their true widths (H1, ..., 1); ``codes`` the L activations. Writes ``index`` (N,), and
    ``sure[j]`` False where some row's gap between best and second-best Q is not above twice
    its error bound ``bound_obs[k] . abs(o) + bound_const[k]``.
    """
    d = obs.shape[1]
    A, H1 = pre_act.shape[1], pre_act.shape[2]
    n_later = W.shape[0]
    R_max = 0
    for j in range(len(nets)):
        R_max = max(R_max, highs[j] - lows[j])
    H_max = max(H1, W.shape[2])
    o_t = np.empty((d, R_max))
    base = np.empty((H1, R_max))
    h = np.empty((H_max, R_max))
    g = np.empty((H_max, R_max))
    q = np.empty((A, R_max))
    delta = np.empty(R_max)
    for j in range(len(nets)):
        k, lo, R = nets[j], lows[j], highs[j] - lows[j]
        for i in range(d):
            for r in range(R):
                o_t[i, r] = np.float64(np.float32(obs[lo + r, i]))
        for u in range(H1):
            for r in range(R):
                base[u, r] = 0.0
            for i in range(d):
                w = W_obs[k, i, u]
                for r in range(R):
                    base[u, r] += o_t[i, r] * w
        for r in range(R):
            delta[r] = bound_const[k]
        for i in range(d):
            v = bound_obs[k, i]
            for r in range(R):
                delta[r] += abs(o_t[i, r]) * v
        for a in range(A):
            for u in range(H1):
                p = pre_act[k, a, u]
                for r in range(R):
                    h[u, r] = base[u, r] + p
                _activate(h[u], R, codes[0])
            n_in = H1
            for m in range(n_later):
                n_out = sizes[m + 1]
                for u in range(n_out):
                    bias = b[m, k, u]
                    for r in range(R):
                        g[u, r] = bias
                    for i in range(n_in):
                        w = W[m, k, u, i]
                        for r in range(R):
                            g[u, r] += h[i, r] * w
                    _activate(g[u], R, codes[m + 1])
                h, g = g, h
                n_in = n_out
            for r in range(R):
                q[a, r] = h[0, r]
        ok = True
        for r in range(R):
            best, second, arg = q[0, r], np.inf, 0
            for a in range(1, A):
                if q[a, r] < best:
                    best, second, arg = q[a, r], best, a
                elif q[a, r] < second:
                    second = q[a, r]
            index[lo + r] = arg
            if A > 1 and not second - best > 2.0 * delta[r]:
                ok = False
        sure[j] = ok
