"""Control-quality statistics agree with hand-counted values on constructed trajectories."""

import numpy as np
import pytest

from loopfit.control import ConstantController
from loopfit.loop import EpisodeStats, Rollout, Trajectories, run_episodes
from loopfit.metrics import batch_statistics, response_metrics, trajectory_metrics
from loopfit.tasks import make_task


def _constructed_rollout():
    # 3 episodes of the cart-pole regulator: x only matters; NaN after an episode ended
    states = np.full((3, 5, 4), np.nan)
    states[0, :, 0] = [1.0, 0.5, 0.02, 0.01, 0.0]
    states[1, :3, 0] = [2.0, 2.3, 2.5]  # fails after 2 cycles
    states[2, :, 0] = [0.0, 0.0, 0.0, 0.0, 0.0]
    states[:, :, 1:] = np.where(np.isnan(states[:, :, :1]), np.nan, 0.0)
    stats = EpisodeStats(
        length=np.array([4, 2, 4]),
        failed=np.array([False, True, False]),
        goal_terminal=np.zeros(3, bool),
        truncated=np.array([True, False, True]),
        touched_goal=np.array([True, False, True]),
        ended_in_goal=np.array([True, False, True]),
        cycles_outside_goal=np.array([2, 2, 0]),
        total_cost=np.array([0.02, 0.02, 0.0]),
    )
    traj = Trajectories(states, np.zeros((3, 4, 1)), stats.length, 0.02)
    return Rollout(stats, None, traj)


def test_batch_statistics_match_hand_counts():
    task = make_task("cartpole-regulator")
    s = batch_statistics(task, _constructed_rollout(), variable="x", after_cycle=2)
    assert s.episodes == 3 and s.failure_rate == pytest.approx(1 / 3)
    assert s.touched_goal == pytest.approx(2 / 3) and s.ended_in_goal == pytest.approx(2 / 3)
    assert s.mean_cycles_outside_goal == pytest.approx(4 / 3)
    assert s.mean_cost == pytest.approx(0.04 / 3) and s.total_cost == pytest.approx(0.04)
    # x from cycle 2 on: 0.02, 0.01, 0.0 | 2.5 | 0, 0, 0 (target: the goal centre 0)
    assert s.error_mean == pytest.approx(2.53 / 7) and s.error_min == 0.0 and s.error_max == 2.5
    with pytest.raises(ValueError, match="record_trajectories"):
        batch_statistics(task, Rollout(_constructed_rollout().stats, None, None), variable="x")


def test_response_metrics_of_a_known_second_order_step():
    t = np.linspace(0.0, 10.0, 1001)
    y = 2.0 + 3.0 * (1 - np.exp(-t) * np.cos(2 * t))  # from 2 to 5 with overshoot
    u = np.where(t[:-1] < 1.0, 1.0, 0.0)
    m = response_metrics(t, y, 5.0, u)
    peak = (y.max() - 5.0) / 3.0 * 100
    assert m.overshoot_percent == pytest.approx(peak, rel=1e-6)
    rise_start = t[np.argmax((y - 2) / 3 >= 0.1)]
    rise_end = t[np.argmax((y - 2) / 3 >= 0.9)]
    assert m.rise_time_s == pytest.approx(rise_end - rise_start, abs=0.011)
    outside = np.abs((y - 2) / 3 - 1) > 0.02
    assert m.settling_time_s == pytest.approx(t[np.flatnonzero(outside)[-1] + 1], abs=0.011)
    assert m.steady_state_error == pytest.approx(0.0, abs=1e-3)
    assert m.control_effort == pytest.approx(0.01 * 100) and m.input_total_variation == 1.0
    # the input that held the start state counts: from 0.25 to u_0 = 1 and back to 0
    assert response_metrics(t, y, 5.0, u, input_before=0.25).input_total_variation == 1.75


def test_a_zero_step_has_no_rise_time_but_a_steady_state_error():
    t = np.arange(20) * 0.1
    m = response_metrics(t, np.full(20, 0.3), 0.3 + 0.0, np.zeros(19))
    assert np.isnan(m.rise_time_s) and m.steady_state_error == pytest.approx(0.0, abs=1e-15)


def test_trajectory_metrics_of_real_runs():
    task = make_task("cartpole-regulator")
    from loopfit.control.baselines import baseline_controllers

    lqr = baseline_controllers(task)["LQR"]
    traj = run_episodes(
        task, lqr, task.test_start_states(3), 500, record_trajectories=True
    ).trajectories
    metrics = trajectory_metrics(task, traj, "x")
    assert len(metrics) == 3
    assert all(abs(m.steady_state_error) < 0.05 and m.settling_time_s < 10 for m in metrics)
    const = run_episodes(
        task, ConstantController(0.0), task.test_start_states(1), 10, record_trajectories=True
    )
    assert trajectory_metrics(task, const.trajectories, "theta")[0].control_effort == 0.0


def test_smaller_treats_figures_equal_up_to_rounding_as_ties():
    from loopfit.metrics import smaller

    assert smaller(0.57, 0.58) and not smaller(0.58, 0.57)
    assert not smaller(0.3, 3 * 0.1)  # 0.3 against 0.30000000000000004: a tie
    assert 0.3 < 3 * 0.1  # which a plain comparison calls smaller
    assert not smaller(1.0, 1.0) and smaller(0.0, 1e-9)
