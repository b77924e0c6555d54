"""The minimum-time programs: the plant's own map, known minima, and the cart-pole's limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from loopfit.control.baselines import lqr_baseline
from loopfit.control.min_time import MinimumTime, casadi_step, reaches
from loopfit.loop import run_episodes
from loopfit.plants.linear import LinearParams, LinearPlant
from loopfit.tasks import make_task
from loopfit.tasks.base import Task
from loopfit.tasks.regions import Box

DT = 0.05
X0 = 0.5


def double_integrator(goal: Box) -> Task:
    """x_ddot = u, |u| <= 1, from rest at x = X0; RK4 is exact on it."""
    plant = LinearPlant(LinearParams(((0.0, 1.0), (0.0, 0.0)), ((0.0,), (1.0,))), DT)
    start = Box((X0, 0.0), (X0, 0.0))
    return Task(
        name="double-integrator",
        description="double integrator to a box",
        plant=plant,
        actions=np.array([[-1.0], [1.0]]),
        train_starts=start,
        test_starts=start,
        working=Box((-2.0, -np.inf), (2.0, np.inf)),
        goal=goal,
        test_cycles=60,
    )


def test_the_casadi_map_is_the_plants_step_and_other_steps_are_refused():
    task = make_task("cartpole-regulator")
    step = casadi_step(task.plant)
    x, u = task.test_start_states(3), np.array([[10.0], [-3.0], [0.5]])
    got = np.array(step.map(3)(x.T, u.T)).T
    assert np.allclose(got, task.plant.step(x, u), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="mountain_car"):  # a clipped step
        casadi_step(make_task("mountaincar").plant)
    with pytest.raises(ValueError, match="not the generic integrator"):
        casadi_step(make_task("pendulum-swingup").plant)


def test_a_start_in_the_goal_needs_no_cycles():
    task = make_task("cartpole-regulator")
    found = MinimumTime(task, hold=10).solve(np.zeros(4))
    assert (found.first_entry, found.enter_and_hold) == (0, 0)
    assert found.verified


def test_the_double_integrator_reaches_a_position_in_the_bang_bang_time():
    """Full input all the way is the fastest: x_k = X0 - (k dt)^2 / 2 (exact in RK4), so the
    first entry into |x| <= eps is ceil(sqrt(2 (X0 - eps)) / dt) = 20 cycles."""
    eps = 0.02
    task = double_integrator(Box((-eps, -np.inf), (eps, np.inf)))
    found = MinimumTime(task, hold=0, confirm=3).solve(task.test_start_states(1)[0])
    assert found.first_entry == math.ceil(math.sqrt(2 * (X0 - eps)) / DT) == 20
    assert found.first_entry_verified and found.margin_below < 0


def test_the_double_integrator_comes_to_rest_in_the_bang_bang_time():
    """To |x| <= eps, |v| <= delta: accelerate for t1, brake for t1 - delta, ending at the box's
    corner (eps, -delta): t1 = sqrt(X0 - eps + delta^2 / 2), T = 2 t1 - delta (1.337 s). The
    zero-order-hold inputs are a subset of the continuous ones, so no fewer than ceil(T / dt)
    cycles; one switch inside a cycle costs at most one more (here none: 26.75 cycles, and the
    program is convex, a linear map with box constraints, so ipopt's verdicts are global).
    Holding from the corner is possible (braking needs delta^2 / 2 = 1.25 mm), so entering and
    holding takes as long."""
    eps, delta = 0.02, 0.05
    task = double_integrator(Box((-eps, -delta), (eps, delta)))
    found = MinimumTime(task, hold=10).solve(task.test_start_states(1)[0])
    t_min = 2 * math.sqrt(X0 - eps + 0.5 * delta**2) - delta
    assert math.ceil(t_min / DT) <= found.first_entry <= math.ceil(t_min / DT) + 1
    assert found.first_entry == 27
    assert found.enter_and_hold == found.first_entry
    assert found.verified
    assert not reaches(task, task.test_start_states(1)[0], np.zeros((40, 1)), 20, 0)


def test_the_cart_pole_limit_lies_below_the_lqr():
    task = make_task("cartpole-regulator")
    start = task.test_start_states()[1]  # x 0.40 m, theta 0.10 rad
    found = MinimumTime(task, hold=20, confirm=0).solve(start)
    lqr = lqr_baseline(task)[1]
    outside = run_episodes(task, lqr, start[None], task.test_cycles, record_transitions=False)
    lqr_cycles = int(outside.stats.cycles_outside_goal[0])
    assert found.verified
    assert found.first_entry <= found.enter_and_hold <= lqr_cycles
    assert found.margin_below < 0 and found.hold_margin_below < 0
