"""Exploration noise: OU mean reversion and stationary variance, Gaussian std, reset/select."""

import numpy as np
import pytest

from loopfit.learn.noise import GaussianNoise, NoiseConfig, OrnsteinUhlenbeckNoise


def test_ou_reverts_to_its_mean_at_rate_theta():
    theta, dt, k = 0.5, 0.1, 20
    # without diffusion the recursion is deterministic: x_k - mu = (1 - theta dt)^k (x_0 - mu)
    quiet = OrnsteinUhlenbeckNoise(1, np.random.default_rng(0), theta, sigma=0.0, dt=dt, mu=0.3)
    quiet.reset(2)
    quiet.state[:] = [[1.3], [-0.7]]
    for _ in range(k):
        x = quiet.sample(2)
    np.testing.assert_allclose(x[:, 0] - 0.3, (1 - theta * dt) ** k * np.array([1.0, -1.0]))
    # with diffusion the ensemble mean follows the same decay
    noisy = OrnsteinUhlenbeckNoise(1, np.random.default_rng(1), theta, sigma=0.2, dt=dt)
    noisy.reset(20_000)
    noisy.state[:] = 1.0
    for _ in range(k):
        x = noisy.sample(20_000)
    assert x.mean() == pytest.approx((1 - theta * dt) ** k, abs=0.01)


def test_ou_stationary_variance_is_sigma_squared_over_two_theta():
    theta, sigma, dt = 0.15, 0.2, 0.05  # Lillicrap et al. 2016, seed 001 (pendulum)
    noise = OrnsteinUhlenbeckNoise(1, np.random.default_rng(7), theta, sigma, dt)
    noise.reset(2000)
    for _ in range(1000):  # 7.5 time constants 1 / (theta dt) = 133 cycles from x_0 = 0
        noise.sample(2000)
    pooled = np.concatenate([noise.sample(2000) for _ in range(400)])
    assert pooled.mean() == pytest.approx(0.0, abs=0.02)
    assert pooled.var() == pytest.approx(sigma**2 / (2 * theta), rel=0.05)
    assert pooled.var() == pytest.approx(sigma**2 / (theta * (2 - theta * dt)), rel=0.05)
    assert noise.stationary_std == pytest.approx(sigma / np.sqrt(2 * theta))


def test_ou_noise_is_correlated_in_time_and_gaussian_noise_is_not():
    ou = OrnsteinUhlenbeckNoise(1, np.random.default_rng(2), theta=0.15, sigma=0.2, dt=0.05)
    gauss = GaussianNoise(1, np.random.default_rng(2), sigma=0.3)
    for process in (ou, gauss):
        process.reset(5000)
    for _ in range(300):  # near stationarity: lag-1 correlation 1 - theta dt = 0.9925
        ou.sample(5000)
    ou_a, ou_b = ou.sample(5000), ou.sample(5000)
    g_a, g_b = gauss.sample(5000), gauss.sample(5000)
    assert np.corrcoef(ou_a[:, 0], ou_b[:, 0])[0, 1] == pytest.approx(0.9925, abs=0.005)
    assert abs(np.corrcoef(g_a[:, 0], g_b[:, 0])[0, 1]) < 0.05


def test_gaussian_noise_has_its_std_and_mean_per_component():
    noise = GaussianNoise(2, np.random.default_rng(3), sigma=0.25, mu=0.1)
    noise.reset(1000)
    draws = np.concatenate([noise.sample(1000) for _ in range(50)])
    assert draws.shape == (50_000, 2)
    np.testing.assert_allclose(draws.std(0), 0.25, rtol=0.02)
    np.testing.assert_allclose(draws.mean(0), 0.1, atol=0.005)


def test_reset_select_and_the_batch_size_check():
    noise = OrnsteinUhlenbeckNoise(2, np.random.default_rng(4), mu=0.5)
    first = noise.sample(3)  # never reset: starts 3 episodes at mu
    assert first.shape == (3, 2)
    noise.sample(3)
    kept = noise.state[[0, 2]].copy()
    noise.select(np.array([True, False, True]))
    np.testing.assert_array_equal(noise.state, kept)
    with pytest.raises(ValueError, match="holds 2 episode"):
        noise.sample(3)
    noise.reset(4)
    np.testing.assert_array_equal(noise.state, np.full((4, 2), 0.5))


def test_same_seed_same_noise():
    def draws(seed: int) -> np.ndarray:
        noise = OrnsteinUhlenbeckNoise(1, np.random.default_rng(seed))
        noise.reset(2)
        return np.stack([noise.sample(2) for _ in range(5)])

    np.testing.assert_array_equal(draws(5), draws(5))
    assert not np.array_equal(draws(5), draws(6))


def test_noise_config_builds_either_process_and_refuses_bad_values():
    rng = np.random.default_rng(0)
    ou = NoiseConfig().make(1, rng, dt_s=0.02)
    assert isinstance(ou, OrnsteinUhlenbeckNoise) and ou.dt == 0.02 and ou.theta == 0.15
    assert NoiseConfig(dt=0.05).make(1, rng, dt_s=0.02).dt == 0.05
    gauss = NoiseConfig(kind="gaussian", sigma=0.1).make(3, rng, dt_s=0.02)
    assert isinstance(gauss, GaussianNoise) and gauss.dim == 3 and gauss.sigma == 0.1
    with pytest.raises(ValueError, match="'ou' or 'gaussian'"):
        NoiseConfig(kind="pink")
    with pytest.raises(ValueError, match="theta \\* dt < 1"):
        NoiseConfig(theta=30.0, dt=0.05)
    with pytest.raises(ValueError, match="sigma"):
        NoiseConfig(kind="gaussian", sigma=-1.0)
