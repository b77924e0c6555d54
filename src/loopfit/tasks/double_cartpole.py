"""Double cart-pole tasks: balancing (avoidance) and the upright regulator (NoTG).

Source: Riedmiller, Neural RL for Control (lecture slides), "Double cart pole" (NFQCA case
study): state ranges x in [-0.3, 0.3] m and theta_i in [-0.25, 0.25] rad, here the **working
set** (leaving it is a failure), not the start set; input voltage in [-6, 6] V. The start sets
are our choice: every start in them is caught by a saturated LQR and by the same LQR rounded to
the 5-level action set (why, and the slides' results: docs/design-notes.md).

The discrete action set is {-6, -3, 0, 3, 6} V (the slides' NFQ controller used discrete
actions but does not list them); ``input_bounds`` is the slides' [-6, 6] V for NFQCA and other
continuous-action learners. The plant is :class:`loopfit.plants.double_cartpole.DoubleCartPole`
with its defaults (CLS^2 ``CartDoublePole`` masses and lengths, dt 0.02 s, Quanser IP02 motor).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from loopfit.plants.double_cartpole import DoubleCartPole
from loopfit.tasks.base import Task
from loopfit.tasks.cartpole import draw_cart_and_poles
from loopfit.tasks.costs import AvoidanceCost, MinimumTimeCost, Tanh2Cost
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import LQRWeights, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

VOLTAGE_MAX_V = 6.0
VOLTAGE_LEVELS_V = (-6.0, -3.0, 0.0, 3.0, 6.0)
TRACK_HALF_M = 0.3
ANGLE_MAX_RAD = 0.25
_NAMES = ("x", "x_dot", "theta1", "theta1_dot", "theta2", "theta2_dot")


# -- picture -------------------------------------------------------------------------------
def draw_double_cartpole(f: Frame) -> None:
    """The cart with both poles (absolute angles from upright)."""
    params = f.plant.params
    draw_cart_and_poles(
        f,
        f.value("x"),
        [
            (params.length_pole1_m, f.value("theta1")),
            (params.length_pole2_m, f.value("theta2")),
        ],
        track=f.working("x"),
        goal=f.goal("x"),
        angle_limits=f.working("theta1"),
    )


PROFILE = TaskProfile(
    # the LQR weights with which tests/tasks/test_double_cartpole_tasks.py shows that the start
    # sets are solvable with the five voltage levels
    designed=("lqr",),
    lqr=LQRWeights(np.diag([100.0, 10.0, 100.0, 1.0, 100.0, 1.0]), np.array([[1.0]])),
    map_variables=("theta1", "theta1_dot"),
    picture=draw_double_cartpole,
    # the upper pole: the heaviest pole, and the mass that moves the fastest unstable pole of
    # the upright most (10.2 rad/s, by +-5 % under +-30 %; the lower pole's by 3 %, the cart's
    # by 1 %)
    main_parameter="mass_pole2_kg",
    # the working set's widths for x and the angles; the velocities +-0.8 m/s and +-3 rad/s,
    # the largest of random actions from the starts inside the working set (0.76 m/s,
    # 2.6 and 2.2 rad/s) rounded up
    observation_ranges=(2 * TRACK_HALF_M, 1.6, 2 * ANGLE_MAX_RAD, 6.0, 2 * ANGLE_MAX_RAD, 6.0),
)
"""Designed controller, value map, main parameter and observation ranges of the double
cart-pole tasks (one working set for all)."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


def _working() -> Box:
    return _box(x=TRACK_HALF_M, theta1=ANGLE_MAX_RAD, theta2=ANGLE_MAX_RAD)


def _actions() -> np.ndarray:
    return np.array(VOLTAGE_LEVELS_V)[:, None]


@register_task("double-cartpole-balance")
def double_cartpole_balance() -> Task:
    """Keep both poles within 0.25 rad and the cart within 0.3 m (the lecture slides), avoidance.

    Zero cost per cycle; failure (leaving the working set) is terminal with cost C- = 1.
    Starts: x in [-0.1, 0.1] m, theta_i in [-0.03, 0.03] rad, velocities 0 (our choice, see the
    module docstring). 200-cycle (4 s) training episodes, 3000-cycle (60 s) test episodes
    ("balances forever"). gamma 0.98: the double pendulum is lost well before it leaves the
    working set, so the horizon must reach further than cartpole-balance's 0.95 (20 cycles).
    """
    starts = _box(x=0.1, x_dot=0.0, theta1=0.03, theta1_dot=0.0, theta2=0.03, theta2_dot=0.0)
    return Task(
        name="double-cartpole-balance",
        description="keep both poles within 0.25 rad and the cart within 0.3 m (avoidance)",
        plant=DoubleCartPole(),
        actions=_actions(),
        train_starts=starts,
        test_starts=starts,
        working=_working(),
        goal=None,
        train_cycles=200,
        test_cycles=3000,
        cost=AvoidanceCost(),
        gamma=0.98,
        input_bounds=Box((-VOLTAGE_MAX_V,), (VOLTAGE_MAX_V,)),
        profile=PROFILE,
    )


@register_task("double-cartpole-balance-tanh2")
def double_cartpole_balance_tanh2() -> Task:
    """``double-cartpole-balance`` with the lecture slides' tanh^2 cost on x, theta1, theta2.

    The same plant, starts, working set, training and test lengths and success criterion (no
    start leaves the working set in 3000 cycles), so a policy learned here is judged exactly as
    on ``double-cartpole-balance``; only the learner's cost differs: c(s) = 0.01 * mean of
    tanh^2(|s_i| w_i) over x (mu = 0.1 m) and both pole angles (mu = 0.05 rad), failure C- = 1.
    The smooth cost pulls the cart and the poles to the centre, where the avoidance cost is
    flat and gives NFQCA's actor no direction (docs/design-notes.md).
    """
    base = double_cartpole_balance()
    return replace(
        base,
        name="double-cartpole-balance-tanh2",
        description="keep both poles within 0.25 rad and the cart within 0.3 m, tanh^2 cost",
        cost=Tanh2Cost(index=(0, 2, 4), mu=(0.1, 0.05, 0.05), scale=0.01),
        judged_on="double-cartpole-balance",
    )


@register_task("double-cartpole-regulator")
def double_cartpole_regulator() -> Task:
    """Bring the cart to x = 0 +- 0.05 m with both poles within 0.05 rad and keep it (NoTG).

    The set-point form of the lecture slides' "standard cost function": c(s, u) = 0 inside the
    tolerated region and c_trans = 0.01 outside it (minimum-time cost, as for the NFQ 2005
    cart-pole regulator), failure outside the slides' working set (terminal, C- = 1), no
    termination at the goal. The slides do not give the tolerances; ours are the cart-pole
    regulator's 0.05 m for the cart and ~3 deg (0.05 rad) for the poles, which the 5-level
    quantised LQR holds. Starts:
    x in [-0.2, 0.2] m, theta_i in [-0.03, 0.03] rad, velocities 0; 200-cycle (4 s) training
    and 3000-cycle (60 s) test episodes; gamma 0.98 (as cartpole-regulator).
    """
    starts = _box(x=0.2, x_dot=0.0, theta1=0.03, theta1_dot=0.0, theta2=0.03, theta2_dot=0.0)
    return Task(
        name="double-cartpole-regulator",
        description="double cart-pole to x = 0 +- 0.05 m, both poles within 0.05 rad (NoTG)",
        plant=DoubleCartPole(),
        actions=_actions(),
        train_starts=starts,
        test_starts=starts,
        working=_working(),
        goal=_box(x=0.05, theta1=0.05, theta2=0.05),
        terminate_at_goal=False,
        train_cycles=200,
        test_cycles=3000,
        cost=MinimumTimeCost(0.01),
        gamma=0.98,
        input_bounds=Box((-VOLTAGE_MAX_V,), (VOLTAGE_MAX_V,)),
        profile=PROFILE,
    )
