"""Batched fitting of many networks: each gets the fit it would get alone."""

import numpy as np
import pytest
import torch

from loopfit.learn import MLP, AdamConfig, AdamFitter, MLPSpec, RpropConfig, RpropFitter
from loopfit.learn.fitting import BatchedGradient, PatternBatch, _prepare, squared_error_gradient

SPEC = MLPSpec(3, (5, 5))
SIZES = (150, 480, 37, 300, 256, 511, 90, 257)  # unequal, around and off the kernel's block


def _pattern_sets(spec: MLPSpec = SPEC, sizes=SIZES) -> tuple[list, list]:
    rng = np.random.default_rng(3)
    inputs, targets = [], []
    for k, n in enumerate(sizes):
        x = rng.normal(loc=k, scale=1 + k, size=(n, spec.inputs))
        y = 0.5 + 0.4 * np.tanh(x[:, :1] - k) * np.cos(x[:, 1:2] / (1 + k))
        y = np.repeat(y, spec.outputs, axis=1)
        if spec.outputs > 1:
            y[rng.random(y.shape) < 0.5] = np.nan  # one target per pattern, as NFQ's table
            y[np.arange(n), rng.integers(spec.outputs, size=n)] = 0.3
        inputs.append(x)
        targets.append(y)
    return inputs, targets


def _nets(inputs: list, spec: MLPSpec = SPEC) -> list[MLP]:
    nets = []
    for k, x in enumerate(inputs):
        net = MLP(spec, torch.Generator().manual_seed(k))
        net.set_input_scaling(x.mean(0), x.std(0), keep_function=False)  # each its own scaling
        nets.append(net)
    return nets


def _assert_same_fits(alone: list[MLP], together: list[MLP], results_alone, results) -> None:
    for a, b, ra, rb in zip(alone, together, results_alone, results, strict=True):
        torch.testing.assert_close(b.theta, a.theta, rtol=1.3e-6, atol=1e-5)  # float32
        assert rb.initial_mse == pytest.approx(ra.initial_mse, rel=1e-6)
        assert rb.final_mse == pytest.approx(ra.final_mse, rel=1e-5)


@pytest.mark.parametrize(
    "spec", [SPEC, MLPSpec(3, (4, 6), 2, hidden_activation="tanh", output_activation="linear")]
)
def test_rprop_fit_many_of_eight_equals_eight_fits_of_one(spec):
    inputs, targets = _pattern_sets(spec)
    fitter = RpropFitter(RpropConfig(epochs=300))
    alone = _nets(inputs, spec)
    results_alone = [
        fitter.fit_many([n], [x], [y])[0] for n, x, y in zip(alone, inputs, targets, strict=True)
    ]
    together = _nets(inputs, spec)
    results = fitter.fit_many(together, inputs, targets)
    _assert_same_fits(alone, together, results_alone, results)
    assert all(r.final_mse < 0.5 * r.initial_mse for r in results)


def test_adam_fit_many_gives_each_network_its_own_shuffling():
    inputs, targets = _pattern_sets()
    fitter = AdamFitter(AdamConfig(epochs=15, batch_size=64, learning_rate=3e-3))

    def generators() -> list[torch.Generator]:
        return [torch.Generator().manual_seed(100 + k) for k in range(len(inputs))]

    alone = _nets(inputs)
    results_alone = [
        fitter.fit_many([n], [x], [y], [g])[0]
        for n, x, y, g in zip(alone, inputs, targets, generators(), strict=True)
    ]
    together = _nets(inputs)
    results = fitter.fit_many(together, inputs, targets, generators())
    _assert_same_fits(alone, together, results_alone, results)
    assert all(r.final_mse < r.initial_mse for r in results)


def test_fit_many_agrees_with_fit_and_groups_networks_by_spec():
    """Nets of two specs in one call; each fit close to the torch path's (float32 rounding
    grows over Rprop's epochs, so the weights are compared after a few and the errors after
    300)."""
    inputs, targets = _pattern_sets(sizes=SIZES[:4])
    wide = MLPSpec(3, (8,), output_activation="linear")
    nets = _nets(inputs[:2]) + _nets(inputs[2:], wide)
    reference = [net.copy() for net in nets]
    for epochs, tolerance in ((5, 1e-4), (300, None)):
        fitter = RpropFitter(RpropConfig(epochs=epochs))
        batch = [net.copy() for net in nets]
        results = fitter.fit_many(batch, inputs, targets)
        for start, net, x, y, result in zip(
            reference, batch, inputs, targets, results, strict=True
        ):
            alone = start.copy()
            expected = fitter.fit(alone, x, y)
            assert net.spec == alone.spec
            if tolerance:
                torch.testing.assert_close(net.theta, alone.theta, rtol=0, atol=tolerance)
            assert result.initial_mse == pytest.approx(expected.initial_mse, rel=1e-5)
            assert result.final_mse == pytest.approx(expected.final_mse, rel=0.05, abs=1e-5)


@pytest.mark.parametrize(
    ("activation", "hidden"),
    [
        ("sigmoid", (4, 6)),
        ("tanh", (4, 6)),
        ("relu", (4, 6)),
        ("linear", (4, 6)),
        ("tanh", (12, 9)),
    ],
)
def test_batched_gradient_equals_the_hand_written_one(activation, hidden):
    """Every activation; (12, 9) has a layer too wide to be written out whole."""
    spec = MLPSpec(3, hidden, 2, hidden_activation=activation)
    inputs, targets = _pattern_sets(spec, sizes=(700, 9))
    nets = _nets(inputs, spec)
    gradient = BatchedGradient(nets)
    batch = PatternBatch.stack(nets, inputs, targets)
    gradient(batch)
    for k, (net, x, y) in enumerate(zip(nets, inputs, targets, strict=True)):
        xt, yt, mask = _prepare(net, x, y)
        expected = torch.zeros_like(net.theta)
        squared_error_gradient(
            net.layers(),
            spec.activations(),
            net.normalise(xt).T.contiguous(),
            yt.T.contiguous(),
            net.layers(expected),
            mask.T.contiguous(),
        )
        torch.testing.assert_close(gradient.grad[k], expected, rtol=1e-4, atol=1e-4)
        assert gradient.weight[k] == float(mask.sum())


def test_weight_decay_and_bad_calls():
    inputs, targets = _pattern_sets(sizes=(200, 300))
    fitter = RpropFitter(RpropConfig(epochs=50, weight_decay=1e-2))
    plain, decayed = _nets(inputs), _nets(inputs)
    RpropFitter(RpropConfig(epochs=50)).fit_many(plain, inputs, targets)
    fitter.fit_many(decayed, inputs, targets)
    for a, b in zip(plain, decayed, strict=True):
        assert b.theta.norm() < a.theta.norm()
    with pytest.raises(ValueError, match="one pattern set per network"):
        fitter.fit_many(plain, inputs[:1], targets)
    with pytest.raises(ValueError, match="only once"):
        fitter.fit_many([plain[0], plain[0]], inputs, targets)
    with pytest.raises(ValueError, match="one generator per network"):
        AdamFitter().fit_many(plain, inputs, targets, [torch.Generator()])
    with pytest.raises(ValueError, match="inputs must have shape"):
        fitter.fit_many(plain, [inputs[0], inputs[1][:, :2]], targets)
