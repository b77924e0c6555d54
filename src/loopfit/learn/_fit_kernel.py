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


def _weights(layer: int, n_in: int, n_out: int, pw: int) -> list[str]:
    """Statements loading layer ``layer``'s weights and biases into local scalars."""
    lines = [
        f"w{layer}_{o}_{i} = tk[{pw + o * n_in + i}]" for o in range(n_out) for i in range(n_in)
    ]
    pb = pw + n_out * n_in
    return lines + [f"b{layer}_{o} = tk[{pb + o}]" for o in range(n_out)]


def _forward(layer: int, n_in: int, n_out: int, code: int, src: int, dst: int) -> list[str]:
    """One loop over the block: each pattern's inputs loaded once, all outputs activated."""
    lines = ["for j in range(nb):"]
    lines += [f"    x{i} = H[{src + i}, j]" for i in range(n_in)]
    for o in range(n_out):
        terms = " + ".join(f"w{layer}_{o}_{i} * x{i}" for i in range(n_in))
        lines.append(f"    H[{dst + o}, j] = _activate({code}, b{layer}_{o} + {terms})")
    return lines


def _gradient(n_in: int, n_out: int, src: int, dst: int, pw: int) -> list[str]:
    """Per output: one loop over the block summing its bias and weight gradients."""
    lines = [f"for o in range({n_out}):"]
    lines += [f"    g{i} = _ZERO" for i in range(n_in + 1)]
    lines += ["    for j in range(nb):", f"        d = D[{dst} + o, j]", f"        g{n_in} += d"]
    lines += [f"        g{i} += d * H[{src + i}, j]" for i in range(n_in)]
    lines += [f"    acc[{pw} + o * {n_in} + {i}] += g{i}" for i in range(n_in)]
    lines.append(f"    acc[{pw + n_out * n_in} + o] += g{n_in}")
    return lines


def _deltas(layer: int, n_in: int, n_out: int, code_in: int, src: int, dst: int) -> list[str]:
    """The deltas of the layer's inputs, f'(z_i) sum_o W[o, i] d_o, in one loop."""
    lines = ["for j in range(nb):"]
    lines += [f"    d{o} = D[{dst + o}, j]" for o in range(n_out)]
    for i in range(n_in):
        terms = " + ".join(f"w{layer}_{o}_{i} * d{o}" for o in range(n_out))
        lines.append(f"    D[{src + i}, j] = ({terms}) * _derivative({code_in}, H[{src + i}, j])")
    return lines


_KERNEL = '''"""loopfit.learn._fit_kernel.gradient_kernel for {topology} {activations}."""

import numba
import numpy as np

from loopfit.learn._fit_kernel import _FAST, _ZERO, _activate, _derivative


@numba.njit(cache=True, error_model="numpy", fastmath=_FAST)
def kernel(theta, data, counts, grad, sse, weight, backward_pass):
    H = np.empty(({height}, {block}), np.float32)
    D = np.empty(({height}, {block}), np.float32)
    acc = np.empty(theta.shape[1], np.float64)
    for k in range(theta.shape[0]):
        tk = theta[k]
{weights}
        acc[:] = 0.0
        total = 0.0
        targets = 0.0
        for start in range(0, counts[k], {block}):
            nb = min({block}, counts[k] - start)
            for i in range({n_inputs}):
                H[i, :nb] = data[k, i, start : start + nb]
{forward}
            for o in range({n_out}):
                s = _ZERO
                c = _ZERO
                target = data[k, {n_inputs} + o, start : start + nb]
                mask = data[k, {n_inputs} + {n_out} + o, start : start + nb]
                for j in range(nb):
                    h = H[{top} + o, j]
                    e = (h - target[j]) * mask[j]
                    s += e * e
                    c += mask[j]
                    D[{top} + o, j] = e * _derivative({code}, h)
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


def _forward_wide(n_in: int, n_out: int, code: int, src: int, dst: int, pw: int) -> list[str]:
    """A wide layer's forward pass, one loop over the block per output (shorter code)."""
    lines = [f"for o in range({n_out}):", f"    b = tk[{pw + n_out * n_in} + o]"]
    lines += [f"    v{i} = tk[{pw} + o * {n_in} + {i}]" for i in range(n_in)]
    terms = " + ".join(f"v{i} * H[{src + i}, j]" for i in range(n_in))
    return [
        *lines,
        "    for j in range(nb):",
        f"        H[{dst} + o, j] = _activate({code}, b + {terms})",
    ]


def _deltas_wide(n_in: int, n_out: int, code_in: int, src: int, dst: int, pw: int) -> list[str]:
    """A wide layer's input deltas, one loop over the block per input."""
    lines = [f"for i in range({n_in}):"]
    lines += [f"    v{o} = tk[{pw + o * n_in} + i]" for o in range(n_out)]
    terms = " + ".join(f"v{o} * D[{dst + o}, j]" for o in range(n_out))
    derivative = f"_derivative({code_in}, H[{src} + i, j])"
    return [
        *lines,
        "    for j in range(nb):",
        f"        D[{src} + i, j] = ({terms}) * {derivative}",
    ]


WRITTEN_OUT = 64
"""Layers of at most this many weights are written out whole (weights in registers); wider
ones loop over their outputs (for the forward pass) or inputs (for the deltas), which keeps the
generated code and its compile time in bounds (5-20-20-1: seconds rather than a minute)."""


def _indented(lines: list[str], spaces: int) -> str:
    """Generated statements as source lines, indented by ``spaces``."""
    return "\n".join(" " * spaces + line for line in lines)


def _kernel_source(topology: tuple[int, ...], activations: tuple[str, ...]) -> str:
    """The source of :func:`gradient_kernel`'s kernel: every size, offset and loop over a
    layer's inputs or outputs written out, weights held in local scalars."""
    codes = [ACTIVATION_CODES[a] for a in activations]
    rows = np.cumsum((0, *topology)).tolist()
    widths = [o * (i + 1) for i, o in zip(topology[:-1], topology[1:], strict=True)]
    params = np.cumsum([0, *widths]).tolist()
    weights: list[str] = []
    forward: list[str] = []
    backward: list[str] = []
    for layer, code in enumerate(codes):
        n_in, n_out, src, dst = topology[layer], topology[layer + 1], rows[layer], rows[layer + 1]
        pw, small = params[layer], n_in * n_out <= WRITTEN_OUT
        if small:
            weights += _weights(layer, n_in, n_out, pw)
            forward += _forward(layer, n_in, n_out, code, src, dst)
        else:
            forward += _forward_wide(n_in, n_out, code, src, dst, pw)
        steps = _gradient(n_in, n_out, src, dst, pw)
        if layer and small:
            steps += _deltas(layer, n_in, n_out, codes[layer - 1], src, dst)
        elif layer:
            steps += _deltas_wide(n_in, n_out, codes[layer - 1], src, dst, pw)
        backward = steps + backward
    return _KERNEL.format(
        topology=topology,
        activations=activations,
        block=BLOCK,
        height=rows[-1],
        n_inputs=topology[0],
        n_out=topology[-1],
        top=rows[-2],
        code=codes[-1],
        weights=_indented(weights, 8),
        forward=_indented(forward, 12),
        backward=_indented(backward, 12),
    )


def _kernel_directory() -> Path:
    """Where generated kernels are written (numba caches their machine code beside them)."""
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR) / "loopfit-fit-kernels"
    user = getattr(os, "getuid", lambda: "user")()  # no getuid on Windows
    return Path(tempfile.gettempdir()) / f"loopfit-fit-kernels-{user}"


@functools.cache
def gradient_kernel(topology: tuple[int, ...], activations: tuple[str, ...]) -> Callable:
    """The compiled squared-error gradient of one topology.

    Returns ``kernel(theta, data, counts, grad, sse, weight, backward)``: per network k the
    gradient of the half summed squared error into ``grad[k]``, sum_j (m (f(z_j) - y_j))^2
    into ``sse[k]`` and the number of targets sum_j m into ``weight[k]`` (float64).
    ``theta``, ``grad`` (K, P) float32; ``data`` (K, inputs + 2 outputs, N_max) float32,
    C-contiguous, the rows of network k: normalised inputs z, targets y, target mask m;
    ``counts`` (K,) int64; ``backward`` False: ``sse`` and ``weight`` only.

    Every layer size is a constant of the generated source, so the short sums over a layer's
    inputs unroll inside the vectorised loops over patterns (about 3x faster than loops of
    run-time length). The source is written to a file named by its hash, so that numba's
    on-disk cache keeps the machine code between processes (compiling takes seconds).
    """
    source = _kernel_source(topology, activations)
    # numba's cache checks only the generated file, not the helpers it calls from here
    digest = hashlib.sha256(source.encode() + Path(__file__).read_bytes()).hexdigest()[:16]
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


@numba.njit(cache=True, error_model="numpy")
def rprop_step(
    theta: np.ndarray,
    grad: np.ndarray,
    previous: np.ndarray,
    step: np.ndarray,
    eta_minus: np.float32,
    eta_plus: np.float32,
    step_min: np.float32,
    step_max: np.float32,
) -> None:
    """One Rprop update (Riedmiller & Braun 1993, without weight backtracking) of flat float32
    arrays in place, the same operations as ``torch.optim.Rprop``: a sign change of the
    gradient shrinks the step by ``eta_minus`` and skips the update (its gradient is stored as
    0), an equal sign grows it by ``eta_plus``, the step clamped to [step_min, step_max]."""
    for i in range(theta.size):
        g = grad.flat[i]
        product = g * previous.flat[i]
        if product > 0:
            factor = eta_plus
        elif product < 0:
            factor = eta_minus
        else:
            factor = np.float32(1.0)
        s = step.flat[i] * factor
        s = min(max(s, step_min), step_max)
        step.flat[i] = s
        if factor == eta_minus:
            g = np.float32(0.0)
        if g > 0:
            theta.flat[i] -= s
        elif g < 0:
            theta.flat[i] += s
        previous.flat[i] = g
