"""Every registered task's profile fits its task, and transformations derive theirs."""

import dataclasses

import numpy as np
import pytest

from loopfit.control.baselines import PID_LABEL, baseline_controllers
from loopfit.control.designed import designed_kind
from loopfit.metrics import evaluate
from loopfit.tasks import make_task, task_names
from loopfit.tasks.integrating import with_integrating_input
from loopfit.tasks.markov import with_action_repeat, with_history, with_observation_noise
from loopfit.tasks.profile import LQRWeights, TaskProfile, profile_problems


def _task(name):
    try:
        return make_task(name)
    except ValueError as error:  # an optional dependency (MuJoCo) is missing
        pytest.skip(str(error))


@pytest.mark.parametrize("name", task_names())
def test_every_registered_profile_is_consistent(name):
    task = _task(name)
    assert profile_problems(task) == []
    for kind in task.profile.designed:
        designed_kind(kind)  # a kind the control package provides
    observation = task.observation(task.test_start_states(2, seed=0))
    for label, controller in baseline_controllers(task).items():
        controller.reset(2)
        u = np.asarray(controller.act(observation))
        assert u.shape == (2, task.plant.input_dim) and np.isfinite(u).all(), label


@pytest.mark.parametrize(
    ("name", "kind", "in_goal"),
    [
        ("aircraft-pitch", "LQR", 1.0),
        ("bus-suspension", "LQR", 1.0),
        ("underwater-vehicle", PID_LABEL, 1.0),
        ("mobile-robot-positioning", PID_LABEL, 1.0),
        # the speed task's PI after set-point steps: 614 of the 1000 test episodes end in the
        # goal (tasks/dc_motor.py says why)
        ("dcmotor-speed-tracking", PID_LABEL, 0.4),
    ],
)
def test_designed_controllers_reach_the_goal_without_failing(name, kind, in_goal):
    task = make_task(name)
    baselines = baseline_controllers(task)
    assert list(baselines) == [kind]
    starts = task.test_start_states()[:10]
    ev = evaluate(task, baselines[kind], starts)
    assert ev.failures == 0 and ev.ended_in_goal >= in_goal * len(starts), ev


def test_problems_name_what_does_not_fit():
    task = make_task("cartpole-regulator")
    profile = TaskProfile(
        designed=("lqr",),
        lqr=LQRWeights(np.eye(3), np.eye(1)),
        map_variables=("theta", "phi"),
    )
    problems = profile_problems(dataclasses.replace(task, profile=profile))
    assert any("map variables" in p for p in problems)
    assert any("LQR weights Q (3, 3)" in p for p in problems)
    coordinates = LQRWeights(np.eye(2), np.eye(1), coordinates=np.ones((2, 3)))
    problems = profile_problems(
        dataclasses.replace(task, profile=TaskProfile(designed=("lqr",), lqr=coordinates))
    )
    assert any("LQR coordinates (2, 3); the plant's state needs (2, 4)" in p for p in problems)
    with pytest.raises(ValueError, match="one per row of Q"):
        LQRWeights(np.eye(2), np.eye(1), coordinates=np.ones((3, 4)))
    profile = TaskProfile(main_parameter="mass", observation_ranges=(1.0, 2.0))
    problems = profile_problems(dataclasses.replace(task, profile=profile))
    assert any("main parameter 'mass' not one of plant 'cartpole'" in p for p in problems)
    assert any("2 observation ranges for an observation of 4 columns" in p for p in problems)
    with pytest.raises(ValueError, match="observation_ranges must be finite numbers >= 0"):
        TaskProfile(observation_ranges=(1.0, -1.0))


def test_a_profile_lists_lqr_exactly_with_its_weights():
    with pytest.raises(ValueError, match="exactly when it gives LQR weights"):
        TaskProfile(designed=("lqr",))
    with pytest.raises(ValueError, match="exactly when it gives LQR weights"):
        TaskProfile(lqr=LQRWeights(np.eye(2), np.eye(1)))


def test_map_variables_default_to_the_first_two_states():
    assert TaskProfile().value_map(("p", "v", "e")) == ("p", "v")
    assert TaskProfile(map_variables=("e", "v")).value_map(("p", "v", "e")) == ("e", "v")
    assert TaskProfile().value_map(("v",)) is None


def test_transformations_derive_their_profiles():
    regulator = make_task("cartpole-regulator")
    for derived in (with_history(regulator, 1, 1), with_action_repeat(regulator, 2)):
        assert derived.profile.designed == () and derived.profile.pid is None
        assert derived.profile.picture is regulator.profile.picture
        assert derived.profile.map_variables == ("theta", "theta_dot")
        assert derived.profile.main_parameter == "mass_pole_kg"  # the base plant's parameters
        assert derived.profile.observation_ranges is None  # not the observation's columns
    assert with_observation_noise(regulator, 0.01).profile is regulator.profile


def test_the_integrating_input_puts_the_pid_behind_an_incremental_output():
    base = make_task("quadrotor-altitude")
    delta = with_integrating_input(base, (-2.0, 0.0, 2.0))
    structure = delta.profile.pid.structure
    assert (structure.increment_of, structure.max_step) == (3, 2.0)  # column 3: the held pwm
    assert delta.profile.pid.gains == base.profile.pid.gains
    registered = make_task("quadrotor-altitude-delta").profile.pid.structure
    assert (registered.increment_of, registered.max_step) == (3, 10.0)
