"""Batch supervised fitting shared by every batch RL variant: full-batch Rprop.

The third module of Riedmiller et al. 2009, fig. 2 ("batch supervised learning"). Rprop
(Riedmiller & Braun 1993) through ``torch.optim.Rprop`` with the settings of the CLS^2 n++
library: initial step 0.1, eta+ 1.2, eta- 0.5, step bounds [1e-6, 50], no weight backtracking.

The gradient of the summed squared error is computed by hand in a (features, patterns) layout
over the flat parameter vector of :class:`~loopfit.learn.network.MLP` (why: docs/design-notes.md).

``fit_many`` fits K independent networks (one per trial, each with its own patterns, input
scaling and, for Adam, shuffling) as one computation: parameters (K, P), one compiled gradient
pass over all K pattern sets (:mod:`loopfit.learn._fit_kernel`), one optimiser step for all
(Rprop and Adam are elementwise, so every weight keeps its own step size or moments). Each
network gets the fit it would get alone in ``fit_many``; ``fit`` stays the torch path of the
recorded results, which ``fit_many`` matches to float32 rounding, not bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch

from loopfit.learn import _fit_kernel
from loopfit.learn.network import MLP, MLPSpec, activate_
from loopfit.progress import track


@dataclass(frozen=True)
class RpropConfig:
    """Full-batch Rprop settings; the defaults are those of the CLS^2 n++ library.

    ``weight_decay`` adds an L2 penalty ``weight_decay / 2 * |w|^2`` to the mean of the half
    squared errors (so its strength does not depend on the number of patterns); 0: off.
    """

    epochs: int = 300
    delta0: float = 0.1
    eta_plus: float = 1.2
    eta_minus: float = 0.5
    delta_min: float = 1e-6
    delta_max: float = 50.0
    weight_decay: float = 0.0
    kernel: str = "torch"
    """``torch``: :meth:`RpropFitter.fit` runs the torch gradient (the recorded results);
    ``compiled``: every fit goes through :meth:`RpropFitter.fit_many`'s compiled pass, also a
    single one, so a network fitted alone gets the bits it gets in a batch of many (lockstep
    trials); the two agree to float32 rounding, not bit for bit."""

    def __post_init__(self) -> None:
        if self.kernel not in ("torch", "compiled"):
            raise ValueError(f"kernel must be 'torch' or 'compiled', got {self.kernel!r}")
        if not self.weight_decay >= 0:
            raise ValueError(f"weight_decay must be >= 0, got {self.weight_decay!r}")
        if not isinstance(self.epochs, int) or self.epochs < 1:
            raise ValueError(f"epochs must be an integer >= 1, got {self.epochs!r}")
        if not 0 < self.eta_minus < 1 < self.eta_plus:
            raise ValueError(
                f"need 0 < eta_minus < 1 < eta_plus, got {self.eta_minus}, {self.eta_plus}"
            )
        if not 0 < self.delta_min <= self.delta0 <= self.delta_max:
            raise ValueError(
                f"need 0 < delta_min <= delta0 <= delta_max, got "
                f"{self.delta_min}, {self.delta0}, {self.delta_max}"
            )

    def optimizer(self, param: torch.nn.Parameter) -> torch.optim.Rprop:
        """``torch.optim.Rprop`` over ``param`` with these settings (no weight backtracking)."""
        return torch.optim.Rprop(
            [param],
            lr=self.delta0,
            etas=(self.eta_minus, self.eta_plus),
            step_sizes=(self.delta_min, self.delta_max),
            foreach=False,
        )


@dataclass(frozen=True)
class FitResult:
    """Mean squared error before the first and after the last epoch."""

    initial_mse: float
    final_mse: float
    epochs: int


def _activation_derivative(name: str, h: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
    """d * f'(z) expressed through the activation's output h = f(z); updates d in place."""
    if name == "sigmoid":
        return d.mul_(h).mul_(1.0 - h)
    if name == "tanh":
        return d.mul_(1.0 - h * h)
    if name == "relu":
        return d.mul_(h > 0)
    return d


class RpropFitter:
    """Fits an :class:`MLP` to (inputs, targets) with full-batch Rprop."""

    def __init__(self, config: RpropConfig | None = None) -> None:
        self.config = config or RpropConfig()

    def fit(self, net: MLP, inputs: np.ndarray, targets: np.ndarray) -> FitResult:
        """Run ``config.epochs`` Rprop epochs on all patterns; ``net`` is updated in place.

        ``inputs`` (N, inputs) are raw (the network's input scaling applies), ``targets`` is
        (N, outputs) or (N,). With ``config.kernel == "compiled"`` this is :meth:`fit_many`
        of one network.
        """
        if self.config.kernel == "compiled":
            return self.fit_many([net], [inputs], [targets])[0]
        x, y, mask = _prepare(net, inputs, targets)
        spec = net.spec
        mt = None if mask is None else mask.T.contiguous()
        cfg = self.config
        zt = net.normalise(x).T.contiguous()  # (inputs, N)
        yt = y.T.contiguous()  # (outputs, N)
        param = torch.nn.Parameter(net.theta)  # shares storage with net.theta
        grad = torch.zeros_like(net.theta)
        optimizer = cfg.optimizer(param)
        activations = spec.activations()
        weights = net.layers(param.data)
        grads = net.layers(grad)
        with torch.no_grad():
            initial = _mean_squared_error(weights, activations, zt, yt, mt)
            for _ in track(range(cfg.epochs), "fitting (Rprop epochs)"):
                squared_error_gradient(weights, activations, zt, yt, grads, mt)
                if cfg.weight_decay:
                    grad.add_(param.data, alpha=cfg.weight_decay * len(x))
                param.grad = grad
                optimizer.step()
            final = _mean_squared_error(weights, activations, zt, yt, mt)
        return FitResult(initial, final, cfg.epochs)

    def fit_many(
        self, nets: Sequence[MLP], inputs: Sequence[np.ndarray], targets: Sequence[np.ndarray]
    ) -> list[FitResult]:
        """Fit every ``nets[k]`` to ``(inputs[k], targets[k])`` as :meth:`fit` would, all in
        one batched computation (nets grouped by spec); the nets are updated in place."""
        return _by_spec(nets, inputs, targets, self._fit_group)

    def _fit_group(self, nets: Sequence[MLP], batch: PatternBatch) -> list[FitResult]:
        cfg = self.config
        gradient = BatchedGradient(nets)
        theta, grad = gradient.theta.numpy(), gradient.grad.numpy()  # the kernel's storage
        previous = np.zeros_like(theta)
        step = np.full_like(theta, np.float32(cfg.delta0))
        limits = (cfg.eta_minus, cfg.eta_plus, cfg.delta_min, cfg.delta_max)
        bounds = [np.float32(v) for v in limits]
        decay = torch.as_tensor(cfg.weight_decay * batch.counts, dtype=torch.float32)[:, None]
        with torch.no_grad():
            initial = gradient.mean_squared_errors(batch)
            for _ in track(range(cfg.epochs), "fitting many (Rprop epochs)"):
                gradient(batch)
                if cfg.weight_decay:
                    gradient.grad.addcmul_(gradient.theta, decay)
                # torch.optim.Rprop's update, compiled: its Python step cost ~115 us an epoch
                _fit_kernel.rprop_step(theta, grad, previous, step, *bounds)
            final = gradient.mean_squared_errors(batch)
        return gradient.write_back(nets, initial, final, cfg.epochs)


def _prepare(
    net: MLP, inputs: np.ndarray, targets: np.ndarray
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
    """Validated float32 inputs (N, inputs), targets (N, outputs) and the target mask.

    A NaN target means "no target for this output" (mask 0, target set to 0); the mask is
    ``None`` when every target exists. Inputs must be finite, targets finite or NaN.
    """
    spec = net.spec
    x = torch.as_tensor(np.asarray(inputs, dtype=np.float32))
    y = torch.as_tensor(np.asarray(targets, dtype=np.float32)).reshape(len(x), -1)
    if x.ndim != 2 or x.shape[1] != spec.inputs:
        raise ValueError(f"inputs must have shape (N, {spec.inputs}), got {tuple(x.shape)}")
    if y.shape[1] != spec.outputs:
        raise ValueError(f"targets must have {spec.outputs} column(s), got {y.shape[1]}")
    if len(x) == 0:
        raise ValueError("cannot fit on an empty pattern set")
    if not torch.isfinite(x).all() or torch.isinf(y).any():
        raise FloatingPointError("the pattern set contains NaN or infinite inputs or targets")
    missing = torch.isnan(y)
    if not missing.any():
        return x, y, None
    if missing.all():
        raise ValueError("the pattern set has no targets (all NaN)")
    return x, torch.where(missing, 0.0, y), (~missing).to(y.dtype)


@dataclass(frozen=True)
class AdamConfig:
    """Minibatch Adam (Kingma & Ba 2015), the NFQ2.0 / psipy-public way of fitting NFQ.

    ``epochs`` passes over the pattern set in shuffled minibatches of ``batch_size``; the loss
    is the mean half squared error of a minibatch. ``seed`` seeds the shuffling; ``None`` (the
    default) derives it from the run seed, :func:`adam_seed` (the learner registry's
    ``make_learner`` does; a fitter built directly shuffles as in a run of seed 0).
    """

    epochs: int = 20
    batch_size: int = 256
    learning_rate: float = 1e-3
    seed: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.epochs, int) or self.epochs < 1:
            raise ValueError(f"epochs must be an integer >= 1, got {self.epochs!r}")
        if not isinstance(self.batch_size, int) or self.batch_size < 1:
            raise ValueError(f"batch_size must be an integer >= 1, got {self.batch_size!r}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate must be positive, got {self.learning_rate!r}")


ADAM_SEED_STREAM = 1
"""The spawn key of Adam's shuffling among a run's sub-seeds (:func:`adam_seed`)."""


def adam_seed(run_seed: int) -> int:
    """The seed of Adam's minibatch shuffling in a run seeded ``run_seed``.

    The first 32-bit word of ``numpy.random.SeedSequence(run_seed, spawn_key=(1,))``: a child
    of the run's seed sequence (numpy's documented way to derive independent streams), distinct
    from the run seed itself that seeds the network weights and from the ``[run_seed, k]``
    sequences of the training episodes.
    """
    sequence = np.random.SeedSequence(int(run_seed), spawn_key=(ADAM_SEED_STREAM,))
    return int(sequence.generate_state(1, np.uint32)[0])


class AdamFitter:
    """Fits an :class:`MLP` with minibatch Adam; the same interface as :class:`RpropFitter`."""

    def __init__(self, config: AdamConfig | None = None, run_seed: int = 0) -> None:
        """``config.seed`` seeds the shuffling; where it is ``None``, :func:`adam_seed` of
        ``run_seed`` (the seed of the run or learner the fitter belongs to) does."""
        self.config = config or AdamConfig()
        seed = adam_seed(run_seed) if self.config.seed is None else self.config.seed
        self.generator = torch.Generator().manual_seed(seed)

    def fit(self, net: MLP, inputs: np.ndarray, targets: np.ndarray) -> FitResult:
        x, y, mask = _prepare(net, inputs, targets)
        cfg, spec = self.config, net.spec
        zt = net.normalise(x).T.contiguous()
        yt = y.T.contiguous()
        mt = torch.ones_like(yt) if mask is None else mask.T.contiguous()
        param = torch.nn.Parameter(net.theta)
        grad = torch.zeros_like(net.theta)
        optimizer = torch.optim.Adam([param], lr=cfg.learning_rate)
        activations = spec.activations()
        weights, grads = net.layers(param.data), net.layers(grad)
        with torch.no_grad():
            initial = _mean_squared_error(weights, activations, zt, yt, mt)
            for _ in track(range(cfg.epochs), "fitting (Adam epochs)"):
                order = torch.randperm(zt.shape[1], generator=self.generator)
                for start in range(0, len(order), cfg.batch_size):
                    batch = order[start : start + cfg.batch_size]
                    m = mt[:, batch]
                    squared_error_gradient(
                        weights, activations, zt[:, batch].contiguous(), yt[:, batch], grads, m
                    )
                    param.grad = grad / m.sum().clamp(min=1.0)
                    optimizer.step()
            final = _mean_squared_error(weights, activations, zt, yt, mt)
        return FitResult(initial, final, cfg.epochs)

    def fit_many(
        self,
        nets: Sequence[MLP],
        inputs: Sequence[np.ndarray],
        targets: Sequence[np.ndarray],
        generators: Sequence[torch.Generator] | None = None,
    ) -> list[FitResult]:
        """Fit every ``nets[k]`` to ``(inputs[k], targets[k])`` with minibatch Adam, all in one
        batched computation (nets grouped by spec); the nets are updated in place.

        ``generators[k]`` shuffles network k's patterns (each network draws its own
        permutation per epoch, as :meth:`fit` does with the fitter's generator); by default
        one child generator per network, seeded from the fitter's generator.
        """
        if generators is None:
            seeds = torch.randint(2**62, (len(nets),), generator=self.generator).tolist()
            generators = [torch.Generator().manual_seed(seed) for seed in seeds]
        if len(generators) != len(nets):
            raise ValueError(f"need one generator per network, got {len(generators)}")
        by_net = {id(net): g for net, g in zip(nets, generators, strict=True)}

        def fit_group(group: Sequence[MLP], batch: PatternBatch) -> list[FitResult]:
            return self._fit_group(group, batch, [by_net[id(net)] for net in group])

        return _by_spec(nets, inputs, targets, fit_group)

    def _fit_group(
        self, nets: Sequence[MLP], batch: PatternBatch, generators: Sequence[torch.Generator]
    ) -> list[FitResult]:
        cfg = self.config
        gradient = BatchedGradient(nets)
        params = [torch.nn.Parameter(row) for row in gradient.theta]  # views of the rows
        grads = list(gradient.grad)
        optimizer = torch.optim.Adam(params, lr=cfg.learning_rate, foreach=True)
        minibatch = batch.buffer(cfg.batch_size)
        steps = -(-batch.counts // cfg.batch_size)  # minibatches per epoch, per network
        with torch.no_grad():
            initial = gradient.mean_squared_errors(batch)
            for _ in track(range(cfg.epochs), "fitting many (Adam epochs)"):
                order = batch.permutations(generators)
                for step in range(int(steps.max())):
                    batch.gather(order, step * cfg.batch_size, minibatch)
                    gradient(minibatch)
                    gradient.grad.div_(torch.from_numpy(gradient.weight).clamp(min=1.0)[:, None])
                    for p, g, active in zip(params, grads, steps > step, strict=True):
                        p.grad = g if active else None
                    optimizer.step()
            final = gradient.mean_squared_errors(batch)
        return gradient.write_back(nets, initial, final, cfg.epochs)


@dataclass(frozen=True)
class PatternBatch:
    """K pattern sets in the layout of :func:`loopfit.learn._fit_kernel.gradient_kernel`.

    ``data`` (K, inputs + 2 outputs, N_max) float32 holds, per network, its normalised inputs,
    its targets (0 where missing) and the target mask (1 where a target exists) for its first
    ``counts[k]`` patterns; the rest is padding that is never read.
    """

    data: np.ndarray
    counts: np.ndarray
    inputs: int
    outputs: int

    @classmethod
    def stack(
        cls, nets: Sequence[MLP], inputs: Sequence[np.ndarray], targets: Sequence[np.ndarray]
    ) -> PatternBatch:
        """Validate (as :meth:`RpropFitter.fit` does) and normalise each net's patterns."""
        spec = nets[0].spec
        prepared = [_prepare(net, x, y) for net, x, y in zip(nets, inputs, targets, strict=True)]
        counts = np.array([len(x) for x, _, _ in prepared], dtype=np.int64)
        rows = spec.inputs + 2 * spec.outputs
        data = np.zeros((len(nets), rows, int(counts.max())), dtype=np.float32)
        for k, (net, (x, y, mask)) in enumerate(zip(nets, prepared, strict=True)):
            n, o = counts[k], spec.inputs + spec.outputs
            data[k, : spec.inputs, :n] = net.normalise(x).T.numpy()
            data[k, spec.inputs : o, :n] = y.T.numpy()
            data[k, o:, :n] = 1.0 if mask is None else mask.T.numpy()
        return cls(data, counts, spec.inputs, spec.outputs)

    def buffer(self, size: int) -> PatternBatch:
        """An empty batch of the same shape for minibatches of at most ``size`` patterns."""
        data = np.zeros((*self.data.shape[:2], size), dtype=np.float32)
        return PatternBatch(data, np.zeros_like(self.counts), self.inputs, self.outputs)

    def permutations(self, generators: Sequence[torch.Generator]) -> np.ndarray:
        """(K, N_max) int64: row k a random order of network k's patterns (then zeros)."""
        order = np.zeros((len(self.counts), self.data.shape[2]), dtype=np.int64)
        for k, (n, generator) in enumerate(zip(self.counts, generators, strict=True)):
            order[k, :n] = torch.randperm(int(n), generator=generator).numpy()
        return order

    def gather(self, order: np.ndarray, start: int, out: PatternBatch) -> None:
        """Patterns ``order[k, start : start + B]`` of each network into ``out`` (B: its size)."""
        stop = np.minimum(self.counts, start + out.data.shape[2])
        _fit_kernel.gather_columns(self.data, order, start, stop, out.data, out.counts)


class BatchedGradient:
    """The half squared error's gradient of K networks of one spec, parameters (K, P).

    ``theta`` and ``grad`` are (K, P) float32 tensors (``theta`` starts as a copy of the
    nets' parameters); calling it on a :class:`PatternBatch` fills ``grad``, and ``sse`` /
    ``weight`` (K,) with the summed squared errors and the number of targets.
    """

    def __init__(self, nets: Sequence[MLP]) -> None:
        spec = nets[0].spec
        self.kernel = _fit_kernel.gradient_kernel(spec.topology, tuple(spec.activations()))
        self.theta = torch.stack([net.theta for net in nets])
        self.grad = torch.zeros_like(self.theta)
        self.sse = np.zeros(len(nets))
        self.weight = np.zeros(len(nets))

    def __call__(self, batch: PatternBatch, backward: bool = True) -> None:
        theta, grad = self.theta.numpy(), self.grad.numpy()
        self.kernel(theta, batch.data, batch.counts, grad, self.sse, self.weight, backward)

    def mean_squared_errors(self, batch: PatternBatch) -> np.ndarray:
        """(K,) mean squared error over each network's targets."""
        self(batch, backward=False)
        return self.sse / np.maximum(self.weight, 1.0)

    def write_back(
        self, nets: Sequence[MLP], initial: np.ndarray, final: np.ndarray, epochs: int
    ) -> list[FitResult]:
        """Copy the fitted parameters into the nets; one :class:`FitResult` per net."""
        for net, row in zip(nets, self.theta, strict=True):
            net.theta.copy_(row)
        return [FitResult(float(a), float(b), epochs) for a, b in zip(initial, final, strict=True)]


def _by_spec(
    nets: Sequence[MLP],
    inputs: Sequence[np.ndarray],
    targets: Sequence[np.ndarray],
    fit_group: Callable[[Sequence[MLP], PatternBatch], list[FitResult]],
) -> list[FitResult]:
    """Run ``fit_group`` once per distinct spec among ``nets``; results in the nets' order."""
    if not len(nets) == len(inputs) == len(targets):
        raise ValueError(
            f"need one pattern set per network: {len(nets)} nets, {len(inputs)} inputs, "
            f"{len(targets)} targets"
        )
    if len(set(map(id, nets))) != len(nets):
        raise ValueError("each network may appear only once in fit_many")
    groups: dict[MLPSpec, list[int]] = {}
    for k, net in enumerate(nets):
        groups.setdefault(net.spec, []).append(k)
    results: list[FitResult | None] = [None] * len(nets)
    for members in groups.values():
        group = [nets[k] for k in members]
        batch = PatternBatch.stack(
            group, [inputs[k] for k in members], [targets[k] for k in members]
        )
        for k, result in zip(members, fit_group(group, batch), strict=True):
            results[k] = result
    return [r for r in results if r is not None]


def _forward(
    weights: list[tuple[torch.Tensor, torch.Tensor]], activations: list[str], zt: torch.Tensor
) -> list[torch.Tensor]:
    """Layer outputs in (features, patterns) layout, the input first."""
    hs = [zt]
    for (W, b), act in zip(weights, activations, strict=True):
        hs.append(activate_(act, torch.addmm(b[:, None], W, hs[-1])))
    return hs


def _mean_squared_error(
    weights: list[tuple[torch.Tensor, torch.Tensor]],
    activations: list[str],
    zt: torch.Tensor,
    yt: torch.Tensor,
    mt: torch.Tensor | None = None,
) -> float:
    err = _forward(weights, activations, zt)[-1] - yt
    if mt is None:
        return float(err.square().mean())
    return float((err * mt).square().sum() / mt.sum().clamp(min=1.0))


def squared_error_gradient(
    weights: list[tuple[torch.Tensor, torch.Tensor]],
    activations: list[str],
    zt: torch.Tensor,
    yt: torch.Tensor,
    grads: list[tuple[torch.Tensor, torch.Tensor]],
    mt: torch.Tensor | None = None,
) -> None:
    """Gradient of E = 1/2 sum (f(z) - y)^2 written into ``grads`` (views of one flat tensor).

    ``zt`` is (inputs, N) normalised inputs, ``yt`` (outputs, N) targets; ``weights`` and
    ``grads`` are (W, b) pairs per layer as from :meth:`MLP.layers`. ``mt`` (outputs, N), if
    given, is 1 where a target exists and 0 where not (a network with one output per action
    has a target only for the action taken).
    """
    hs = _forward(weights, activations, zt)
    d = hs[-1] - yt
    if mt is not None:
        d.mul_(mt)
    _activation_derivative(activations[-1], hs[-1], d)
    for layer in range(len(weights) - 1, -1, -1):
        gW, gb = grads[layer]
        torch.mm(d, hs[layer].T, out=gW)
        torch.sum(d, dim=1, out=gb)
        if layer > 0:
            d = weights[layer][0].T @ d
            _activation_derivative(activations[layer - 1], hs[layer], d)
