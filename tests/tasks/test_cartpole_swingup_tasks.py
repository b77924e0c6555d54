"""The cart-pole swing-up task: hanging starts, the wrapped PILCO cost, solvability in the track."""

import numpy as np
import pytest
import scipy.linalg

import loopfit.tasks.cartpole_swingup  # noqa: F401  (registers cartpole-swingup)
from loopfit.control.base import DiscreteController, RandomController
from loopfit.loop import run_episodes
from loopfit.tasks import make_task, task_names
from loopfit.tasks.cartpole_swingup import PoleTipCost, observe_cos_sin


def test_task_definition_and_hanging_starts():
    assert "cartpole-swingup" in task_names()
    task = make_task("cartpole-swingup")
    assert task.plant.dt_s == 0.02 and task.gamma == 0.98 and not task.terminate_at_goal
    np.testing.assert_array_equal(task.actions[:, 0], [-10.0, 0.0, 10.0])
    assert task.input_bounds.low == (-10.0,) and task.input_bounds.high == (10.0,)
    assert task.train_cycles == 250 and task.test_cycles == 500
    # the goal (grading only) is upright modulo 2 pi over the middle of the track
    upright = np.array(
        [[0.4, 3.0, 0.1, -5.0], [-0.4, 0, 2 * np.pi - 0.1, 0], [0, 0, -4 * np.pi, 0]]
    )
    off = np.array([[0.6, 0, 0, 0], [0, 0, 0.3, 0], [0, 0, np.pi, 0], [0, 0, 2 * np.pi + 0.25, 0]])
    assert task.is_goal(upright).all() and not task.is_goal(off).any()
    np.testing.assert_array_equal(task.hint_states, np.zeros((1, 4)))
    for starts in (
        task.test_start_states(),
        task.sample_train_starts(np.random.default_rng(0), 500),
    ):
        assert np.all(np.abs(starts[:, 2] - np.pi) <= 0.1)  # hanging down, small noise
        assert np.all(np.abs(starts[:, [0, 1, 3]]) <= 0.1)
        obs = task.observation(starts)
        assert obs.shape == (len(starts), 5) and np.all(obs[:, 2] < -0.99)  # cos theta
    fail = np.array([[2.41, 0, 0, 0], [-2.41, 0, np.pi, 0], [2.39, 5, 40.0, -30]])
    np.testing.assert_array_equal(task.is_failure(fail), [True, True, False])


def test_observation_is_cos_sin_of_the_unwrapped_angle():
    x = np.array([[0.5, -1.0, 0.3 + 4 * np.pi, 2.0]])
    np.testing.assert_allclose(
        observe_cos_sin(x), [[0.5, -1.0, np.cos(0.3), np.sin(0.3), 2.0]], rtol=0, atol=1e-12
    )


def test_cost_is_zero_upright_near_one_hanging_and_periodic_in_theta():
    unit = PoleTipCost(scale=1.0)
    upright = np.zeros((1, 4))
    hanging = np.array([[0.0, 0.0, np.pi, 0.0]])
    assert unit.saturation(upright)[0] == 0.0
    assert unit.saturation(hanging)[0] > 0.999  # d = 2 L = 2 m, sigma 0.5 m: 1 - exp(-8)
    np.testing.assert_allclose(unit.saturation(hanging), -np.expm1(-8.0), rtol=1e-12)
    rng = np.random.default_rng(1)
    s = rng.uniform([-2.4, -3, -np.pi, -8], [2.4, 3, np.pi, 8], size=(200, 4))
    for k in (-3, 1, 2):
        shifted = s + np.array([0.0, 0.0, 2 * np.pi * k, 0.0])
        np.testing.assert_allclose(unit.saturation(shifted), unit.saturation(s), atol=1e-12)
    np.testing.assert_allclose(  # mirror symmetry: (x, theta) -> (-x, -theta)
        unit.saturation(s * [-1, 1, -1, 1]), unit.saturation(s), atol=1e-12
    )
    # the tip distance: at theta = pi/2 over x = 0 the tip is (L, 0), d^2 = 2 L^2
    np.testing.assert_allclose(unit.saturation(np.array([[0, 0, np.pi / 2, 0]])), -np.expm1(-4.0))
    task = make_task("cartpole-swingup")
    np.testing.assert_allclose(task.immediate_cost(s, None, s), 0.01 * unit.saturation(s))
    with pytest.raises(ValueError, match="width_m"):
        PoleTipCost(width_m=0.0)


def test_random_rollout_has_finite_costs_in_unit_interval():
    task = make_task("cartpole-swingup")
    rng = np.random.default_rng(2)
    rollout = run_episodes(
        task, RandomController(task.actions, rng), task.sample_train_starts(rng, 20), 250
    )
    cost = rollout.transitions.cost
    assert np.all(np.isfinite(cost)) and np.all((cost >= 0) & (cost <= 1))
    assert np.all(cost > 0.009)  # random pushes never bring the pole up
    assert np.all(np.isfinite(task.observation(rollout.transitions.next_state)))


class _EnergySwingUp(DiscreteController):
    """Energy pumping with cart centring, LQR within 0.5 rad of upright, nearest action."""

    def __init__(self, task) -> None:
        super().__init__(task.actions)
        p = task.plant.params
        self.m, self.l, self.g = p.mass_pole_kg, p.half_length_m, p.gravity_m_s2
        A, B = task.plant.linearize(np.zeros(4), np.zeros(1))
        Q, R = np.diag([1.0, 1.0, 10.0, 1.0]), np.array([[0.01]])
        self.K = np.linalg.solve(R, B.T @ scipy.linalg.solve_continuous_are(A, B, Q, R))

    def act_index(self, obs: np.ndarray) -> np.ndarray:
        x, x_dot, cos, sin, w = obs.T
        theta = np.arctan2(sin, cos)
        energy = 0.5 * (4 / 3) * self.m * self.l**2 * w**2 + self.m * self.g * self.l * (cos - 1)
        pump = 50.0 * energy * np.sign(w * cos) - 20.0 * x - 10.0 * x_dot
        lqr = -(np.stack([x, x_dot, theta, w], axis=1) @ self.K.T)[:, 0]
        u = np.clip(np.where(np.abs(theta) < 0.5, lqr, pump), -10, 10)
        return np.abs(u[:, None] - self.actions[:, 0][None, :]).argmin(axis=1)


def test_swing_up_within_the_track_is_possible_with_the_three_actions():
    task = make_task("cartpole-swingup")
    rollout = run_episodes(
        task, _EnergySwingUp(task), task.test_start_states(50), 250, record_trajectories=True
    )
    assert not rollout.stats.failed.any()
    final = rollout.trajectories.states[:, -1]
    assert np.all(np.cos(final[:, 2]) > np.cos(0.1)) and np.all(np.abs(final[:, 0]) < 0.5)
    assert np.all(task.immediate_cost(final, None, final) < 0.001)
    assert rollout.stats.ended_in_goal.all()
