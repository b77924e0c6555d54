"""Underwater vehicle: derivatives against the formula, the holding thrust, the task."""

import math

import numpy as np
import pytest

import loopfit.tasks.underwater_vehicle  # noqa: F401  (registers the task)
from loopfit.control.base import ConstantController, RandomController
from loopfit.loop import run_episodes
from loopfit.plants.base import Integrator
from loopfit.plants.underwater_vehicle import UnderwaterVehicle, UnderwaterVehicleParams
from loopfit.tasks import make_task


def _reference_v_dot(v: float, u: float) -> float:
    """Hafner & Riedmiller (2011) / SPECS.md, written out one scalar at a time."""
    c = 1.2 + 0.2 * math.sin(abs(v))
    m = 3.0 + 1.5 * math.sin(abs(v))
    k = 0.5 - 0.5 * math.tanh(0.1 * (abs(c * v * abs(v) - u) - 30.0))
    return (u * k - c * v * abs(v)) / m


def test_derivatives_match_the_formula():
    plant = UnderwaterVehicle()
    rng = np.random.default_rng(0)
    v = rng.uniform(-6, 6, 200)
    u = rng.uniform(-30, 30, 200)
    ours = plant.derivatives(v[:, None], u[:, None], plant.params)[:, 0]
    ref = [_reference_v_dot(a, b) for a, b in zip(v, u, strict=True)]
    np.testing.assert_allclose(ours, ref, rtol=1e-13, atol=1e-13)


def test_holding_thrust_keeps_4_m_s():
    plant = UnderwaterVehicle()
    u = plant.holding_thrust(4.0)
    assert u == pytest.approx(16.82, abs=0.01)
    assert _reference_v_dot(4.0, u) == pytest.approx(0.0, abs=1e-10)
    assert plant.holding_thrust(-4.0) == pytest.approx(-u)
    v = np.array([[4.0]])
    for _ in range(100):
        v = plant.step(v, np.array([[u]]))
    assert v[0, 0] == pytest.approx(4.0, abs=1e-8)


def test_ten_substeps_match_a_fine_integration_and_batches_match_single_states():
    rng = np.random.default_rng(1)
    v = rng.uniform(-5, 5, (64, 1))
    u = rng.uniform(-30, 30, (64, 1))
    plant = UnderwaterVehicle()
    fine = UnderwaterVehicle(integrator=Integrator("rk4", 256))
    error = np.abs(plant.step(v, u) - fine.step(v, u))[:, 0]
    assert error.max() < 2e-5  # a step across v = 0 (kink of sin(abs(v)))
    assert np.median(error) < 1e-11
    single = np.concatenate([plant.step(v[i : i + 1], u[i : i + 1]) for i in range(64)])
    np.testing.assert_array_equal(plant.step(v, u), single)


def test_linearisation_at_the_set_point_matches_the_analytic_derivative():
    plant = UnderwaterVehicle()
    u0 = plant.holding_thrust(4.0)
    A, B = plant.linearize(np.array([4.0]), np.array([u0]))
    h = 1e-5
    A_ref = (_reference_v_dot(4 + h, u0) - _reference_v_dot(4 - h, u0)) / (2 * h)
    B_ref = (_reference_v_dot(4, u0 + h) - _reference_v_dot(4, u0 - h)) / (2 * h)
    assert A[0, 0] == pytest.approx(A_ref, rel=1e-6) and A[0, 0] < 0
    assert B[0, 0] == pytest.approx(B_ref, rel=1e-6) and B[0, 0] > 0


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="mass_amplitude_kg"):
        UnderwaterVehicleParams(mass_amplitude_kg=3.0)
    with pytest.raises(ValueError, match="drag_base"):
        UnderwaterVehicleParams(drag_base=float("nan"))


def test_task_matches_rele_and_random_rollout_is_finite():
    task = make_task("underwater-vehicle")
    assert task.plant.dt_s == 0.03 and task.train_cycles == 800 and not task.terminate_at_goal
    np.testing.assert_array_equal(task.actions[:, 0], [-30, -15, 0, 15, 30])
    assert task.input_bounds.low == (-30.0,) and task.input_bounds.high == (30.0,)
    np.testing.assert_array_equal(task.is_goal(np.array([[3.75], [4.29], [4.31]])), [1, 1, 0])
    starts = task.test_start_states(20)
    rollout = run_episodes(
        task, RandomController(task.actions, np.random.default_rng(2)), starts, 200
    )
    assert np.all(np.isfinite(rollout.transitions.next_state))
    assert not rollout.stats.failed.any()
    # Full thrust reaches the goal from rest.
    hold = run_episodes(task, ConstantController(30.0), np.zeros((1, 1)), 200)
    assert hold.stats.touched_goal[0]


def test_the_tanh2_variant_costs_the_speed_error_inside_the_goal():
    base, smooth = make_task("underwater-vehicle"), make_task("underwater-vehicle-tanh2")
    assert smooth.judged_on == "underwater-vehicle" and smooth.goal == base.goal
    v = np.array([[4.0], [4.2], [2.0]])  # on the set-point, inside the goal, outside
    cost = smooth.immediate_cost(v, np.zeros((3, 1)), v)
    assert cost[0] == 0.0 and 0.0 < cost[1] < 0.01 < cost[2] <= 0.02
