import numpy as np

from loopfit.control import nfq2005_cartpole_controller
from loopfit.control.baselines import baseline_controllers, lqr_design
from loopfit.metrics import evaluate
from loopfit.tasks import make_task


def test_nfq2005_linear_controller_succeeds_with_about_400_cycles_outside_goal():
    task = make_task("cartpole-regulator")
    ev = evaluate(task, nfq2005_cartpole_controller(), task.test_start_states(200))
    assert ev.success and ev.failures == 0 and ev.ended_in_goal == 200
    # NFQ 2005 reports 402.1 (seed 000: 405.2) on its 1000 test starts
    assert 330 < ev.mean_cycles_outside_goal < 470


def test_the_linear_gains_read_in_the_wrong_order_do_not_stabilise():
    task = make_task("cartpole-regulator")
    good = nfq2005_cartpole_controller()
    wrong = type(good)(good.K[:, [2, 3, 0, 1]], u_min=-10, u_max=10)
    assert evaluate(task, wrong, task.test_start_states(50)).failures > 0


def test_lqr_design_records_linearisation_and_succeeds():
    task = make_task("cartpole-regulator")
    design = lqr_design(task)
    assert design.K.shape == (1, 4) and design.A.shape == (4, 4) and design.discrete
    assert np.all(np.abs(design.poles) < 1)  # stable discrete closed loop
    ev = evaluate(task, baseline_controllers(task)["LQR"], task.test_start_states(200))
    assert ev.success and ev.mean_cycles_outside_goal < 150


def test_evaluation_is_batched_deterministic_and_can_stop_at_first_failure():
    task = make_task("cartpole-regulator")
    starts = task.test_start_states(100)
    from loopfit.control import ConstantController

    a = evaluate(task, ConstantController(10.0), starts)
    b = evaluate(task, ConstantController(10.0), starts)
    assert a == b and a.failures == 100 and a.complete and not a.success
    quick = evaluate(task, ConstantController(10.0), starts, stop_on_failure=True)
    assert not quick.complete and not quick.success and quick.failures >= 1


def test_state_feedback_baselines_are_offered_only_on_state_observations():
    assert set(baseline_controllers(make_task("cartpole-regulator"))) >= {"LQR"}
    assert baseline_controllers(make_task("cartpole-swingup")) == {}  # observes cos/sin theta
    assert set(baseline_controllers(make_task("cstr-temperature"))) == {
        "LQR",
        "analytical nonlinear",
    }
