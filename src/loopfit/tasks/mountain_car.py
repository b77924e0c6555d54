"""Mountain car tasks: the NFQ 2005 minimum-time task to the top of the hill."""

from __future__ import annotations

import math

import numpy as np

from loopfit.plants.mountain_car import MountainCar, hill, hill_slope
from loopfit.tasks.base import Task
from loopfit.tasks.canvas import (
    CART,
    GOAL_LINE,
    GROUND,
    GROUND_LINE,
    INPUT,
    JOINT,
    LIMIT,
    WHEEL,
    Point,
    View,
)
from loopfit.tasks.costs import MinimumTimeCost
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

FORCE_N = 4.0
"""Magnitude of the two actions (Ernst 2005 appendix C.2; NFQ 2005)."""
P_MIN_M = -1.0
"""Failure below this position (Ernst 2005; CLS^2 ``pos_min``)."""
V_MAX_M_S = 3.0
"""Failure above this speed (Ernst 2005 appendix C.2)."""
P_GOAL_M = 0.7
"""Goal: p >= 0.7 m (Riedmiller 2005; CLS^2 MountainCar)."""
_NAMES = ("p", "v")


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


# -- picture -------------------------------------------------------------------------------
def draw_mountain_car(f: Frame) -> None:
    """The plant's own hill H(p) with the car on it, the goal flag at the goal set's lower
    ``p`` bound and the working set's left wall."""
    c = f.canvas
    p = f.value("p")
    wall, _ = f.working("p")
    p_goal, _ = f.goal("p")
    p_lo = (wall if wall is not None else -1.2) - 0.12
    p_hi = (p_goal if p_goal is not None else 0.6) + 0.25
    ps = np.linspace(p_lo, p_hi, 240)
    ys = hill(ps)
    flag_h = 0.16
    y_lo, y_hi = float(ys.min()) - 0.08, float(ys.max()) + flag_h + 0.06
    top, bottom = c.text_band, c.height - 4
    scale = min(0.96 * c.width / (p_hi - p_lo), (bottom - top) / (y_hi - y_lo))
    free_y = (bottom - top) - (y_hi - y_lo) * scale
    view = View(
        scale, (c.width / 2 - scale * (p_lo + p_hi) / 2, bottom - free_y / 2 + y_lo * scale)
    )

    curve = [view(a, b) for a, b in zip(ps, ys, strict=True)]
    c.polygon([*curve, (curve[-1][0], c.height + 2), (curve[0][0], c.height + 2)], GROUND)
    c.line(curve, GROUND_LINE, 2)
    if p_goal is not None:  # the goal set along the track, and its flag
        goal_part = [pt for pt, a in zip(curve, ps, strict=True) if a >= p_goal]
        if len(goal_part) >= 2:
            c.line(goal_part, GOAL_LINE, 4)
        base = view(p_goal, float(hill(p_goal)))
        mast = view(p_goal, float(hill(p_goal)) + flag_h)
        c.line([base, mast], JOINT, 2)
        tip = (mast[0] + 0.08 * scale, mast[1] + 0.025 * scale)
        c.polygon([mast, tip, (mast[0], mast[1] + 0.05 * scale)], GOAL_LINE)
    if wall is not None:  # leaving the working set on the left is a failure
        h = float(hill(wall))
        c.line([view(wall, h - 0.02), view(wall, h + 0.2)], LIMIT, 4)

    # the car: a body on two wheels, tilted with the track
    size = 0.055 * (p_hi - p_lo)
    a = math.atan(float(hill_slope(p)))
    t = (math.cos(a), math.sin(a))
    n = (-math.sin(a), math.cos(a))
    wheel_r, body_h = 0.2 * size, 0.45 * size
    base = (p, float(hill(p)))

    def at(s: float, h: float) -> Point:
        return view(base[0] + s * t[0] + h * n[0], base[1] + s * t[1] + h * n[1])

    roof = wheel_r + body_h
    c.polygon(
        [at(-size / 2, wheel_r), at(size / 2, wheel_r), at(size / 2, roof), at(-size / 2, roof)],
        CART,
    )
    for s in (-0.3 * size, 0.3 * size):
        c.circle(at(s, wheel_r), wheel_r * scale, WHEEL)
    frac = f.input_fraction()
    if frac is not None and abs(frac) > 1e-9:
        sign = math.copysign(1.0, frac)
        d = t if f.plant.params.force_along_track else (1.0, 0.0)  # horizontal (Ernst 2005)
        start = at(sign * size / 2, wheel_r + body_h / 2)
        length = max(10.0, abs(frac) * 0.9 * size * scale)
        end = (start[0] + sign * d[0] * length, start[1] - sign * d[1] * length)
        c.arrow([start, end], INPUT, 3.0, 8.0)


PROFILE = TaskProfile(picture=draw_mountain_car)


def _mountaincar(name: str, description: str, speed_limit: bool) -> Task:
    v_max = V_MAX_M_S if speed_limit else np.inf
    return Task(
        name=name,
        description=description,
        plant=MountainCar(),
        actions=np.array([[-FORCE_N], [FORCE_N]]),
        train_starts=_box(p=(P_MIN_M, P_GOAL_M), v=0.0),
        test_starts=_box(p=(P_MIN_M, P_GOAL_M), v=0.0),
        working=_box(p=(P_MIN_M, np.inf), v=v_max),
        goal=_box(p=(P_GOAL_M, np.inf), v=v_max),
        terminate_at_goal=True,
        train_cycles=50,
        test_cycles=300,
        cost=MinimumTimeCost(0.01),
        gamma=1.0,
        profile=PROFILE,
    )


@register_task("mountaincar")
def mountaincar() -> Task:
    """Drive the car up to p >= 0.7 m in minimum time (TG); failure p < -1 m.

    Riedmiller 2005, Table 2: training and test starts p in (-1, 0.7) m,
    v = 0; training episodes of at most 50 cycles; 1000 test starts; minimum-time cost
    c_trans = 0.01 (0 in the goal), terminal at the goal with path cost 0; hint-to-goal states
    at the goal's edge (p, v) = (0.7, 0). Actions -4, +4 N.

    Failure at p < -1 m follows CLS^2 (``pos_min``) and Ernst 2005 (appendix C.2); no speed
    limit (Ernst 2005's abs(v) > 3 m/s is ``mountaincar-speed-limit``). No upper bound on p: the
    goal ends an episode before the car could pass it. Test episodes: 300 cycles (15 s);
    Riedmiller 2005 does not state their length (docs/design-notes.md).
    """
    return _mountaincar(
        "mountaincar",
        "NFQ 2005 mountain car: reach p >= 0.7 m in minimum time (TG), p >= -1 m",
        speed_limit=False,
    )


@register_task("mountaincar-speed-limit")
def mountaincar_speed_limit() -> Task:
    """The mountain car with Ernst et al.'s (2005) speed limit: abs(v) > 3 m/s is a failure.

    As ``mountaincar`` otherwise; the goal is p >= 0.7 m with abs(v) <= 3 m/s, so goal and
    failure never overlap (how tight the limit is: docs/design-notes.md).
    """
    return _mountaincar(
        "mountaincar-speed-limit",
        "mountain car with Ernst 2005's speed limit: abs(v) > 3 m/s fails as well",
        speed_limit=True,
    )
