"""Seed 002's DC motor speed tasks: definition, cost, noise, set-point steps, rollouts."""

import numpy as np
import pytest

import loopfit.tasks.dc_motor as dc_tasks
from loopfit.control.base import DiscreteController, RandomController
from loopfit.loop import run_episodes
from loopfit.tasks import make_task


class _IntegralOnError(DiscreteController):
    """Picks the increment nearest to gain * E: an I controller quantised to the action set."""

    def __init__(self, actions: np.ndarray, gain: float) -> None:
        super().__init__(actions)
        self.gain = gain

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        wanted = self.gain * observations[:, 2]
        return np.abs(self.actions[None, :, 0] - wanted[:, None]).argmin(1)


def test_dcmotor_speed_matches_seed_002():
    task = make_task("dcmotor-speed")
    assert task.plant.dt_s == pytest.approx(1 / 30) and task.train_cycles == 150
    assert not task.terminate_at_goal and task.gamma == 1.0
    np.testing.assert_array_equal(task.actions[:, 0], [-0.3, -0.1, -0.01, 0, 0.01, 0.1, 0.3])
    starts = task.test_start_states()
    np.testing.assert_array_equal(starts[:, [0, 1, 3]], 0.0)  # at rest, U = 0
    assert np.abs(starts[:, 2]).max() <= 1 and np.abs(starts[:, 4]).max() <= 0.02
    assert np.ptp(starts[:, 4]) > 0.03  # the load differs between episodes
    train = task.sample_train_starts(np.random.default_rng(0), 200)
    assert np.abs(train[:, 1]).max() > 10 and np.all(train[:, [0, 3]] == 0)
    # seed 002 eq. (9): c = 0 if abs(w_d - w) < delta, 0.01 otherwise
    x = np.array([[0, 0, 0.019, 0.5, 0], [0, 0, -0.021, 0.5, 0], [3, 2, 0.0, -0.3, 0.01]])
    np.testing.assert_array_equal(task.immediate_cost(x, np.zeros((3, 1)), x), [0, 0.01, 0])
    assert not task.is_failure(x * 1e3).any()  # regulation without failure states
    np.testing.assert_array_equal(task.observation(x), x[:, :4])  # (I, U, E, w)


def test_observation_noise_is_seeded_and_leaves_u_exact():
    task = make_task("dcmotor-speed")
    obs = task.observation(task.test_start_states(500))
    a = task.observation_noise(obs, np.random.default_rng(7))
    b = task.observation_noise(obs, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[:, 1], obs[:, 1])
    np.testing.assert_allclose(np.std(a - obs, axis=0), [0.05, 0, 0.005, 0.005], rtol=0.15)
    assert task.stochastic


def test_tracking_steps_the_set_point_and_keeps_the_motor():
    task = make_task("dcmotor-speed-tracking")
    steps = task.exogenous
    x = task.test_start_states(64)
    assert steps(x, 0, np.random.default_rng(0)) is x and steps(x, 57, None) is x
    moved = steps(x, 100, np.random.default_rng(0))
    np.testing.assert_array_equal(np.delete(moved, 2, 1), np.delete(x, 2, 1))
    w_d = task.plant.set_point(moved)
    assert np.abs(w_d).max() <= 1 and not np.allclose(w_d, task.plant.set_point(x))
    with pytest.raises(ValueError, match="period"):
        dc_tasks.SetPointSteps(period=0)


@pytest.mark.parametrize("name", ["dcmotor-speed", "dcmotor-speed-tracking"])
def test_random_rollouts_are_finite_and_reproducible(name):
    task = make_task(name)
    starts = task.sample_train_starts(np.random.default_rng(1), 16)

    def roll(seed):
        ctrl = RandomController(task.actions, np.random.default_rng(seed))
        return run_episodes(task, ctrl, starts, task.train_cycles, rng=np.random.default_rng(2))

    a, b = roll(3), roll(3)
    assert np.all(np.isfinite(a.transitions.next_state))
    np.testing.assert_array_equal(a.transitions.next_state, b.transitions.next_state)
    assert np.all(a.stats.length == task.train_cycles) and not a.stats.failed.any()


def test_a_quantised_integral_controller_reaches_every_test_set_point():
    task = make_task("dcmotor-speed")
    ctrl = _IntegralOnError(task.actions, gain=0.5)
    out = run_episodes(
        task, ctrl, task.test_start_states(50), task.test_cycles, record_transitions=False
    )
    assert out.stats.ended_in_goal.all()


@pytest.mark.parametrize("name", ["dcmotor-speed", "dcmotor-speed-tracking"])
def test_the_tanh2_variants_cost_the_error_inside_the_goal_and_are_judged_on_the_task(name):
    base, smooth = make_task(name), make_task(f"{name}-tanh2")
    assert smooth.judged_on == name and smooth.plant.params == base.plant.params
    np.testing.assert_array_equal(smooth.test_start_states(20), base.test_start_states(20))
    x = base.test_start_states(3).copy()
    x[:, 2] = [0.0, 0.01, 0.5]  # E on the set-point, inside the 0.02 rad/s goal, outside
    u = np.zeros((3, 1))
    cost = smooth.immediate_cost(x, u, x)
    assert cost[0] == pytest.approx(0.0) and 0.0 < cost[1] < 0.01 < cost[2] <= 0.02
