"""Robustness variants: a changed plant parameter, sensor noise scaled to the ranges, an input
delay; the nominal task's designed controllers run on all of them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from loopfit.control.baselines import PID_LABEL, baseline_controllers
from loopfit.control.designed import designed_controller
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate
from loopfit.plants import BusSuspensionParams, rk4_step
from loopfit.tasks import (
    Box,
    make_task,
    observation_ranges,
    robustness_variants,
    with_input_delay,
    with_parameter_change,
    with_sensor_noise,
)
from loopfit.tasks.noise import GaussianNoise, NoiseSum
from loopfit.tasks.profile import profile_problems

ROBUSTNESS_TASKS = (
    "cartpole-regulator",
    "double-cartpole-balance",
    "cstr-temperature",
    "maglev-regulator",
    "dcmotor-speed",
    "dcmotor-speed-tracking",
    "quadrotor-altitude",
    "aircraft-pitch",
    "bus-suspension",
    "underwater-vehicle",
    "mobile-robot-positioning",
)


def _inputs(task, rng, count, cycles):
    """Random inputs (cycles, count, m) within the task's input bounds."""
    low, high = np.array(task.input_bounds.low), np.array(task.input_bounds.high)
    return rng.uniform(low, high, size=(cycles, count, task.plant.input_dim))


# -- parameter change ----------------------------------------------------------------------
@pytest.mark.parametrize("name", ["cartpole-regulator", "double-cartpole-balance"])
def test_a_parameter_change_reaches_the_compiled_step(name):
    task = make_task(name)
    changed = with_parameter_change(task, 1.3)
    parameter = task.profile.main_parameter
    nominal = getattr(task.plant.params, parameter)
    assert getattr(changed.plant.params, parameter) == pytest.approx(1.3 * nominal)
    assert getattr(task.plant.params, parameter) == nominal  # the nominal task is untouched
    x = task.test_start_states(5)
    u = _inputs(task, np.random.default_rng(0), 5, 1)[0]
    reference = rk4_step(
        type(task.plant).derivatives,
        x,
        u,
        changed.plant.params,
        task.plant.dt_s,
        task.plant.integrator.substeps,
    )
    np.testing.assert_allclose(changed.plant.step(x, u), reference, rtol=1e-12, atol=1e-12)
    assert np.abs(changed.plant.step(x, u) - task.plant.step(x, u)).max() > 1e-6


def test_the_quadrotor_observes_the_changed_plant_s_acceleration():
    task = make_task("quadrotor-altitude")
    heavy = with_parameter_change(task, 1.3)
    x = task.test_start_states()
    reference = rk4_step(
        type(task.plant).derivatives, x, np.full((3, 1), 121.0), heavy.plant.params, 0.01, 4
    )
    np.testing.assert_array_equal(heavy.plant.step(x, np.full((3, 1), 121.0)), reference)
    np.testing.assert_array_equal(heavy.observation(x)[:, 2], heavy.plant.acceleration(x))
    assert np.all(heavy.observation(x)[:, 2] < task.observation(x)[:, 2])  # heavier: sinks


def test_a_parameter_change_keeps_the_starts_sets_costs_and_profile():
    task = make_task("cartpole-regulator")
    light = with_parameter_change(task, 0.7, name="light")
    assert light.name == "light" and "mass_pole_kg -30 %" in light.description
    np.testing.assert_array_equal(light.test_start_states(), task.test_start_states())
    assert (light.working, light.goal, light.cost) == (task.working, task.goal, task.cost)
    assert light.profile is task.profile
    cart = with_parameter_change(task, 1.3, "mass_cart_kg")
    assert cart.plant.params.mass_cart_kg == pytest.approx(1.3)


def test_derived_and_matrix_parameters_change_as_a_whole():
    bus = with_parameter_change(make_task("bus-suspension"), 1.3)
    assert bus.plant.params == BusSuspensionParams(body_mass_kg=3250.0).linear_params()
    pitch = make_task("aircraft-pitch")
    stronger = with_parameter_change(pitch, 1.3)
    np.testing.assert_allclose(
        np.array(stronger.plant.params.B), 1.3 * np.array(pitch.plant.params.B)
    )
    assert stronger.plant.params.A == pitch.plant.params.A


def test_a_wrapped_plant_changes_its_base():
    delayed = with_input_delay(make_task("cartpole-regulator"))
    heavy = with_parameter_change(delayed, 1.3)
    assert heavy.plant.base.params.mass_pole_kg == pytest.approx(0.13)
    assert delayed.plant.base.params.mass_pole_kg == pytest.approx(0.1)
    x = heavy.test_start_states(3)
    u = np.full((3, 1), 10.0)
    plain = with_parameter_change(make_task("cartpole-regulator"), 1.3)
    np.testing.assert_allclose(
        heavy.plant.step(x, u)[:, :4], plain.plant.step(x[:, :4], x[:, 4:]), atol=1e-15
    )


# -- input delay ---------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "cycles"), [("cartpole-regulator", 1), ("maglev-regulator", 2)])
def test_a_delay_applies_the_input_chosen_cycles_earlier(name, cycles):
    task = make_task(name)
    delayed = with_input_delay(task, cycles)
    n, T = task.plant.state_dim, 12
    starts = delayed.test_start_states(4)
    neutral = np.median(task.actions, axis=0)
    np.testing.assert_array_equal(starts[:, :n], task.test_start_states(4))
    np.testing.assert_array_equal(starts[:, n:], np.tile(neutral, (4, cycles)))
    u = _inputs(task, np.random.default_rng(1), 4, T)
    applied = np.concatenate([np.broadcast_to(neutral, (cycles, 4, 1)), u])  # u_{t - cycles}
    x, xd = task.test_start_states(4), starts
    for t in range(T):
        x = task.plant.step(x, applied[t])
        xd = delayed.plant.step(xd, u[t])
        np.testing.assert_allclose(xd[:, :n], x, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(xd[:, n : n + 1], u[t])  # the newest input queues first


def test_the_delayed_task_sees_what_the_plain_task_sees_of_the_plant_state():
    for name in ("cartpole-regulator", "quadrotor-altitude", "dcmotor-speed"):
        task = make_task(name)
        delayed = with_input_delay(task)
        n = task.plant.state_dim
        rng = np.random.default_rng(2)
        rollout = run_episodes(
            task, baseline_controllers(task)[PID_LABEL], task.test_start_states(3), 40, rng=rng
        )
        t = rollout.transitions
        queue = rng.uniform(*np.array(task.input_bounds.low + task.input_bounds.high), (len(t), 1))
        s, s_next = np.hstack([t.state, queue]), np.hstack([t.next_state, t.action])
        np.testing.assert_array_equal(delayed.observation(s), task.observation(t.state))
        plain, late = (
            task.outcome(t.state, t.action, t.next_state),
            delayed.outcome(s, t.action, s_next),
        )
        for field in ("cost", "failure", "goal", "terminal"):
            np.testing.assert_array_equal(getattr(late, field), getattr(plain, field))
        np.testing.assert_array_equal(delayed.test_start_states()[:, :n], task.test_start_states())
        assert profile_problems(delayed) == []
    quadrotor = with_input_delay(make_task("quadrotor-altitude"))
    assert quadrotor.test_start_states()[0, 4] == 121.0  # the hover pwm, not pwm 0


# -- sensor noise --------------------------------------------------------------------------
def test_sensor_noise_has_the_fraction_of_each_range_as_its_std():
    task = make_task("cartpole-regulator")
    noisy = with_sensor_noise(task, 0.01)
    ranges = np.array(observation_ranges(task))
    draws = noisy.observation_noise(np.zeros((100_000, 4)), np.random.default_rng(0))
    np.testing.assert_allclose(draws.std(axis=0), 0.01 * ranges, rtol=0.02)
    np.testing.assert_allclose(draws.mean(axis=0), 0.0, atol=0.02 * 0.01 * ranges.max())
    assert noisy.profile is task.profile and noisy.plant is task.plant


def test_sensor_noise_adds_to_the_task_s_own_and_leaves_unmeasured_columns_exact():
    task = make_task("dcmotor-speed")  # own noise std (0.05 A, 0 V, 0.005, 0.005 rad/s)
    noisy = with_sensor_noise(task, 0.01)
    assert isinstance(noisy.observation_noise, NoiseSum)
    draws = noisy.observation_noise(np.zeros((100_000, 4)), np.random.default_rng(0))
    own = np.array(task.observation_noise.std)
    added = 0.01 * np.array(observation_ranges(task))
    np.testing.assert_allclose(draws.std(axis=0), np.hypot(own, added), rtol=0.02)
    assert np.all(draws[:, 1] == 0.0)  # U, the controller's own held voltage


def test_ranges_come_from_a_bounded_working_set_where_none_are_declared():
    task = make_task("cartpole-regulator")
    bounded = dataclasses.replace(
        task,
        working=Box((-2.4, -5.0, -0.7, -8.0), (2.4, 5.0, 0.7, 8.0)),
        profile=dataclasses.replace(task.profile, observation_ranges=None),
    )
    assert observation_ranges(bounded) == pytest.approx((4.8, 10.0, 1.4, 16.0))
    draws = with_sensor_noise(bounded, 0.02).observation_noise(
        np.zeros((50_000, 4)), np.random.default_rng(3)
    )
    np.testing.assert_allclose(draws.std(axis=0), [0.096, 0.2, 0.028, 0.32], rtol=0.03)


# -- errors ----------------------------------------------------------------------------------
def _one_line(error):
    text = str(error.value)
    assert "\n" not in text, text
    return text


def test_bad_inputs_give_one_line_errors():
    task = make_task("cartpole-regulator")
    with pytest.raises(ValueError) as e:
        with_parameter_change(task, 1.3, "mass")
    text = _one_line(e)
    assert "'mass'" in text and "'cartpole'" in text and "mass_pole_kg" in text
    for factor in (0.0, -0.7, float("nan"), "1.3"):
        with pytest.raises(ValueError, match="factor must be a positive number") as e:
            with_parameter_change(task, factor)
        _one_line(e)
    with pytest.raises(ValueError, match="'input_mode' of plant 'double_cartpole' is not a number"):
        with_parameter_change(make_task("double-cartpole-balance"), 1.3, "input_mode")
    with pytest.raises(ValueError, match="names no main parameter") as e:
        with_parameter_change(make_task("pendulum-swingup"), 1.3)
    assert "mass_kg" in _one_line(e)
    for cycles in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="delay must be an integer >= 1") as e:
            with_input_delay(task, cycles)
        _one_line(e)
    with pytest.raises(ValueError, match="noise fraction must be a positive number"):
        with_sensor_noise(task, 0.0)
    with pytest.raises(ValueError, match=r"no range for x_dot, theta_dot") as e:
        with_sensor_noise(make_task("cartpole-balance"))
    _one_line(e)
    no_ranges = make_task("mobile-robot-positioning")
    no_ranges = dataclasses.replace(
        no_ranges, profile=dataclasses.replace(no_ranges.profile, observation_ranges=None)
    )
    with pytest.raises(ValueError, match="declares no observation_ranges") as e:
        with_sensor_noise(no_ranges)
    _one_line(e)


# -- the robustness table's use ------------------------------------------------------------
def test_the_nominal_designed_controllers_run_on_every_cartpole_variant():
    task = make_task("cartpole-regulator")
    controllers = baseline_controllers(task)
    assert set(controllers) >= {"LQR", PID_LABEL}
    variants = robustness_variants(task)
    assert list(variants) == [
        "mass_pole_kg +30 %",
        "mass_pole_kg -30 %",
        "noise 1 %",
        "delay 1 cycle",
    ]
    for label, variant in variants.items():
        starts = variant.test_start_states(10)
        np.testing.assert_array_equal(starts[:, :4], task.test_start_states(10))
        for controller in controllers.values():
            result = evaluate(variant, controller, starts=starts, cycles=200)
            assert result.n_episodes == 10, label
    delayed = variants["delay 1 cycle"]
    assert set(baseline_controllers(delayed)) == {PID_LABEL}  # acts on the observation
    designed_controller(variants["mass_pole_kg +30 %"], "lqr")  # designed for the heavy pole


@pytest.mark.parametrize("name", ROBUSTNESS_TASKS)
def test_every_robustness_task_has_its_variants(name):
    task = make_task(name)
    variants = robustness_variants(task)
    assert len(variants) == 4
    for variant in variants.values():
        assert profile_problems(variant) == []
        starts = variant.test_start_states(2)
        u = np.repeat(task.actions[:1], 2, axis=0)
        assert np.isfinite(variant.plant.step(starts, u)).all()
    noise = variants["noise 1 %"].observation_noise
    parts = noise.parts if isinstance(noise, NoiseSum) else (noise,)
    assert isinstance(parts[-1], GaussianNoise)
    np.testing.assert_allclose(parts[-1].std, 0.01 * np.array(observation_ranges(task)))
