"""Pictures and animations of a plant: one drawn frame per state, written as a GIF or an MP4.

:func:`render_frame` draws one state of a task's plant as an RGB image (an (H, W, 3) uint8
array) with Pillow's ``ImageDraw``: no display and no matplotlib figure, about a millisecond a
frame. :func:`animate_trajectory` draws the states of one episode (the rows of
``Trajectories.states[i]``, NaN padding skipped) and writes them as a GIF (Pillow) or an MP4
(``ffmpeg`` on ``PATH``); :func:`animate_rollout` runs a controller first. The Gymnasium
environments of :mod:`loopfit.tasks.gym_env` draw their ``render_mode="rgb_array"`` frames with
:func:`render_frame`.

Plants with a picture (:data:`PLANTS_WITH_PICTURE`; a plant wrapped by
:class:`loopfit.tasks.markov.HistoryPlant` is drawn as its base plant):

* ``cartpole``: the cart on its track, the pole at ``theta`` from upright (positive leans
  towards +x); the working set's track ends (red stops), the goal band of ``x`` (green), the
  working set's angle limits (dashed rays) and the force as an arrow on the cart.
* ``double_cartpole``: the same with both poles (absolute angles from upright).
* ``pole``: Lagoudakis & Parr's pole, which has no cart position: a cart fixed at the centre,
  the pole drawn as the cart-pole's (positive ``theta`` leans the way a positive force pushes).
* ``pendulum``: the rod at ``theta`` from upright, counter-clockwise positive, the upright
  target dashed and the torque as an arc.
* ``mountain_car``: the plant's own hill ``H(p)`` (:func:`loopfit.plants.mountain_car.hill`),
  the car on it, the goal flag at the goal set's lower ``p`` bound, the working set's left wall.
* ``quadrotor``: the altitude ``z = z_err + z_d`` over the ground, with an altitude scale, the
  set-point line and goal band, the working set's altitude limits and a pwm gauge; the
  airframe is drawn enlarged.

Lengths are to scale (pole lengths from the plant parameters, track from the working set),
except the quadrotor's airframe. Every frame of one task uses the same view, so animations do
not jump. The time [s] and the input (name, value, unit) are written at the top left when given.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from collections.abc import Callable, Sequence
from fractions import Fraction
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from loopfit.control.base import Controller
from loopfit.loop import run_episodes
from loopfit.plants.base import Plant
from loopfit.plants.cartpole import CartPole
from loopfit.plants.double_cartpole import DoubleCartPole
from loopfit.plants.mountain_car import MountainCar, hill, hill_slope
from loopfit.plants.pendulum import Pendulum
from loopfit.plants.pole import Pole
from loopfit.plants.quadrotor import Quadrotor
from loopfit.tasks.base import Task
from loopfit.tasks.regions import Box

__all__ = [
    "MAX_DEFAULT_FPS",
    "PLANTS_WITH_PICTURE",
    "VIDEO_SUFFIXES",
    "animate_rollout",
    "animate_trajectory",
    "has_picture",
    "render_frame",
]

MAX_DEFAULT_FPS = 30.0
"""Highest frame rate [1/s] :func:`animate_trajectory` chooses by itself."""
VIDEO_SUFFIXES = (".gif", ".mp4")
"""File suffixes :func:`animate_trajectory` writes."""

Colour = tuple[int, int, int]
Point = tuple[float, float]

_SUPERSAMPLE = 2  # shapes are drawn at twice the size and reduced: smooth edges without AA
_MAX_PX = 1e5  # coordinates are clipped to this many pixels (states far outside the view)

_BACKGROUND: Colour = (255, 255, 255)
_TEXT: Colour = (25, 25, 25)
_MUTED: Colour = (120, 120, 120)
_TRACK: Colour = (95, 95, 95)
_CART: Colour = (66, 96, 160)
_POLE: Colour = (204, 140, 64)
_POLE2: Colour = (168, 84, 52)
_JOINT: Colour = (40, 40, 40)
_WHEEL: Colour = (55, 55, 55)
_GOAL: Colour = (150, 215, 150)
_GOAL_LINE: Colour = (40, 150, 60)
_LIMIT: Colour = (205, 55, 55)
_LIMIT_FAINT: Colour = (235, 160, 160)
_INPUT: Colour = (215, 40, 40)
_GROUND: Colour = (214, 196, 156)
_GROUND_LINE: Colour = (120, 98, 60)
_ROTOR: Colour = (150, 170, 205)


# -- drawing ----------------------------------------------------------------------------------
@lru_cache(maxsize=8)
def _font(size_px: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    return ImageFont.load_default(size=size_px)


class _Canvas:
    """An image drawn in output pixel coordinates (floats), rendered at twice the size."""

    def __init__(self, size: tuple[int, int]) -> None:
        self.width, self.height = size
        self.font_px = max(10, round(self.height / 27))
        self.line_px = self.font_px + 3
        self.text_band = 6 + 2 * self.line_px + 4  # room for the time and input lines
        self.image = Image.new(
            "RGB", (self.width * _SUPERSAMPLE, self.height * _SUPERSAMPLE), _BACKGROUND
        )
        self._draw = ImageDraw.Draw(self.image)
        self._texts: list[tuple[float, float, str, Colour, str]] = []

    @staticmethod
    def _xy(points: Sequence[Point]) -> list[tuple[float, float]]:
        return [
            (
                float(np.clip(x, -_MAX_PX, _MAX_PX)) * _SUPERSAMPLE,
                float(np.clip(y, -_MAX_PX, _MAX_PX)) * _SUPERSAMPLE,
            )
            for x, y in points
        ]

    @staticmethod
    def _w(width: float) -> int:
        return max(1, round(width * _SUPERSAMPLE))

    def line(self, points: Sequence[Point], fill: Colour, width: float = 1.0) -> None:
        self._draw.line(self._xy(points), fill=fill, width=self._w(width), joint="curve")

    def rod(self, p0: Point, p1: Point, fill: Colour, width: float) -> None:
        """A thick line with round ends."""
        self.line([p0, p1], fill, width)
        for p in (p0, p1):
            self.circle(p, width / 2.0, fill)

    def dashed(
        self, p0: Point, p1: Point, fill: Colour, width: float = 1.0, dash: float = 6.0
    ) -> None:
        length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
        if not np.isfinite(length) or length == 0:
            return
        length = min(length, 4 * _MAX_PX)
        n = max(1, int(length // (2 * dash)))
        for k in range(n + 1):
            a, b = 2 * k * dash / length, min(1.0, (2 * k + 1) * dash / length)
            if a >= 1.0:
                break
            self.line([_lerp(p0, p1, a), _lerp(p0, p1, b)], fill, width)

    def polygon(
        self, points: Sequence[Point], fill: Colour | None, outline: Colour | None = None
    ) -> None:
        self._draw.polygon(self._xy(points), fill=fill, outline=outline, width=self._w(1.0))

    def rectangle(
        self,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        fill: Colour | None,
        outline: Colour | None = None,
        width: float = 1.0,
    ) -> None:
        (a, b), (c, d) = self._xy([(x0, y0), (x1, y1)])
        box = (min(a, c), min(b, d), max(a, c), max(b, d))
        self._draw.rectangle(box, fill=fill, outline=outline, width=self._w(width))

    def circle(
        self, centre: Point, radius: float, fill: Colour | None, outline: Colour | None = None
    ) -> None:
        self.ellipse(centre, radius, radius, fill, outline)

    def ellipse(
        self,
        centre: Point,
        rx: float,
        ry: float,
        fill: Colour | None,
        outline: Colour | None = None,
    ) -> None:
        ((x, y),) = self._xy([centre])
        rx, ry = max(rx, 0.5) * _SUPERSAMPLE, max(ry, 0.5) * _SUPERSAMPLE
        self._draw.ellipse(
            (x - rx, y - ry, x + rx, y + ry), fill=fill, outline=outline, width=self._w(1.0)
        )

    def arrow(
        self, points: Sequence[Point], fill: Colour, width: float = 3.0, head: float = 9.0
    ) -> None:
        """A polyline with an arrowhead at its last point."""
        (x0, y0), (x1, y1) = points[-2], points[-1]
        length = math.hypot(x1 - x0, y1 - y0)
        if length == 0:
            return
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        base = (x1 - head * ux, y1 - head * uy)
        self.line([*points[:-1], base], fill, width)
        half = 0.55 * head
        left = (base[0] - half * uy, base[1] + half * ux)
        right = (base[0] + half * uy, base[1] - half * ux)
        self.polygon([(x1, y1), left, right], fill)

    def text(self, x: float, y: float, s: str, fill: Colour = _TEXT, anchor: str = "la") -> None:
        """Text at output pixel (x, y), drawn after the reduction (crisp)."""
        self._texts.append((x, y, s, fill, anchor))

    def finish(self) -> np.ndarray:
        image = self.image.reduce(_SUPERSAMPLE)
        draw = ImageDraw.Draw(image)
        font = _font(self.font_px)
        for x, y, s, fill, anchor in self._texts:
            draw.text((x, y), s, fill=fill, font=font, anchor=anchor)
        return np.asarray(image, dtype=np.uint8).copy()


def _lerp(p0: Point, p1: Point, a: float) -> Point:
    return (p0[0] + a * (p1[0] - p0[0]), p0[1] + a * (p1[1] - p0[1]))


class _View:
    """World metres to output pixels: ``x`` to the right, ``y`` up, one scale for both."""

    def __init__(self, scale_px_m: float, origin_px: Point) -> None:
        self.scale = scale_px_m
        self.ox, self.oy = origin_px

    def __call__(self, x: float, y: float) -> Point:
        return (self.ox + self.scale * x, self.oy - self.scale * y)


def _bounds(box: Box | None, index: int) -> tuple[float | None, float | None]:
    """The finite bounds of dimension ``index`` of ``box`` (``None`` where unbounded)."""
    if box is None:
        return None, None
    lo, hi = box.low[index], box.high[index]
    return (lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)


def _input_fraction(task: Task, u: float | None) -> float | None:
    """The input as a fraction of the largest magnitude the task's input bounds allow."""
    if u is None:
        return None
    bounds = task.input_bounds
    assert bounds is not None  # set by Task.__post_init__
    span = max(abs(bounds.low[0]), abs(bounds.high[0]))
    if not np.isfinite(span) or span == 0:
        return None
    return float(np.clip(u / span, -1.5, 1.5))


# -- the plants -------------------------------------------------------------------------------
class _Frame:
    """What a plant's drawing function gets: the canvas, the task, the state by name, input."""

    def __init__(self, canvas: _Canvas, task: Task, plant: Plant, state: np.ndarray, u: Any):
        self.canvas, self.task, self.plant, self.state = canvas, task, plant, state
        self.u: float | None = u

    def index(self, name: str) -> int:
        return self.task.plant.state_index(name)

    def value(self, name: str) -> float:
        return float(self.state[self.index(name)])

    def working(self, name: str) -> tuple[float | None, float | None]:
        return _bounds(self.task.working, self.index(name))

    def goal(self, name: str) -> tuple[float | None, float | None]:
        return _bounds(self.task.goal, self.index(name))


def _draw_cart_and_poles(
    f: _Frame,
    x: float,
    poles: Sequence[tuple[float, float]],
    *,
    track: tuple[float | None, float | None],
    goal: tuple[float | None, float | None],
    angle_limits: tuple[float | None, float | None],
) -> None:
    """A cart at ``x`` [m] carrying poles (full length [m], angle from upright [rad])."""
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
    view = _View(scale, (c.width / 2 - scale * (lo + hi) / 2, top + free / 2 + up * scale))

    # track, goal band, track ends
    rail = view(0.0, rail_y)[1]
    c.line([(0, rail), (c.width, rail)], _TRACK, 3)
    if goal != (None, None):
        g0 = view(goal[0] if goal[0] is not None else lo - margin, 0)[0]
        g1 = view(goal[1] if goal[1] is not None else hi + margin, 0)[0]
        c.rectangle(g0, rail - 3, g1, rail + 4, _GOAL)
    for end in track:
        if end is not None:
            px = view(end, 0)[0]
            c.line([(px, rail + 4), (px, view(0, rail_y + 0.7 * cart_h)[1])], _LIMIT, 3)
    c.line([(view(0, 0)[0], rail + 3), (view(0, 0)[0], rail + 8)], _TRACK, 1)  # x = 0

    # the working set's angle limits of the lowest pole, as rays from the hinge
    hinge = view(x, 0.0)
    for b in angle_limits:
        if b is not None and abs(b) < math.pi / 2 - 1e-9:
            ray = 1.05 * poles[0][0]
            c.dashed(hinge, view(x + ray * math.sin(b), ray * math.cos(b)), _LIMIT_FAINT, 1.5)

    # cart, wheels, poles
    c.rectangle(*view(x - cart_w / 2, 0.0), *view(x + cart_w / 2, -cart_h), _CART)
    for side in (-0.3, 0.3):
        c.circle(view(x + side * cart_w, -cart_h - wheel_r), wheel_r * scale, _WHEEL)
    width = float(np.clip(0.07 * total * scale, 4.0, 12.0))
    px, py = x, 0.0
    for k, (length, theta) in enumerate(poles):
        ex, ey = px + length * math.sin(theta), py + length * math.cos(theta)
        c.rod(view(px, py), view(ex, ey), _POLE if k % 2 == 0 else _POLE2, width)
        c.circle(view(px, py), 0.35 * width, _JOINT)
        px, py = ex, ey

    # the input: an arrow from the cart's side, pointing the way it pushes
    frac = _input_fraction(f.task, f.u)
    if frac is not None and abs(frac) > 1e-9:
        sign = math.copysign(1.0, frac)
        start = view(x + sign * cart_w / 2, -cart_h / 2)
        end = (start[0] + sign * max(10.0, abs(frac) * cart_w * scale), start[1])
        c.arrow([start, end], _INPUT, 3.0, 8.0)


def _draw_cartpole(f: _Frame) -> None:
    params = f.plant.params
    _draw_cart_and_poles(
        f,
        f.value("x"),
        [(2.0 * params.half_length_m, f.value("theta"))],
        track=f.working("x"),
        goal=f.goal("x"),
        angle_limits=f.working("theta"),
    )


def _draw_double_cartpole(f: _Frame) -> None:
    params = f.plant.params
    _draw_cart_and_poles(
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


def _draw_pole(f: _Frame) -> None:
    # LP03's length_m is hinge to centre of mass: the rod is twice as long
    _draw_cart_and_poles(
        f,
        0.0,
        [(2.0 * f.plant.params.length_m, f.value("theta"))],
        track=(None, None),
        goal=(None, None),
        angle_limits=f.working("theta"),
    )


def _draw_pendulum(f: _Frame) -> None:
    c = f.canvas
    length = f.plant.params.length_m
    theta = f.value("theta")
    top, bottom = c.text_band, c.height - 6
    scale = min(c.width, bottom - top) / (2 * 1.12 * length)
    view = _View(scale, (c.width / 2, (top + bottom) / 2))
    pivot = view(0, 0)
    c.dashed(pivot, view(0, 1.06 * length), _GOAL_LINE, 1.5)  # the target: upright
    frac = _input_fraction(f.task, f.u)
    if frac is not None and abs(frac) > 1e-9:
        r = 0.3 * length
        phis = np.pi / 2 + np.linspace(0.0, frac * np.radians(240.0), 40)  # ccw positive
        points = [view(r * math.cos(p), r * math.sin(p)) for p in phis]
        c.arrow(points, _INPUT, 3.0, 9.0)
    width = float(np.clip(0.08 * length * scale, 4.0, 14.0))
    tip = view(-length * math.sin(theta), length * math.cos(theta))
    c.rod(pivot, tip, _POLE, width)
    c.circle(pivot, 0.35 * width, _JOINT)


def _draw_mountain_car(f: _Frame) -> None:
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
    view = _View(
        scale, (c.width / 2 - scale * (p_lo + p_hi) / 2, bottom - free_y / 2 + y_lo * scale)
    )

    curve = [view(a, b) for a, b in zip(ps, ys, strict=True)]
    c.polygon([*curve, (curve[-1][0], c.height + 2), (curve[0][0], c.height + 2)], _GROUND)
    c.line(curve, _GROUND_LINE, 2)
    if p_goal is not None:  # the goal set along the track, and its flag
        goal_part = [pt for pt, a in zip(curve, ps, strict=True) if a >= p_goal]
        if len(goal_part) >= 2:
            c.line(goal_part, _GOAL_LINE, 4)
        base = view(p_goal, float(hill(p_goal)))
        mast = view(p_goal, float(hill(p_goal)) + flag_h)
        c.line([base, mast], _JOINT, 2)
        tip = (mast[0] + 0.08 * scale, mast[1] + 0.025 * scale)
        c.polygon([mast, tip, (mast[0], mast[1] + 0.05 * scale)], _GOAL_LINE)
    if wall is not None:  # leaving the working set on the left is a failure
        h = float(hill(wall))
        c.line([view(wall, h - 0.02), view(wall, h + 0.2)], _LIMIT, 4)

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
        _CART,
    )
    for s in (-0.3 * size, 0.3 * size):
        c.circle(at(s, wheel_r), wheel_r * scale, _WHEEL)
    frac = _input_fraction(f.task, f.u)
    if frac is not None and abs(frac) > 1e-9:
        sign = math.copysign(1.0, frac)
        d = t if f.plant.params.force_along_track else (1.0, 0.0)  # horizontal (Ernst 2005)
        start = at(sign * size / 2, wheel_r + body_h / 2)
        length = max(10.0, abs(frac) * 0.9 * size * scale)
        end = (start[0] + sign * d[0] * length, start[1] - sign * d[1] * length)
        c.arrow([start, end], _INPUT, 3.0, 8.0)


def _draw_quadrotor(f: _Frame) -> None:
    c = f.canvas
    z_d = f.value("z_d")
    z = f.value("z_err") + z_d
    w_lo, w_hi = f.working("z_err")
    g_lo, g_hi = f.goal("z_err")
    z_top = z_d + (w_hi if w_hi is not None else 2.0) + 0.6
    z_bot = min(0.0, z_d + (w_lo if w_lo is not None else -2.0)) - 0.3
    top, bottom = c.text_band, c.height - 4
    scale = (bottom - top) / (z_top - z_bot)
    axis_x = 34.0
    view = _View(scale, ((axis_x + c.width) / 2, bottom + z_bot * scale))

    ground = view(0, 0)[1]
    c.rectangle(0, ground, c.width, c.height + 2, _GROUND)
    c.line([(0, ground), (c.width, ground)], _GROUND_LINE, 2)
    left, right = axis_x + 6, c.width - 30
    if g_lo is not None or g_hi is not None:
        b0 = view(0, z_d + (g_lo if g_lo is not None else -0.05))[1]
        b1 = view(0, z_d + (g_hi if g_hi is not None else 0.05))[1]
        c.rectangle(left, min(b0, b1 - 2), right, max(b1, b0 + 2), _GOAL)
    c.dashed((left, view(0, z_d)[1]), (right, view(0, z_d)[1]), _GOAL_LINE, 1.5)
    label_y = min(view(0, z_d)[1], view(0, z_d + (g_hi if g_hi is not None else 0.0))[1]) - 4
    c.text(right - 2, label_y, f"z_d = {z_d:g} m", _GOAL_LINE, "rb")
    for b in (w_lo, w_hi):
        if b is not None:
            y = view(0, z_d + b)[1]
            c.dashed((left, y), (right, y), _LIMIT, 1.5)

    # altitude scale [m]
    c.line([(axis_x, view(0, z_bot)[1]), (axis_x, view(0, z_top)[1])], _MUTED, 1)
    step = 1.0 if z_top - z_bot <= 12 else float(10 ** math.floor(math.log10(z_top - z_bot)))
    for k in range(math.ceil(z_bot / step), math.floor(z_top / step) + 1):
        y = view(0, k * step)[1]
        c.line([(axis_x - 4, y), (axis_x, y)], _MUTED, 1)
        c.text(axis_x - 6, y, f"{k * step:g} m", _MUTED, "rm")

    # the airframe, enlarged: arms, body, rotor discs
    cx, cy = view(0, z)
    arm = float(np.clip(3.0 * f.plant.params.arm_length_m * scale, 30.0, 0.18 * c.width))
    c.line([(cx - arm, cy), (cx + arm, cy)], _JOINT, 4)
    for side in (-1.0, 1.0):
        mast = (cx + side * arm, cy - 0.16 * arm)
        c.line([(cx + side * arm, cy), mast], _JOINT, 3)
        c.ellipse(mast, 0.42 * arm, 0.07 * arm, _ROTOR, _JOINT)
    c.rectangle(cx - 0.28 * arm, cy - 0.12 * arm, cx + 0.28 * arm, cy + 0.16 * arm, _CART)
    c.text(cx + arm + 0.45 * arm, cy, f"z = {z:.2f} m", _TEXT, "lm")

    # the pwm as a gauge at the right edge
    bounds = f.task.input_bounds
    assert bounds is not None
    g_top, g_bot = top + 4, bottom - 8
    gx0, gx1 = c.width - 20, c.width - 10
    c.rectangle(gx0, g_top, gx1, g_bot, None, _MUTED)
    if f.u is not None and bounds.high[0] > bounds.low[0]:
        frac = float(np.clip((f.u - bounds.low[0]) / (bounds.high[0] - bounds.low[0]), 0, 1))
        c.rectangle(gx0, g_bot - frac * (g_bot - g_top), gx1, g_bot, _INPUT)


_PICTURES: tuple[tuple[type[Plant], Callable[[_Frame], None]], ...] = (
    (CartPole, _draw_cartpole),
    (DoubleCartPole, _draw_double_cartpole),
    (Pole, _draw_pole),
    (Pendulum, _draw_pendulum),
    (MountainCar, _draw_mountain_car),
    (Quadrotor, _draw_quadrotor),
)
PLANTS_WITH_PICTURE: tuple[str, ...] = tuple(sorted(cls.name for cls, _ in _PICTURES))
"""Names (``Plant.name``) of the plants :func:`render_frame` can draw."""


def _picture(plant: Plant) -> tuple[Plant, Callable[[_Frame], None]] | None:
    """The plant to draw (a wrapper's base plant) and its drawing function, or ``None``."""
    seen = 0
    while plant is not None and seen < 8:
        for cls, draw in _PICTURES:
            if isinstance(plant, cls):
                return plant, draw
        base = getattr(plant, "base", None)  # HistoryPlant and other wrappers
        plant = base if isinstance(base, Plant) else None
        seen += 1
    return None


def has_picture(task: Task) -> bool:
    """True when :func:`render_frame` can draw the task's plant (:data:`PLANTS_WITH_PICTURE`)."""
    return _picture(task.plant) is not None


def _require_picture(task: Task) -> tuple[Plant, Callable[[_Frame], None]]:
    found = _picture(task.plant)
    if found is None:
        raise ValueError(
            f"task {task.name!r}: plant {task.plant.name!r} has no picture; plants with one: "
            f"{', '.join(PLANTS_WITH_PICTURE)}"
        )
    return found


def _check_size(size: Sequence[int]) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in size)
        ok = (width, height) == tuple(size) and width >= 64 and height >= 48
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"size must be (width, height) in pixels, at least (64, 48), got {size!r}")
    return width, height


def render_frame(
    task: Task,
    state: np.ndarray,
    action: np.ndarray | None = None,
    time_s: float | None = None,
    size: tuple[int, int] = (480, 320),
) -> np.ndarray:
    """A picture of the task's plant in ``state``, as an RGB image of shape (H, W, 3), uint8.

    Parameters
    ----------
    task
        The task: its plant picks the drawing (module doc), its working set sets the view and
        its goal set is marked.
    state
        One plant state, shape (n,) in the plant's units (``task.plant.state_names``).
    action
        The plant input applied in this state, shape (m,) (or a number for one input), shown as
        text and drawn (an arrow, an arc, a gauge); ``None`` or NaN: not shown.
    time_s
        Time [s] written at the top left; ``None``: not shown.
    size
        (width, height) of the image in pixels.

    Raises
    ------
    ValueError
        When the plant has no picture (the message lists those that have one), or the state
        or the size is malformed.
    """
    plant, draw = _require_picture(task)
    width, height = _check_size(size)
    n, m = task.plant.state_dim, task.plant.input_dim
    x = np.asarray(state, dtype=np.float64)
    if x.shape != (n,):
        raise ValueError(
            f"{task.name}: state must have shape ({n},) ({', '.join(task.plant.state_names)}), "
            f"got {x.shape}"
        )
    if not np.isfinite(x).all():
        raise ValueError(f"{task.name}: state must be finite to be drawn, got {x}")
    u: np.ndarray | None = None
    if action is not None:
        u = np.asarray(action, dtype=np.float64).reshape(-1)
        if u.shape != (m,):
            raise ValueError(f"{task.name}: action must have shape ({m},), got {np.shape(action)}")
        if not np.isfinite(u).all():
            u = None
    canvas = _Canvas((width, height))
    draw(_Frame(canvas, task, plant, x, None if u is None else float(u[0])))

    lines = []
    if time_s is not None:
        lines.append(f"t = {float(time_s):.2f} s")
    if u is not None:
        parts = []
        for var, value in zip(task.plant.input_variables, u, strict=True):
            unit = "" if var.unit in ("", "1") else f" {var.unit}"
            parts.append(f"{var.name} = {value:.4g}{unit}")
        lines.append(", ".join(parts))
    for k, line in enumerate(lines):
        canvas.text(8, 6 + k * canvas.line_px, line)
    canvas.text(width - 8, 6, task.name, _MUTED, "ra")
    return canvas.finish()


# -- animations -------------------------------------------------------------------------------
def _check_out(out: str | Path) -> tuple[Path, str]:
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(
            f"cannot write an animation to {str(path)!r}: unknown suffix {path.suffix!r}; "
            f"valid: {', '.join(VIDEO_SUFFIXES)}"
        )
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise RuntimeError(
            f"writing {str(path)!r} needs ffmpeg on PATH, which was not found; install ffmpeg "
            "(e.g. apt-get install ffmpeg, conda install ffmpeg) or write a .gif instead"
        )
    return path, suffix


def _frame_rows(valid: np.ndarray, stride: int, max_frames: int) -> np.ndarray:
    """Every ``stride``-th valid row, the last valid row always included, at most max_frames."""
    rows = valid[::stride].copy()
    if rows[-1] != valid[-1]:
        rows = np.append(rows, valid[-1]) if len(rows) < max_frames else rows
        rows[-1] = valid[-1]
    return rows


def animate_trajectory(
    task: Task,
    states: np.ndarray,
    out: str | Path,
    actions: np.ndarray | None = None,
    dt_s: float | None = None,
    fps: float | None = None,
    max_frames: int = 300,
    size: tuple[int, int] = (480, 320),
) -> Path:
    """Write the states of one episode as an animation, one :func:`render_frame` per frame.

    Parameters
    ----------
    task
        The task whose plant is drawn (it must have a picture, :func:`has_picture`).
    states
        States s_0 .. s_T, shape (T+1, n), e.g. ``Trajectories.states[i]``. Rows with NaN (or
        other non-finite values: the padding after an episode ended) are skipped.
    out
        Output file: ``.gif`` (written by Pillow, looping) or ``.mp4`` (H.264 through
        ``ffmpeg``, which must be on ``PATH``). Missing parent folders are created.
    actions
        Inputs a_0 .. a_{T-1}, shape (T, m) (or (T,) for one input), shown on the frames.
    dt_s
        Time between rows [s]; default the plant's control period ``task.plant.dt_s``.
    fps
        Frames per second of the file. Default: real time where it can be, at most
        :data:`MAX_DEFAULT_FPS`: rows are skipped so that 1 / (dt_s * stride) <= 30 (a 50 Hz
        cart-pole plays every 2nd row at 25 fps), and the frame rate is 1 / (dt_s * stride).
    max_frames
        At most this many frames: the rows are subsampled evenly (every ``stride``-th valid
        row, stride = ceil(valid rows / max_frames)); the last valid row is always shown.
    size
        (width, height) of the frames in pixels.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    ValueError
        Unknown suffix (valid ones listed), plant without a picture, shapes that do not match
        the plant, no finite row, non-positive ``dt_s``, ``fps`` or ``max_frames``.
    RuntimeError
        ``.mp4`` without ``ffmpeg`` on ``PATH``, or ``ffmpeg`` failing.
    """
    path, suffix = _check_out(out)
    _require_picture(task)
    n, m = task.plant.state_dim, task.plant.input_dim
    x = np.asarray(states, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != n or len(x) < 1:
        raise ValueError(
            f"{task.name}: states must have shape (T+1, {n}) "
            f"({', '.join(task.plant.state_names)}), got {x.shape}"
        )
    u = None
    if actions is not None:
        u = np.asarray(actions, dtype=np.float64)
        if u.ndim == 1 and m == 1:
            u = u[:, None]
        if u.shape != (len(x) - 1, m):
            raise ValueError(
                f"{task.name}: actions must have shape (T, {m}) = ({len(x) - 1}, {m}) for "
                f"{len(x)} states, got {np.shape(actions)}"
            )
    dt = task.plant.dt_s if dt_s is None else float(dt_s)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
    if fps is not None and not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number of frames per second, got {fps!r}")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 1:
        raise ValueError(f"max_frames must be an integer >= 1, got {max_frames!r}")
    size = _check_size(size)
    valid = np.flatnonzero(np.isfinite(x).all(axis=1))
    if len(valid) == 0:
        raise ValueError(f"{task.name}: no state row is finite; nothing to animate")

    stride = math.ceil(len(valid) / max_frames)
    if fps is None:
        stride = max(stride, math.ceil(1.0 / (dt * MAX_DEFAULT_FPS) - 1e-9))
        fps = min(MAX_DEFAULT_FPS, 1.0 / (dt * stride))
    rows = _frame_rows(valid, stride, max_frames)

    def frames() -> Any:
        for i in rows:
            a = u[i] if u is not None and i < len(u) else None
            yield render_frame(task, x[i], a, time_s=i * dt, size=size)

    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        _write_gif(path, frames(), float(fps))
    else:
        _write_mp4(path, frames(), float(fps), size)
    return path


def _write_gif(path: Path, frames: Any, fps: float) -> None:
    # each frame is reduced to its own 256-colour palette at once (a quarter of RGB's memory)
    images = [
        Image.fromarray(frame, "RGB").convert("P", palette=Image.Palette.ADAPTIVE, colors=256)
        for frame in frames
    ]
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=max(10, round(1000.0 / fps)),
        loop=0,
    )


def _write_mp4(path: Path, frames: Any, fps: float, size: tuple[int, int]) -> None:
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:  # checked before the frames were drawn; PATH may have changed since
        raise RuntimeError("ffmpeg is no longer on PATH; install it or write a .gif instead")
    rate = Fraction(fps).limit_denominator(1001)
    command = [
        ffmpeg, "-y", "-loglevel", "error",
        "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{size[0]}x{size[1]}", "-r", str(rate),
        "-i", "-",
        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",  # yuv420p needs even sizes
        "-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart",
        str(path),
    ]  # fmt: skip
    with subprocess.Popen(
        command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdin is not None and proc.stderr is not None
        try:
            for frame in frames:
                proc.stdin.write(np.ascontiguousarray(frame).tobytes())
        except BrokenPipeError:
            pass  # ffmpeg stopped early; its message follows
        finally:
            proc.stdin.close()
        error = proc.stderr.read().decode(errors="replace")
        code = proc.wait()
    if code != 0:
        raise RuntimeError(
            f"ffmpeg failed (exit status {code}) writing {str(path)!r}: {error.strip()[-800:]}"
        )


def animate_rollout(
    task: Task,
    controller: Controller,
    start: np.ndarray,
    cycles: int,
    out: str | Path,
    *,
    rng: np.random.Generator | None = None,
    **kwargs: Any,
) -> Path:
    """Run ``controller`` on ``task`` from ``start`` for at most ``cycles`` cycles and animate it.

    ``start`` is one plant state, shape (n,); the episode is run by
    :func:`loopfit.loop.run_episodes` (it ends early on failure or, under TG, at the goal;
    ``rng`` feeds the task's noise, ``None`` seeds it from the task). ``kwargs`` go to
    :func:`animate_trajectory` (``fps``, ``max_frames``, ``size``). Returns ``out``.
    """
    _check_out(out)  # fail before the rollout, not after it
    _require_picture(task)
    n = task.plant.state_dim
    x0 = np.asarray(start, dtype=np.float64)
    if x0.shape != (n,):
        raise ValueError(
            f"{task.name}: start must be one state of shape ({n},) "
            f"({', '.join(task.plant.state_names)}), got {x0.shape}"
        )
    rollout = run_episodes(
        task,
        controller,
        x0[None],
        cycles,
        record_transitions=False,
        record_trajectories=True,
        rng=rng,
    )
    trajectories = rollout.trajectories
    assert trajectories is not None  # record_trajectories=True
    return animate_trajectory(
        task,
        trajectories.states[0],
        out,
        actions=trajectories.actions[0],
        dt_s=trajectories.dt_s,
        **kwargs,
    )
