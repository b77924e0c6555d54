"""Cart-pole tasks: the NFQ 2005 regulator and the balancing (avoidance) task."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from loopfit.plants.cartpole import CartPole
from loopfit.tasks.base import Task
from loopfit.tasks.canvas import (
    CART,
    GOAL,
    INPUT,
    JOINT,
    LIMIT,
    LIMIT_FAINT,
    POLE,
    POLE2,
    TRACK,
    WHEEL,
    View,
)
from loopfit.tasks.costs import (
    AbsoluteInputCost,
    AvoidanceCost,
    MinimumTimeCost,
    SumCost,
    Tanh2Cost,
)
from loopfit.tasks.integrating import with_integrating_input
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import LQRWeights, PIDChannel, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

FORCE_N = 10.0
_NAMES = ("x", "x_dot", "theta", "theta_dot")


# -- picture -------------------------------------------------------------------------------
def draw_cart_and_poles(
    f: Frame,
    x: float,
    poles: Sequence[tuple[float, float]],
    *,
    track: tuple[float | None, float | None],
    goal: tuple[float | None, float | None],
    angle_limits: tuple[float | None, float | None],
) -> None:
    """A cart at ``x`` [m] carrying poles (full length [m], angle from upright [rad]).

    The track ends of the working set (red stops), the goal band of ``x`` (green), the working
    set's angle limits of the lowest pole (dashed rays) and the input as an arrow on the cart.
    """
    c = f.canvas
    total = sum(length for length, _ in poles)
    lo = track[0] if track[0] is not None else -total
    hi = track[1] if track[1] is not None else total
    cart_w = min(0.4 * total, 0.5 * (hi - lo))  # Gymnasium's proportions; narrow on a short track
    cart_h = 0.6 * cart_w
    wheel_r = 0.22 * cart_h
    margin = 0.5 * cart_w + 0.35 * total
    limits = [abs(b) for b in angle_limits if b is not None]
    hang = len(limits) < 2 or max(limits) > math.pi / 2 + 1e-9  # poles may point downwards
    rail_y = -(cart_h + 2 * wheel_r)  # world height of the rail, the top hinge at y = 0
    up = 1.08 * total
    down = max(1.08 * total, -rail_y + 0.05 * total) if hang else -rail_y + 0.08 * total
    top, bottom = c.text_band, c.height - 6
    scale = min(c.width / (hi - lo + 2 * margin), (bottom - top) / (up + down))
    free = (bottom - top) - (up + down) * scale
    view = View(scale, (c.width / 2 - scale * (lo + hi) / 2, top + free / 2 + up * scale))

    # track, goal band, track ends
    rail = view(0.0, rail_y)[1]
    c.line([(0, rail), (c.width, rail)], TRACK, 3)
    if goal != (None, None):
        g0 = view(goal[0] if goal[0] is not None else lo - margin, 0)[0]
        g1 = view(goal[1] if goal[1] is not None else hi + margin, 0)[0]
        c.rectangle(g0, rail - 3, g1, rail + 4, GOAL)
    for end in track:
        if end is not None:
            px = view(end, 0)[0]
            c.line([(px, rail + 4), (px, view(0, rail_y + 0.7 * cart_h)[1])], LIMIT, 3)
    c.line([(view(0, 0)[0], rail + 3), (view(0, 0)[0], rail + 8)], TRACK, 1)  # x = 0

    # the working set's angle limits of the lowest pole, as rays from the hinge
    hinge = view(x, 0.0)
    for b in angle_limits:
        if b is not None and abs(b) < math.pi / 2 - 1e-9:
            ray = 1.05 * poles[0][0]
            c.dashed(hinge, view(x + ray * math.sin(b), ray * math.cos(b)), LIMIT_FAINT, 1.5)

    # cart, wheels, poles
    c.rectangle(*view(x - cart_w / 2, 0.0), *view(x + cart_w / 2, -cart_h), CART)
    for side in (-0.3, 0.3):
        c.circle(view(x + side * cart_w, -cart_h - wheel_r), wheel_r * scale, WHEEL)
    width = float(np.clip(0.07 * total * scale, 4.0, 12.0))
    px, py = x, 0.0
    for k, (length, theta) in enumerate(poles):
        ex, ey = px + length * math.sin(theta), py + length * math.cos(theta)
        c.rod(view(px, py), view(ex, ey), POLE if k % 2 == 0 else POLE2, width)
        c.circle(view(px, py), 0.35 * width, JOINT)
        px, py = ex, ey

    # the input: an arrow from the cart's side, pointing the way it pushes
    frac = f.input_fraction()
    if frac is not None and abs(frac) > 1e-9:
        sign = math.copysign(1.0, frac)
        start = view(x + sign * cart_w / 2, -cart_h / 2)
        end = (start[0] + sign * max(10.0, abs(frac) * cart_w * scale), start[1])
        c.arrow([start, end], INPUT, 3.0, 8.0)


def draw_cartpole(f: Frame) -> None:
    """The cart on its track, the pole at ``theta`` from upright (positive leans to +x)."""
    params = f.plant.params
    draw_cart_and_poles(
        f,
        f.value("x"),
        [(2.0 * params.half_length_m, f.value("theta"))],
        track=f.working("x"),
        goal=f.goal("x"),
        angle_limits=f.working("theta"),
    )


PROFILE = TaskProfile(
    # the linear controller of Riedmiller (2005) "Neural fitted Q iteration" (ECML), then the
    # LQR with weights chosen on the regulator's test set (docs/benchmarks.md): heavier weights
    # act faster but saturate the +-10 N input and start to fail from the wider test starts
    designed=("nfq2005-linear", "lqr"),
    lqr=LQRWeights(np.diag([10.0, 1.0, 10.0, 1.0]), np.array([[0.1]])),
    map_variables=("theta", "theta_dot"),
    picture=draw_cartpole,
    # the pole is the load the controller balances (the cart is the actuator's own mass)
    main_parameter="mass_pole_kg",
)
"""Designed controllers, value map and main parameter of every cart-pole task that observes
the state."""

REGULATOR_RANGES = (4.8, 8.0, 2 * 0.7, 10.0)
"""Ranges of (x, x_dot, theta, theta_dot) of ``cartpole-regulator``: the working set's widths
for x and theta; +-4 m/s and +-5 rad/s for the velocities, the largest speeds of random
actions from the training starts (3.2 m/s, 4.2 rad/s inside the working set) rounded up."""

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

    Riedmiller 2005, Table 3 (also in the lecture slides): training starts x in [-2.3, 2.3] m, theta
    in [-0.3, 0.3] rad, velocities 0, 100-cycle episodes; test starts x in [-1, 1] m, theta in
    [-0.3, 0.3] rad, 3000-cycle episodes; failure abs(x) > 2.4 m or abs(theta) > 0.7 rad (CLS^2);
    actions +-10 N; minimum-time cost c_trans = 0.01.

    gamma is 0.98: Riedmiller 2005 does not state it for this table and the default of
    Riedmiller et al. 2009 is 1 (why 0.98: docs/design-notes.md).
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
        profile=dataclasses.replace(
            PROFILE, pid=REGULATOR_PID, observation_ranges=REGULATOR_RANGES
        ),
    )


SMOOTH_INCREMENT_N = 2.0
"""The largest force increment per cycle of ``cartpole-regulator-smooth`` [N]: full force
reversal (+-10 N) in 10 cycles, 0.2 s."""


@register_task("cartpole-regulator-smooth")
def cartpole_regulator_smooth() -> Task:
    """``cartpole-regulator`` learned through force increments, with a smooth cost.

    The controller changes the held force by at most 2 N per cycle (the integrating input of
    Riedmiller et al. 2009, case study II; the force stays within +-10 N and is part of the
    state), so its input is continuous by construction. The cost adds to the minimum-time
    cost (0.01 outside the goal) the lecture slides' tanh^2 term on x and theta (mu 0.05 m and
    0.052 rad, at most 0.005), which pulls towards the set-point inside the goal where the
    minimum-time cost is flat, and 0.001 per newton of force change (the input's total
    variation, :class:`~loopfit.tasks.costs.AbsoluteInputCost`). Starts, goal, failures and
    episode lengths are the regulator's, so a policy is judged on its test set (the held force
    starts at 0 N); :class:`loopfit.control.held_input.HeldInputController` runs it on the
    regulator itself.
    """
    increments = with_integrating_input(
        cartpole_regulator(),
        [-SMOOTH_INCREMENT_N, 0.0, SMOOTH_INCREMENT_N],
        name="cartpole-regulator-smooth",
    )
    cost = SumCost(
        (
            increments.cost,
            Tanh2Cost(index=(0, 2), mu=(0.05, 0.052), scale=0.005),
            AbsoluteInputCost((0.001,)),
        )
    )
    return dataclasses.replace(
        increments,
        description="cart-pole regulator through force increments of at most 2 N per cycle, "
        "minimum-time + tanh^2 + total-variation cost",
        cost=cost,
        judged_on="cartpole-regulator",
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
    """The cart-pole of Ali, cart-pole dissertation: CartPole-v0's limits and starts, 200 cycles.

    The dissertation (sect. 3, appendix I) learns on Gymnasium's CartPole-v0: failure at
    abs(theta) > 12 deg or abs(x) > 2.4 m, starts with all four variables uniform in
    [-0.05, 0.05], episodes of at most 200 steps, "balanced" meaning 200 steps without failure;
    its agents discount by 0.98. Here on loopfit's cart-pole plant (the same Barto/Sutton/Florian
    equations, RK4 instead of Gymnasium's Euler step), avoidance cost, 200-cycle training and test
    episodes, gamma 0.98.
    ``gym/CartPole-v1`` is Gymnasium's own environment for a step-for-step check.
    """
    return dataclasses.replace(
        cartpole_balance(),
        name="cartpole-balance-200",
        description="Ali's dissertation: CartPole-v0's limits and starts, 200 cycles (avoidance)",
        train_starts=_box(x=0.05, x_dot=0.05, theta=0.05, theta_dot=0.05),
        test_starts=_box(x=0.05, x_dot=0.05, theta=0.05, theta_dot=0.05),
        test_cycles=200,
        gamma=0.98,
    )
