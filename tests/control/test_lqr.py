"""LQR on a double integrator against the analytic Riccati solution; the design is recorded."""

import numpy as np
import pytest
import scipy.linalg

from loopfit.control.lqr import design_lqr
from loopfit.plants.linear import LinearParams, LinearPlant


def _double_integrator(dt_s=0.1):
    return LinearPlant(LinearParams(((0.0, 1.0), (0.0, 0.0)), ((0.0,), (1.0,))), dt_s)


def test_continuous_lqr_matches_the_analytic_riccati_solution():
    # A = [[0, 1], [0, 0]], B = [0, 1]^T, Q = I, R = 1: P = [[sqrt 3, 1], [1, sqrt 3]], K = B^T P
    design = design_lqr(_double_integrator(), np.eye(2), np.eye(1), discrete=False)
    np.testing.assert_allclose(design.K, [[1.0, np.sqrt(3.0)]], rtol=1e-9)
    np.testing.assert_allclose(design.A, [[0.0, 1.0], [0.0, 0.0]], atol=1e-8)
    assert not design.discrete and np.all(np.real(design.poles) < 0)


def test_discrete_lqr_solves_the_discrete_riccati_equation_of_the_zoh_model():
    dt = 0.1
    design = design_lqr(_double_integrator(dt), np.eye(2), np.eye(1), discrete=True)
    Ad = np.array([[1.0, dt], [0.0, 1.0]])
    Bd = np.array([[dt**2 / 2], [dt]])
    P = scipy.linalg.solve_discrete_are(Ad, Bd, np.eye(2), np.eye(1))
    K = np.linalg.solve(np.eye(1) + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    np.testing.assert_allclose(design.K, K, rtol=1e-8)
    assert np.all(np.abs(design.poles) < 1) and design.as_dict()["discrete"]


def test_step_linearisation_of_a_linear_plant_is_its_zoh_model():
    dt = 0.1
    Ad, Bd = _double_integrator(dt).linearize_step(np.zeros(2), np.zeros(1))
    np.testing.assert_allclose(Ad, [[1.0, dt], [0.0, 1.0]], atol=1e-6)
    np.testing.assert_allclose(Bd, [[dt**2 / 2], [dt]], atol=1e-6)
    step = design_lqr(_double_integrator(dt), np.eye(2), np.eye(1), linearisation="step")
    flow = design_lqr(_double_integrator(dt), np.eye(2), np.eye(1))
    np.testing.assert_allclose(step.K, flow.K, rtol=1e-5)
    assert step.as_dict()["linearisation"] == "step"


def test_step_linearisation_needs_a_discrete_design_and_a_known_name():
    plant = _double_integrator()
    with pytest.raises(ValueError, match="discrete=True"):
        design_lqr(plant, np.eye(2), np.eye(1), discrete=False, linearisation="step")
    with pytest.raises(ValueError, match="'flow' or 'step'"):
        design_lqr(plant, np.eye(2), np.eye(1), linearisation="ramp")  # type: ignore[arg-type]


def test_cstr_lqr_sees_the_heating_increment_only_through_the_step_map():
    from loopfit.control.base import NearestAction
    from loopfit.control.baselines import baseline_controllers, lqr_design
    from loopfit.metrics import evaluate
    from loopfit.tasks import make_task

    task = make_task("cstr-temperature")
    x0 = task.hint_states[0]
    _, B_flow = task.plant.linearize(x0, np.zeros(1))
    assert np.allclose(B_flow, 0.0)  # the increment is a jump, not part of the flow
    design = lqr_design(task)
    assert design.linearisation == "step" and np.all(np.abs(design.poles) < 1)
    np.testing.assert_allclose(design.x0, x0)
    lqr = NearestAction(baseline_controllers(task)["LQR"], task.actions)
    ev = evaluate(task, lqr, task.test_start_states(50))
    assert ev.success and ev.mean_cycles_outside_goal < 60


def _double_integrator_with_target(dt_s=0.1):
    # state (p, v, r): a double integrator and an exogenous target position r (no input moves
    # it, so (A, B) is not stabilisable and no Riccati solution exists on the full state)
    A = ((0.0, 1.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return LinearPlant(LinearParams(A, ((0.0,), (1.0,), (0.0,))), dt_s)


def test_lqr_on_coordinates_regulates_the_state_relative_to_an_exogenous_one():
    plant = _double_integrator_with_target()
    T = np.array([[1.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # z = (p - r, v)
    design = design_lqr(plant, np.eye(2), np.eye(1), coordinates=T)
    on_z = design_lqr(_double_integrator(), np.eye(2), np.eye(1))
    np.testing.assert_allclose(design.K, on_z.K @ T, rtol=1e-9)  # K = K_z T
    np.testing.assert_allclose(design.poles, on_z.poles, rtol=1e-9)
    assert design.as_dict()["coordinates"] == T.tolist() and design.A.shape == (3, 3)
    with pytest.raises(ValueError, match="do not evolve on their own"):
        design_lqr(plant, np.eye(2), np.eye(1), coordinates=np.array([[1.0, 0, 0], [0, 0, 1]]))
    with pytest.raises(ValueError, match=r"Q of shape \(2, 2\)"):
        design_lqr(plant, np.eye(3), np.eye(1), coordinates=T)
