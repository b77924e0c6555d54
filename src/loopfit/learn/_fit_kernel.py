"""The squared-error gradient of K same-topology MLPs in one compiled pass (numba).

Why this module exists
----------------------
A 5-5-5-1 fit on 30k patterns spends its time in tiny matrix products (inner dimension 5)
and activation passes over (5, N) arrays: every torch op streams the whole layer through
memory, and batching K networks in torch (``bmm``) only makes the arrays larger than the
caches (measured slower than fitting one by one, docs/benchmarks.md "Speed"). Here one loop
over blocks of :data:`BLOCK` patterns does the forward and backward pass of a block in L1,
the gradient accumulated per block, so each pattern is read once per epoch.

The sigmoid needs ``exp``; the llvmlite build has no SVML, so ``math.exp`` is a scalar libm
call that stops LLVM from vectorising the loop. :func:`_exp` is Cephes' ``expf`` (S. L.
Moshier, Cephes Math Library 2.2, 1984/1992: Cody-Waite reduction by ln 2, degree-5
polynomial, about 1 ulp), with 2^n built from its bits, which LLVM vectorises.

Layout: parameters ``theta`` (K, P) with each row the flat vector of
:class:`~loopfit.learn.network.MLP` (per layer W (out, in) row-major, then b); patterns
(K, features, N_max) in (features, patterns) layout, network k using its first
``counts[k]`` patterns. Reductions may be reassociated (``fastmath`` reassoc, contract), so
results agree with torch's to float32 rounding, not bit for bit; each network's arithmetic
depends only on its own data, so a network fitted in a batch of K gets the same bits as alone.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import sys
import tempfile
import textwrap
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

__all__ = ["ACTIVATION_CODES", "BLOCK", "gather_columns", "gradient_kernel"]

ACTIVATION_CODES = {"sigmoid": 0, "tanh": 1, "relu": 2, "linear": 3}
"""The integer code of each activation inside the kernel."""

BLOCK = 256
"""Patterns per block: 16 layer rows of 256 float32 stay in a 32 KiB L1 cache."""

_FAST = {"reassoc", "contract"}  # no nnan / ninf: NaN and inf still propagate

_ZERO = np.float32(0.0)
_ONE = np.float32(1.0)
_TWO = np.float32(2.0)
_HALF = np.float32(0.5)
_EXP_HI = np.float32(88.0)  # exp(88) < FLT_MAX
_EXP_LO = np.float32(-87.0)  # exp(-87) > FLT_MIN, so 2^n stays a normal number
_LOG2E = np.float32(1.44269504088896341)
_LN2_HI = np.float32(0.693359375)  # Cephes expf.c C1: ln 2 = C1 - C2, C1 exact in 9 bits
_LN2_LO = np.float32(-2.12194440e-4)  # Cephes expf.c C2
_P0 = np.float32(1.9875691500e-4)  # Cephes expf.c polynomial, highest power first
_P1 = np.float32(1.3981999507e-3)
_P2 = np.float32(8.3334519073e-3)
_P3 = np.float32(4.1665795894e-2)
_P4 = np.float32(1.6666665459e-1)
_P5 = np.float32(5.0000001201e-1)


@intrinsic
def _float32_from_bits(typingctx, bits):
    """Reinterpret an int32 as the float32 with the same bits (an LLVM bitcast)."""
    signature = types.float32(types.int32)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.FloatType())

    return signature, codegen


@numba.njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _exp(x: np.float32) -> np.float32:
    """exp(x) in float32 (Cephes expf), x clamped to [-87, 88] (no overflow, no subnormals)."""
    x = min(max(x, _EXP_LO), _EXP_HI)
    n = np.floor(x * _LOG2E + _HALF)
    r = x - n * _LN2_HI - n * _LN2_LO
    p = ((((_P0 * r + _P1) * r + _P2) * r + _P3) * r + _P4) * r + _P5
    p = p * (r * r) + r + _ONE
    return p * _float32_from_bits((np.int32(n) + np.int32(127)) << np.int32(23))


@numba.njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _activate(code: int, z: np.float32) -> np.float32:
    """The activation ``code`` (:data:`ACTIVATION_CODES`) of z."""
    if code == 0:
        return _ONE / (_ONE + _exp(-z))
    if code == 1:
        return _TWO / (_ONE + _exp(-_TWO * z)) - _ONE
    if code == 2:
        return max(z, _ZERO)
    return z


@numba.njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _derivative(code: int, h: np.float32) -> np.float32:
    """f'(z) expressed through the activation's output h = f(z)."""
    if code == 0:
        return h * (_ONE - h)
    if code == 1:
        return _ONE - h * h
    if code == 2:
        return _ONE if h > _ZERO else _ZERO
    return _ONE


_FORWARD = """
for o in range({n_out}):
    for j in range(nb):
        s = tk[{pb} + o]
        for i in range({n_in}):
            s += tk[{pw} + o * {n_in} + i] * H[{src} + i, j]
        H[{dst} + o, j] = _activate({code}, s)
"""

_GRADIENT = """
for o in range({n_out}):
    s = _ZERO
    for j in range(nb):
        s += D[{dst} + o, j]
    acc[{pb} + o] += s
    for i in range({n_in}):
        s = _ZERO
        for j in range(nb):
            s += D[{dst} + o, j] * H[{src} + i, j]
        acc[{pw} + o * {n_in} + i] += s
"""

_DELTAS = """
for i in range({n_in}):
    for j in range(nb):
        s = _ZERO
        for o in range({n_out}):
            s += tk[{pw} + o * {n_in} + i] * D[{dst} + o, j]
        D[{src} + i, j] = s * _derivative({code_in}, H[{src} + i, j])
"""

_KERNEL = '''"""loopfit.learn._fit_kernel.gradient_kernel for {topology} {activations}."""

import numba
import numpy as np

from loopfit.learn._fit_kernel import _FAST, _ZERO, BLOCK, _activate, _derivative


@numba.njit(cache=True, error_model="numpy", fastmath=_FAST)
def kernel(theta, z, y, m, counts, grad, sse, weight, backward_pass):
    H = np.empty(({height}, BLOCK), np.float32)
    D = np.empty(({height}, BLOCK), np.float32)
    acc = np.empty(theta.shape[1], np.float64)
    for k in range(theta.shape[0]):
        tk = theta[k]
        acc[:] = 0.0
        total = 0.0
        targets = 0.0
        for start in range(0, counts[k], BLOCK):
            nb = min(BLOCK, counts[k] - start)
            for i in range({n_inputs}):
                H[i, :nb] = z[k, i, start : start + nb]
{forward}
            for o in range({n_out}):
                s = _ZERO
                c = _ZERO
                for j in range(nb):
                    e = (H[{top} + o, j] - y[k, o, start + j]) * m[k, o, start + j]
                    s += e * e
                    c += m[k, o, start + j]
                    D[{top} + o, j] = e * _derivative({code}, H[{top} + o, j])
                total += s
                targets += c
            if not backward_pass:
                continue
{backward}
        sse[k] = total
        weight[k] = targets
        if backward_pass:
            for p in range(theta.shape[1]):
                grad[k, p] = acc[p]
'''


def _indented(blocks: list[str]) -> str:
    """Template blocks joined, indented into the kernel's loop over pattern blocks."""
    return "".join(textwrap.indent(block, " " * 12) for block in blocks)


def _kernel_source(topology: tuple[int, ...], activations: tuple[str, ...]) -> str:
    """The source of :func:`gradient_kernel`'s kernel, every size and offset a constant."""
    codes = [ACTIVATION_CODES[a] for a in activations]
    rows = np.cumsum((0, *topology)).tolist()
    widths = [o * (i + 1) for i, o in zip(topology[:-1], topology[1:], strict=True)]
    params = np.cumsum([0, *widths]).tolist()
    forward: list[str] = []
    backward: list[str] = []
    for layer, code in enumerate(codes):
        n_in, n_out, pw = topology[layer], topology[layer + 1], params[layer]
        sizes = {"n_in": n_in, "n_out": n_out, "src": rows[layer], "dst": rows[layer + 1]}
        sizes |= {"pw": pw, "pb": pw + n_in * n_out}
        forward.append(_FORWARD.format(code=code, **sizes))
        steps = [_GRADIENT.format(**sizes)]
        if layer:
            steps.append(_DELTAS.format(code_in=codes[layer - 1], **sizes))
        backward = steps + backward
    return _KERNEL.format(
        topology=topology,
        activations=activations,
        height=rows[-1],
        n_inputs=topology[0],
        n_out=topology[-1],
        top=rows[-2],
        code=codes[-1],
        forward=_indented(forward),
        backward=_indented(backward),
    )


def _kernel_directory() -> Path:
    """Where generated kernels are written (numba caches their machine code beside them)."""
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR) / "loopfit-fit-kernels"
    return Path(tempfile.gettempdir()) / f"loopfit-fit-kernels-{os.getuid()}"


@functools.cache
def gradient_kernel(topology: tuple[int, ...], activations: tuple[str, ...]) -> Callable:
    """The compiled squared-error gradient of one topology.

    Returns ``kernel(theta, z, y, m, counts, grad, sse, weight, backward)``: per network k
    the gradient of the half summed squared error into ``grad[k]``, sum_j (m (f(z_j) -
    y_j))^2 into ``sse[k]`` and the number of targets sum_j m into ``weight[k]`` (float64).
    ``theta``, ``grad`` (K, P) float32; ``z`` (K, inputs, N_max), ``y`` and the target mask
    ``m`` (K, outputs, N_max) float32; ``counts`` (K,) int64; ``backward`` False: ``sse`` and
    ``weight`` only.

    Every layer size is a constant of the generated source, so the short sums over a layer's
    inputs unroll inside the vectorised loops over patterns (about 3x faster than loops of
    run-time length). The source is written to a file named by its hash, so that numba's
    on-disk cache keeps the machine code between processes (compiling takes seconds).
    """
    source = _kernel_source(topology, activations)
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    directory = _kernel_directory()
    path = directory / f"kernel_{digest}.py"
    if not path.exists():
        directory.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(source)
        os.replace(partial, path)  # atomic: a parallel process sees all or nothing
    name = f"loopfit_fit_kernel_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache finds the module by name
    spec.loader.exec_module(module)
    return module.kernel


@numba.njit(cache=True)
def gather_columns(source, order, start, stop, out, counts):
    """Copy columns ``order[k, start:stop[k]]`` of ``source[k]`` (K, F, N) into ``out[k]``
    (K, F, B), their number into ``counts[k]`` (0 where ``stop[k] <= start``)."""
    for k in range(source.shape[0]):
        n = max(stop[k] - start, 0)
        counts[k] = n
        for f in range(source.shape[1]):
            for j in range(n):
                out[k, f, j] = source[k, f, order[k, start + j]]
