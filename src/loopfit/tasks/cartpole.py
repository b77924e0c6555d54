"""Cart-pole tasks: the NFQ 2005 regulator and the balancing (avoidance) task."""

from __future__ import annotations

import dataclasses

import numpy as np

from loopfit.plants.cartpole import CartPole
from loopfit.tasks.base import Task
from loopfit.tasks.costs import AvoidanceCost, MinimumTimeCost
from loopfit.tasks.profile import LQRWeights, PIDChannel, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

FORCE_N = 10.0
_NAMES = ("x", "x_dot", "theta", "theta_dot")

PROFILE = TaskProfile(
    # the linear controller of Riedmiller (2005) "Neural fitted Q iteration" (ECML), then the
    # LQR with weights chosen on the regulator's test set (docs/benchmarks.md): heavier weights
    # act faster but saturate the +-10 N input and start to fail from the wider test starts
    designed=("nfq2005-linear", "lqr"),
    lqr=LQRWeights(np.diag([10.0, 1.0, 10.0, 1.0]), np.array([[0.1]])),
    map_variables=("theta", "theta_dot"),
)
"""Designed controllers and value map of every cart-pole task that observes the state."""

REGULATOR_PID = PIDPreset(
    # PID-style state feedback: one PID on the cart position and one on the pole angle, summed
    # (derivatives on the measurement). Both gains are negative in this plant's convention (a
    # positive force decreases theta_ddot), hence the gene scales.
    PIDStructure(
        (PIDChannel(0, setpoint=0.0, windup=1.0), PIDChannel(2, setpoint=0.0, windup=1.0)),
        u_min=-FORCE_N,
        u_max=FORCE_N,
        scale=(-1.0, -0.1, -2.0, -30.0, -1.0, -8.0),
    ),
    # loopfit bench pid-tuning (seed 0, 2026-12-14); (kp, ki, kd) per channel
    gains=((-2.260515, -0.052269, -2.196111), (-31.910302, -0.204294, -3.077026)),
)
"""The GA-tuned PID of ``cartpole-regulator``."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


@register_task("cartpole-regulator")
def cartpole_regulator() -> Task:
    """Bring the cart to x = 0 +- 0.05 m with the pole within 3 deg, and keep it there (NoTG).

    Riedmiller (2005) Table 3 / seed 000: training starts x in [-2.3, 2.3] m, theta in
    [-0.3, 0.3] rad, velocities 0, 100-cycle episodes; test starts x in [-1, 1] m, theta in
    [-0.3, 0.3] rad, 3000-cycle episodes; failure abs(x) > 2.4 m or abs(theta) > 0.7 rad (CLS^2);
    actions +-10 N; minimum-time cost c_trans = 0.01.

    gamma is 0.98. NFQ 2005 does not state it for this table and seed 002's default is 1, but
    with gamma 1 (clipped or unclipped targets, 5-5-5-1 or 20-10 hidden units, one NFQ
    iteration per episode) no run of ours found a successful policy within 300-400 episodes:
    without discounting the Q values of states more than 100 cycles from the goal exceed the
    failure target and the policy there is arbitrary; with 0.95 the goal 100 cycles away is
    worth almost nothing against staying outside it, and policies balance without centring
    (docs/benchmarks.md).
    """
    return Task(
        name="cartpole-regulator",
        description="NFQ 2005 cart-pole regulator: cart to 0 +- 0.05 m, pole within 3 deg (NoTG)",
        plant=CartPole(),
        actions=np.array([[-FORCE_N], [FORCE_N]]),
        train_starts=_box(x=2.3, x_dot=0.0, theta=0.3, theta_dot=0.0),
        test_starts=_box(x=1.0, x_dot=0.0, theta=0.3, theta_dot=0.0),
        working=_box(x=2.4, theta=0.7),
        goal=_box(x=0.05, theta=np.deg2rad(3.0)),
        terminate_at_goal=False,
        train_cycles=100,
        test_cycles=3000,
        cost=MinimumTimeCost(0.01),
        gamma=0.98,
        profile=dataclasses.replace(PROFILE, pid=REGULATOR_PID),
    )


@register_task("cartpole-balance")
def cartpole_balance() -> Task:
    """Keep the pole up (abs(theta) <= 12 deg) and the cart on the track (abs(x) <= 2.4 m).

    An avoidance task: zero cost per cycle, failure is terminal with cost C- = 1, gamma 0.95 as
    in the NFQ 2005 pole-balancing experiment. The failure thresholds are Gymnasium
    CartPole-v1's. Starts: x in [-0.5, 0.5] m, theta in [-0.1, 0.1] rad, velocities 0.
    """
    return Task(
        name="cartpole-balance",
        description="keep the pole within 12 deg and the cart within 2.4 m (avoidance)",
        plant=CartPole(),
        actions=np.array([[-FORCE_N], [FORCE_N]]),
        train_starts=_box(x=0.5, x_dot=0.0, theta=0.1, theta_dot=0.0),
        test_starts=_box(x=0.5, x_dot=0.0, theta=0.1, theta_dot=0.0),
        working=_box(x=2.4, theta=np.deg2rad(12.0)),
        goal=None,
        train_cycles=200,
        test_cycles=3000,
        cost=AvoidanceCost(),
        gamma=0.95,
        profile=PROFILE,
    )


@register_task("cartpole-balance-200")
def cartpole_balance_200() -> Task:
    """Seed 004's cart-pole study: CartPole-v0's limits and starts, 200-cycle episodes.

    Seed 004 (sect. 3, appendix I) learns on Gymnasium's CartPole-v0: failure at abs(theta) >
    12 deg or abs(x) > 2.4 m, starts with all four variables uniform in [-0.05, 0.05], episodes
    of at most 200 steps, "balanced" meaning 200 steps without failure; its agents discount by
    0.98. Here on loopfit's cart-pole plant (the same Barto/Sutton/Florian equations, RK4
    instead of Gymnasium's Euler step), avoidance cost, 200-cycle training and test episodes,
    gamma 0.98. ``gym/CartPole-v1`` is Gymnasium's own environment for a step-for-step check.
    """
    return dataclasses.replace(
        cartpole_balance(),
        name="cartpole-balance-200",
        description="seed 004: CartPole-v0's limits and starts, 200-cycle episodes (avoidance)",
        train_starts=_box(x=0.05, x_dot=0.05, theta=0.05, theta_dot=0.05),
        test_starts=_box(x=0.05, x_dot=0.05, theta=0.05, theta_dot=0.05),
        test_cycles=200,
        gamma=0.98,
    )
