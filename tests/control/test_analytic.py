"""Analytical controllers: the CSTR's linearising controller, the maglev's scheduled LQR."""

import numpy as np

from loopfit.control.analytic import CstrLinearisingController, MaglevScheduledLQR
from loopfit.control.base import NearestAction, RandomController
from loopfit.loop import run_episodes
from loopfit.tasks import make_task


def test_linearising_controller_holds_the_unstable_reactor_temperature():
    task = make_task("cstr-temperature")
    x2_d = task.goal.centre()[1]
    controller = CstrLinearisingController(task.plant.params, x2_d)
    starts = task.test_start_states(50)
    exact = run_episodes(task, controller, starts, 300, record_trajectories=True)
    assert not exact.stats.failed.any() and exact.stats.ended_in_goal.all()
    np.testing.assert_allclose(exact.trajectories.states[:, -1, 1], x2_d, atol=1e-3)
    discrete = run_episodes(task, NearestAction(controller, task.actions), starts, 300)
    assert not discrete.stats.failed.any() and discrete.stats.ended_in_goal.all()
    rng = np.random.default_rng(0)
    random = run_episodes(task, RandomController(task.actions, rng), starts, 300)
    assert random.stats.cycles_outside_goal.mean() > 3 * discrete.stats.cycles_outside_goal.mean()


def test_scheduled_lqr_levitates_the_ball_at_every_set_point():
    task = make_task("maglev-regulator")
    controller = MaglevScheduledLQR(task.plant.params, task.plant.dt_s, u_min=0.0, u_max=24.0)
    starts = task.test_start_states(40)
    run = run_episodes(task, controller, starts, 500, record_trajectories=True)
    assert not run.stats.failed.any() and run.stats.ended_in_goal.all()
    set_points = starts[:, 0] + starts[:, 3]
    np.testing.assert_allclose(run.trajectories.states[:, -1, 0], set_points, atol=2e-5)
    voltages = run.trajectories.actions[:, -1, 0]
    np.testing.assert_allclose(
        voltages, task.plant.params.equilibrium_voltage_v(set_points), rtol=1e-3
    )
    rng = np.random.default_rng(0)
    random = run_episodes(task, RandomController(task.actions, rng), starts, 500)
    assert random.stats.failed.all()
