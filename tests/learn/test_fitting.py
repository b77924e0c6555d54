import numpy as np
import pytest
import torch

from loopfit.learn import MLP, MLPSpec, RpropConfig, RpropFitter
from loopfit.learn.fitting import squared_error_gradient

_TORCH_ACT = {"sigmoid": torch.sigmoid, "tanh": torch.tanh, "relu": torch.relu}


@pytest.mark.parametrize("activation", ["sigmoid", "tanh", "relu"])
def test_hand_written_gradient_equals_autograd(activation):
    spec = MLPSpec(5, (4, 3), 1, hidden_activation=activation)
    net = MLP(spec, torch.Generator().manual_seed(1))
    x, y = torch.randn(40, 5), torch.rand(40, 1)
    theta = net.theta.clone().requires_grad_()
    h = x
    for (W, b), act in zip(net.layers(theta), spec.activations(), strict=True):
        h = _TORCH_ACT[act](h @ W.T + b)
    (0.5 * (h - y).square().sum()).backward()
    grad = torch.zeros_like(net.theta)
    squared_error_gradient(
        net.layers(), spec.activations(), x.T.contiguous(), y.T.contiguous(), net.layers(grad)
    )
    torch.testing.assert_close(grad, theta.grad, atol=1e-5, rtol=1e-4)


def test_rprop_fits_a_known_smooth_function():
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(2000, 2))
    y = 0.5 + 0.3 * np.sin(2 * x[:, 0]) * np.cos(x[:, 1])
    net = MLP(MLPSpec(2, (10, 10)), torch.Generator().manual_seed(0))
    net.set_input_scaling(x.mean(0), x.std(0), keep_function=False)
    result = RpropFitter(RpropConfig(epochs=300)).fit(net, x, y)
    assert result.initial_mse > 1e-2
    assert result.final_mse < 1e-3
    x_new = rng.uniform(-1, 1, size=(500, 2))
    y_new = 0.5 + 0.3 * np.sin(2 * x_new[:, 0]) * np.cos(x_new[:, 1])
    assert np.mean((net.predict(x_new)[:, 0] - y_new) ** 2) < 2e-3


def test_rescaling_inputs_keeps_the_function():
    net = MLP(MLPSpec(3, (5,)), torch.Generator().manual_seed(0))
    x = np.random.default_rng(0).normal(size=(20, 3)) * [1, 10, 100]
    before = net.predict(x)
    net.set_input_scaling(x.mean(0), x.std(0))
    np.testing.assert_allclose(net.predict(x), before, atol=1e-5)


def test_save_and_load_round_trip(tmp_path):
    net = MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(3))
    net.set_input_scaling(np.arange(5.0), np.arange(1.0, 6.0))
    net.save(tmp_path / "n.safetensors")
    back = MLP.load(tmp_path / "n.safetensors")
    x = np.random.default_rng(0).normal(size=(7, 5))
    np.testing.assert_array_equal(back.predict(x), net.predict(x))
    assert back.spec == net.spec


def test_assign_takes_parameters_and_scaling_of_the_same_spec_only():
    net = MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(3))
    other = MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(4))
    other.set_input_scaling(np.arange(5.0), np.arange(1.0, 6.0))
    net.assign(other)
    x = np.random.default_rng(0).normal(size=(7, 5))
    np.testing.assert_array_equal(net.predict(x), other.predict(x))
    other.reset_parameters(torch.Generator().manual_seed(5))  # a copy, not a view
    assert not np.array_equal(net.predict(x), other.predict(x))
    with pytest.raises(ValueError, match="cannot assign a network of"):
        net.assign(MLP(MLPSpec(5, (4,))))


def test_fitting_rejects_bad_patterns():
    net = MLP(MLPSpec(2, (3,)))
    fitter = RpropFitter(RpropConfig(epochs=2))
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        fitter.fit(net, np.zeros((4, 3)), np.zeros(4))
    with pytest.raises(FloatingPointError, match="NaN"):
        fitter.fit(net, np.full((4, 2), np.nan), np.zeros(4))
    with pytest.raises(ValueError, match="epochs"):
        RpropConfig(epochs=0)
    with pytest.raises(ValueError, match="unknown hidden_activation"):
        MLPSpec(2, (3,), hidden_activation="swish")  # type: ignore[arg-type]


def test_adam_fits_the_same_function_through_the_same_interface():
    from loopfit.learn import AdamConfig, AdamFitter

    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(2000, 2))
    y = 0.5 + 0.3 * np.sin(2 * x[:, 0]) * np.cos(x[:, 1])
    net = MLP(MLPSpec(2, (10, 10), hidden_activation="tanh"), torch.Generator().manual_seed(0))
    net.set_input_scaling(x.mean(0), x.std(0), keep_function=False)
    result = AdamFitter(AdamConfig(epochs=60, batch_size=64, learning_rate=3e-3)).fit(net, x, y)
    assert result.initial_mse > 1e-2 and result.final_mse < 2e-3
    with pytest.raises(ValueError, match="batch_size"):
        AdamConfig(batch_size=0)


def test_nfq_config_chooses_the_optimiser_and_round_trips_through_yaml(tmp_path):
    from loopfit.experiment import LearnConfig
    from loopfit.learn import AdamConfig, NFQConfig

    config = LearnConfig(settings=NFQConfig(optimiser="adam", adam=AdamConfig(epochs=3)))
    config.save(tmp_path / "c.yaml")
    again = LearnConfig.load(tmp_path / "c.yaml")
    assert again.settings.optimiser == "adam" and again.settings.adam.epochs == 3
    with pytest.raises(ValueError, match="optimiser must be"):
        NFQConfig(optimiser="sgd")


def test_adam_shuffles_by_the_run_seed_unless_its_own_seed_is_set():
    """Two runs of different seeds shuffle Adam's minibatches differently, of one seed alike."""
    from loopfit.learn import AdamConfig, NFQConfig
    from loopfit.learn.fitting import adam_seed
    from loopfit.learn.registry import make_learner
    from loopfit.tasks import make_task

    task = make_task("cartpole-regulator")
    settings = NFQConfig(optimiser="adam", adam=AdamConfig(epochs=2, batch_size=8))
    rng = np.random.default_rng(0)
    inputs, targets = rng.uniform(-1, 1, (64, 5)), rng.uniform(0.1, 0.9, (64, 1))
    start = MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(0))

    def fitted(run_seed: int, config: NFQConfig = settings) -> np.ndarray:
        learner = make_learner("nfq", task, config, seed=run_seed)
        net = start.copy()
        learner.fitter.fit(net, inputs, targets)  # the same start: only the shuffling differs
        return net.theta.numpy()

    assert make_learner("nfq", task, settings, seed=4).fitter.config.seed == adam_seed(4)
    assert adam_seed(4) != adam_seed(5) and adam_seed(4) != 4
    np.testing.assert_array_equal(fitted(1), fitted(1))
    assert not np.array_equal(fitted(1), fitted(2))
    own = NFQConfig(optimiser="adam", adam=AdamConfig(epochs=2, batch_size=8, seed=7))
    np.testing.assert_array_equal(fitted(1, own), fitted(2, own))  # a set seed is kept
    # an NFQ built directly (as Fitted Q Evaluation builds its own) derives it from its seed too
    from loopfit.learn import NFQ

    direct = NFQ(task, settings, seed=4).fitter.generator.initial_seed()
    assert direct == make_learner("nfq", task, settings, seed=4).fitter.generator.initial_seed()
