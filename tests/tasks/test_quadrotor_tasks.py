"""The seed 001 quadrotor altitude task: starts, regions, cost, observation, a random rollout."""

import dataclasses

import numpy as np
import pytest

import loopfit.tasks.quadrotor as quad_tasks
from loopfit.control.base import DiscreteController
from loopfit.loop import run_episodes
from loopfit.tasks import make_task


def test_quadrotor_altitude_matches_seed_001():
    task = make_task("quadrotor-altitude")
    plant = task.plant
    assert plant.dt_s == 0.01 and task.train_cycles == 500 and task.test_cycles == 500
    assert not task.terminate_at_goal and task.gamma == 0.99999
    omega_hover, _ = plant.hover()
    tests = task.test_start_states()
    np.testing.assert_array_equal(tests[:, 0], [-1.0, 0.0, 1.0])
    np.testing.assert_array_equal(tests[:, 1], 0.0)
    np.testing.assert_allclose(tests[:, 2], omega_hover)
    np.testing.assert_array_equal(tests[:, 3], 3.0)
    assert task.test_start_states(5).shape == (5, 4)
    train = task.sample_train_starts(np.random.default_rng(0), 400)
    assert np.abs(train[:, 0]).max() <= 2 and np.abs(train[:, 0]).max() > 1.9
    assert np.abs(train[:, 1]).max() <= 2 and np.all(train[:, 3] == 3.0)
    fail = np.array([[2.01, 0, 480, 3], [-2.01, 0, 480, 3], [1.99, 5, 480, 3]])
    np.testing.assert_array_equal(task.is_failure(fail), [True, True, False])
    assert task.input_bounds.low == (0.0,) and task.input_bounds.high == (255.0,)
    assert 121.0 in task.actions[:, 0] and task.actions.min() >= 0 and task.actions.max() <= 255


def test_cost_is_r1_shifted_to_zero_and_observation_holds_z_ddot():
    task = make_task("quadrotor-altitude")
    x = np.array([[0.0, 0.0, 485.0, 3.0], [-1.0, 0.5, 300.0, 3.0], [2.0, 0.0, 0.0, 3.0]])
    cost = task.immediate_cost(x, np.zeros((3, 1)), x)
    r1 = 1e-2 * np.exp(-np.abs(x[:, 0]))
    np.testing.assert_allclose(cost, 1e-2 - r1)
    assert np.all((cost >= 0) & (cost < 1e-2))
    obs = task.observation(x)
    assert obs.shape == (3, 3)
    np.testing.assert_array_equal(obs[:, :2], x[:, :2])
    for u in (0.0, 200.0):  # z_ddot is the state's, whatever the input
        d = task.plant.derivatives(x, np.full((3, 1), u), task.plant.params)
        np.testing.assert_allclose(obs[:, 2], d[:, 1])
    with pytest.raises(ValueError, match="k_z"):
        quad_tasks.AltitudeCost(k_z=0.0)


def test_random_rollout_has_no_nan_and_hover_input_holds_altitude():
    task = make_task("quadrotor-altitude")
    rng = np.random.default_rng(3)
    x = task.sample_train_starts(rng, 16)
    for _ in range(50):
        u = task.actions[rng.integers(task.n_actions, size=16)]
        x = task.plant.step(x, u)
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(task.observation(x)))
        assert np.all(np.isfinite(task.immediate_cost(x, u, x)))
    _, pwm = task.plant.hover()
    x = task.test_start_states()
    for _ in range(200):
        x = task.plant.step(x, np.full((3, 1), pwm))
    np.testing.assert_allclose(x[:, 0], [-1.0, 0.0, 1.0], atol=1e-5)
    assert not task.is_failure(x).any()


def test_fixed_test_starts_are_checked():
    task = make_task("quadrotor-altitude")
    with pytest.raises(ValueError, match="fixed_test_starts"):
        dataclasses.replace(task, name="bad", fixed_test_starts=np.zeros((2, 3)))


class _QuantisedPD(DiscreteController):
    """pwm nearest to hover - kp z_err - kd z_dot - ka z_ddot, from the task's action set."""

    def __init__(self, actions: np.ndarray, hover_pwm: float) -> None:
        super().__init__(actions)
        self.hover_pwm = hover_pwm

    def act_index(self, obs: np.ndarray) -> np.ndarray:
        wanted = self.hover_pwm - 20.0 * obs[:, 0] - 20.0 * obs[:, 1] - 3.0 * obs[:, 2]
        return np.abs(self.actions[None, :, 0] - wanted[:, None]).argmin(1)


def test_a_quantised_pd_controller_settles_all_three_seed_cases():
    task = make_task("quadrotor-altitude")
    ctrl = _QuantisedPD(task.actions, task.plant.hover()[1])
    out = run_episodes(task, ctrl, task.test_start_states(), task.test_cycles)
    assert not out.stats.failed.any() and out.stats.ended_in_goal.all()


def test_seed001_rewards_r2_to_r4_as_costs_by_hand():
    from loopfit.tasks import make_task

    vmax = 255.0
    # states (z_err, z_dot, omega, z_d, pwm_prev1): below and climbing, above and climbing, at rest
    x = np.array([[-1.0, 0.5, 485.0, 3.0, 121.0], [1.0, 0.5, 485.0, 3.0, 131.0], [0, 0, 485, 3, 0]])
    pwm = np.array([[131.0], [121.0], [121.0]])
    c1 = 1e-2 * (1 - np.exp(-np.abs(x[:, 0])))
    level = 1e-3 * ((pwm[:, 0] - 121.0) / vmax) ** 2
    change = 1e-3 * ((pwm[:, 0] - x[:, 4]) / vmax) ** 2
    r2 = make_task("quadrotor-altitude-r2")
    np.testing.assert_allclose(r2.immediate_cost(x[:, :4], pwm, x[:, :4]), c1 + level)
    r3 = make_task("quadrotor-altitude-r3")
    np.testing.assert_allclose(r3.immediate_cost(x, pwm, x), c1 + level + change)
    r4 = make_task("quadrotor-altitude-r4")
    towards = np.array([1.0, 0.0, 1.0])  # climbing from below: towards; from above: away
    expected = 1e-2 * (1 - np.exp(-np.abs(x[:, 1])) * towards) + change
    np.testing.assert_allclose(r4.immediate_cost(x, pwm, x), expected)
    assert r3.plant.state_names[-1] == "pwm_prev1" and r4.observation(x).shape == (3, 4)
    with pytest.raises(ValueError, match="prev_pwm_index"):
        quad_tasks.AltitudeCost(reward=3)
    with pytest.raises(ValueError, match="1, 2, 3 or 4"):
        quad_tasks.AltitudeCost(reward=5)


def test_delta_task_holds_the_pwm_starts_at_hover_and_measures_the_held_input():
    """quadrotor-altitude-delta: increments accumulate into pwm_held (clipped to 0..255), seed
    001's cases start at the hover pwm 121, and the input figures are of the pwm itself."""
    from loopfit.control import ConstantController
    from loopfit.loop import run_episodes
    from loopfit.metrics import trajectory_metrics

    task = make_task("quadrotor-altitude-delta")
    held = task.plant.state_index("pwm_held")
    starts = task.test_start_states()
    np.testing.assert_array_equal(starts[:, held], [121.0, 121.0, 121.0])
    assert task.train_starts.low[held] == 111.0 and task.train_starts.high[held] == 131.0
    assert task.input_bounds.high == (10.0,) and task.observation(starts).shape == (3, 4)
    run = run_episodes(task, ConstantController(1.0), starts[1:2], 20, record_trajectories=True)
    pwm = run.trajectories.states[0, 1:21, held]
    np.testing.assert_array_equal(pwm, 121.0 + np.arange(1, 21))
    (metrics,) = trajectory_metrics(task, run.trajectories, "z_err", 0.0, input_variable="pwm_held")
    assert metrics.input_total_variation == 19.0  # pwm 122..141, not the constant increment
    (of_increments,) = trajectory_metrics(task, run.trajectories, "z_err", 0.0)
    assert of_increments.input_total_variation == 0.0
    assert run.trajectories.states[0, -1, 0] > 0.0  # 20 pwm above hover: climbing
    top = run_episodes(task, ConstantController(10.0), starts[:1], 30).transitions
    assert top.next_state[:, held].max() == 255.0


def test_delta_tanh2_cost_is_the_tanh2_altitude_cost_plus_the_increment_penalty():
    from loopfit.tasks.costs import SumCost, Tanh2Cost

    task = make_task("quadrotor-altitude-delta-tanh2")
    starts = task.test_start_states()
    increments = np.array([[10.0], [0.0], [-3.0]])
    width = np.arctanh(np.sqrt(0.95)) / quad_tasks.ALTITUDE_TOLERANCE_M
    by_hand = 0.01 * np.tanh(np.abs(starts[:, 0]) * width) ** 2
    by_hand += quad_tasks.INCREMENT_PENALTY * (increments[:, 0] / 10.0) ** 2
    np.testing.assert_allclose(task.cost(starts, increments, starts, None), by_hand)
    assert task.cost(starts[1:2], np.zeros((1, 1)), starts[1:2], None)[0] == 0.0
    at_tolerance = starts[1:2].copy()
    at_tolerance[0, 0] = quad_tasks.ALTITUDE_TOLERANCE_M
    assert task.cost(at_tolerance, np.zeros((1, 1)), at_tolerance, None)[0] == pytest.approx(0.0095)
    with pytest.raises(ValueError, match="one or more costs"):
        SumCost(())
    assert isinstance(task.cost.terms[0], Tanh2Cost)


def test_delta_precise_cost_is_two_tanh2_scales_plus_an_l1_increment_penalty():
    from loopfit.tasks.costs import AbsoluteInputCost

    task = make_task("quadrotor-altitude-delta-precise")
    starts = task.test_start_states()
    increments = np.array([[10.0], [0.0], [-3.0]])
    by_hand = sum(
        0.01 * np.tanh(np.abs(starts[:, 0]) * np.arctanh(np.sqrt(0.95)) / mu) ** 2
        for mu in (quad_tasks.ALTITUDE_TOLERANCE_M, quad_tasks.HOLDING_TOLERANCE_M)
    )
    by_hand += quad_tasks.INCREMENT_L1_PENALTY * np.abs(increments[:, 0])
    np.testing.assert_allclose(task.cost(starts, increments, starts, None), by_hand)
    # a +3 +3 +3 -10 sawtooth costs what its total variation says, a quadratic penalty far less
    sawtooth = np.array([[3.0], [3.0], [3.0], [-10.0]])
    at_set_point = np.repeat(starts[1:2], 4, axis=0)
    assert task.cost(at_set_point, sawtooth, at_set_point, None).sum() == pytest.approx(19e-4)
    assert task.actions.tolist() == make_task("quadrotor-altitude-delta").actions.tolist()
    with pytest.raises(ValueError, match="input_weights"):
        AbsoluteInputCost((-1.0,))
    with pytest.raises(ValueError, match="1 weight"):
        AbsoluteInputCost((1.0,))(starts, np.zeros((3, 2)), starts, None)


@pytest.mark.parametrize(
    "name",
    [
        "quadrotor-altitude-delta",
        "quadrotor-altitude-delta-tanh2",
        "quadrotor-altitude-delta-precise",
    ],
)
def test_the_increment_tasks_are_judged_on_the_altitude_task(name):
    assert make_task(name).judged_on == "quadrotor-altitude"
