"""Mass-spring-damper task: bring the block to rest at x = 0 (docs/adding-a-plant.md)."""

from __future__ import annotations

import numpy as np

from loopfit.plants.mass_spring import MassSpringDamper
from loopfit.tasks.base import Task
from loopfit.tasks.canvas import CART, GOAL, INPUT, JOINT, LIMIT, TRACK, View
from loopfit.tasks.costs import MinimumTimeCost
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import LQRWeights, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

FORCE_N = 2.0
_NAMES = ("x", "x_dot")


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


def draw_mass_spring(f: Frame) -> None:
    """The wall, the spring as a zig-zag, the block at ``x``, the goal band and the force."""
    c = f.canvas
    lo, hi = f.working("x")
    lo, hi = (-1.0 if lo is None else lo), (1.0 if hi is None else hi)
    wall, block = lo - 0.6, 0.25  # world x of the wall, block width [m]
    scale = c.width / (hi - wall + 2 * block)
    floor = c.text_band + 0.65 * (c.height - c.text_band)
    view = View(scale, (c.width / 2 - scale * (wall + hi + block) / 2, floor))
    g0, g1 = f.goal("x")
    if g0 is not None and g1 is not None:
        c.rectangle(*view(g0, 0.0), *view(g1, -0.05), GOAL)
    c.line([view(wall, 0.0), view(hi + block, 0.0)], TRACK, 3)
    c.line([view(wall, 0.0), view(wall, 2 * block)], JOINT, 4)
    for end in (lo, hi):
        c.line([view(end, 0.0), view(end, 0.4 * block)], LIMIT, 3)
    x = f.value("x")
    # the spring: twelve teeth from the wall to the block, straight at both ends
    turns = np.linspace(wall, x - block / 2, 14)
    offsets = [0.0, *(0.08 * (-1) ** k for k in range(12)), 0.0]
    c.line([view(p, block / 2 + d) for p, d in zip(turns, offsets, strict=True)], JOINT, 2)
    c.rectangle(*view(x - block / 2, block), *view(x + block / 2, 0.0), CART)
    frac = f.input_fraction()
    if frac is not None and abs(frac) > 1e-9:
        start = view(x + np.sign(frac) * block / 2, block / 2)
        c.arrow([start, (start[0] + frac * block * scale, start[1])], INPUT, 3.0, 8.0)


PROFILE = TaskProfile(
    # LQR on the (already linear) plant; heavier weights on x than on x_dot bring the block in
    # fast, R = 0.1 keeps the force within the +-2 N action span from the start set
    designed=("lqr",),
    lqr=LQRWeights(np.diag([10.0, 1.0]), np.array([[0.1]])),
    picture=draw_mass_spring,
)
"""Designed controller and picture of the mass-spring-damper task."""


@register_task("mass-spring-regulator")
def mass_spring_regulator() -> Task:
    """Bring the block to rest at x = 0 +- 0.02 m and keep it there (NoTG, minimum time).

    Starts: x in [-0.5, 0.5] m at rest; actions -2, 0, +2 N (at x = 0.5 m the spring pulls
    with 2 N); failure when the block leaves abs(x) <= 1.5 m; goal abs(x) <= 0.02 m with
    abs(x_dot) <= 0.05 m/s; 100-cycle (5 s) training and 200-cycle (10 s) test episodes;
    cost 0.01 per cycle outside the goal; gamma 0.98.
    """
    starts = _box(x=0.5, x_dot=0.0)
    return Task(
        name="mass-spring-regulator",
        description="bring a mass-spring-damper's block to rest at x = 0 (NoTG)",
        plant=MassSpringDamper(),
        actions=np.array([[-FORCE_N], [0.0], [FORCE_N]]),
        train_starts=starts,
        test_starts=starts,
        working=_box(x=1.5),
        goal=_box(x=0.02, x_dot=0.05),
        terminate_at_goal=False,
        train_cycles=100,
        test_cycles=200,
        cost=MinimumTimeCost(0.01),
        gamma=0.98,
        n_test_starts=200,
        profile=PROFILE,
    )
