"""A policy of increments run on the task without the integrating input."""

import numpy as np
import pytest

from loopfit.control.base import Controller
from loopfit.control.held_input import HeldInputController, on_task
from loopfit.loop import run_episodes
from loopfit.tasks import make_task


class _Ramp(Controller):
    """An increment that depends on the observation (the held force is its last column)."""

    def act(self, observations):
        return np.clip(-0.5 * observations[:, :1] - 0.1 * observations[:, -1:], -2.0, 2.0)


def test_a_held_input_controller_meets_what_the_integrating_plant_meets():
    smooth = make_task("cartpole-regulator-smooth")
    regulator = make_task(smooth.judged_on)
    starts = smooth.test_start_states()[:20]
    there = run_episodes(smooth, _Ramp(), starts, 200, record_trajectories=True)
    here = run_episodes(
        regulator,
        on_task(_Ramp(), smooth, regulator),
        starts[:, :4],
        200,
        record_trajectories=True,
    )
    np.testing.assert_array_equal(here.trajectories.states, there.trajectories.states[..., :4])
    np.testing.assert_array_equal(here.trajectories.actions, there.trajectories.states[:, 1:, 4:])
    np.testing.assert_array_equal(here.stats.cycles_outside_goal, there.stats.cycles_outside_goal)


def test_on_task_leaves_other_controllers_alone_and_refuses_another_plant():
    regulator, smooth = make_task("cartpole-regulator"), make_task("cartpole-regulator-smooth")
    ramp = _Ramp()
    assert on_task(ramp, regulator, regulator) is ramp
    assert isinstance(on_task(ramp, smooth, regulator), HeldInputController)
    with pytest.raises(ValueError, match="cannot run on"):
        on_task(ramp, smooth, make_task("maglev-regulator"))
    controller = HeldInputController(ramp, [-10.0], [10.0], [0.0])
    with pytest.raises(ValueError, match="reset it first"):
        controller.act(np.zeros((3, 4)))
