"""The mass-spring-damper of docs/adding-a-plant.md: physics, registration, profile, picture."""

import numpy as np
import pytest

from loopfit.control.baselines import baseline_controllers, lqr_design
from loopfit.metrics import evaluate
from loopfit.plants.mass_spring import MassSpringDamper, MassSpringParams
from loopfit.tasks import TaskEnv, make_task, task_names
from loopfit.tasks.picture import render_frame


def test_undamped_block_follows_the_closed_form():
    plant = MassSpringDamper(MassSpringParams(damping_n_s_m=0.0))
    w = np.sqrt(plant.params.stiffness_n_m / plant.params.mass_kg)
    x0 = np.array([[0.5, 0.0], [0.0, 1.0], [-0.3, 0.4]])
    x = x0
    for k in range(1, 41):  # 2 s
        x = plant.step(x, np.zeros((3, 1)))
        t = k * plant.dt_s
        ref = x0[:, 0] * np.cos(w * t) + x0[:, 1] / w * np.sin(w * t)
        np.testing.assert_allclose(x[:, 0], ref, rtol=0, atol=1e-6)


def test_linearisation_is_the_analytic_jacobian():
    plant = MassSpringDamper(MassSpringParams(mass_kg=2.0, stiffness_n_m=4.0, damping_n_s_m=1.0))
    A, B = plant.linearize(np.array([0.1, -0.2]), np.array([0.5]))
    np.testing.assert_allclose(A, [[0, 1], [-2, -0.5]], atol=1e-9)
    np.testing.assert_allclose(B, [[0], [0.5]], atol=1e-9)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="mass_kg"):
        MassSpringParams(mass_kg=0.0)
    with pytest.raises(ValueError, match="damping_n_s_m"):
        MassSpringParams(damping_n_s_m=-1.0)


def test_the_registry_finds_the_task_and_its_lqr_succeeds():
    assert "mass-spring-regulator" in task_names()
    task = make_task("mass-spring-regulator")
    assert list(baseline_controllers(task)) == ["LQR"]
    assert np.all(np.abs(lqr_design(task).poles) < 1)
    result = evaluate(task, baseline_controllers(task)["LQR"])
    assert result.success and result.mean_cycles_outside_goal < 40


def test_the_picture_draws_and_the_env_renders_it():
    task = make_task("mass-spring-regulator")
    here, there = render_frame(task, np.array([-0.4, 0.0])), render_frame(task, np.array([0.4, 0]))
    assert here.shape == (320, 480, 3) and not np.array_equal(here, there)
    env = TaskEnv("mass-spring-regulator", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(2)
    assert env.render().shape == (320, 480, 3)
