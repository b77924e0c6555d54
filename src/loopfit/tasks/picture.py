"""One picture of a task's plant: :func:`render_frame` draws a state as an RGB image.

The drawing function is the task profile's ``picture`` (:mod:`loopfit.tasks.profile`),
defined beside the task family: it gets a :class:`Frame` (the canvas, the task, the plant to
draw, the state by name and the input) and draws on the frame's
:class:`~loopfit.tasks.canvas.Canvas` with Pillow's ``ImageDraw``: no display and no
matplotlib figure, about a millisecond a frame. A plant wrapped by a transformation
(:class:`~loopfit.tasks.markov.HistoryPlant`, an integrating input) is drawn as its base plant.
Lengths are to scale where the plant's parameters give them; every frame of one task uses the
same view, so animations do not jump. The time [s] and the input (name, value, unit) are
written at the top left when given.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from loopfit.plants.base import Plant
from loopfit.tasks.base import Task
from loopfit.tasks.canvas import MUTED, Canvas
from loopfit.tasks.profile import Picture
from loopfit.tasks.regions import Box

__all__ = ["Frame", "has_picture", "render_frame"]


def _bounds(box: Box | None, index: int) -> tuple[float | None, float | None]:
    """The finite bounds of dimension ``index`` of ``box`` (``None`` where unbounded)."""
    if box is None:
        return None, None
    lo, hi = box.low[index], box.high[index]
    return (lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)


class Frame:
    """What a drawing function gets: the canvas, the task, the plant to draw (a wrapper's
    base plant), the state (read by name) and the first input ``u`` (``None``: not shown)."""

    def __init__(
        self, canvas: Canvas, task: Task, plant: Plant, state: np.ndarray, u: float | None
    ) -> None:
        self.canvas, self.task, self.plant, self.state = canvas, task, plant, state
        self.u = u

    def index(self, name: str) -> int:
        return self.task.plant.state_index(name)

    def value(self, name: str) -> float:
        return float(self.state[self.index(name)])

    def working(self, name: str) -> tuple[float | None, float | None]:
        """The working set's finite bounds of state variable ``name``."""
        return _bounds(self.task.working, self.index(name))

    def goal(self, name: str) -> tuple[float | None, float | None]:
        """The goal set's finite bounds of state variable ``name``."""
        return _bounds(self.task.goal, self.index(name))

    def input_fraction(self) -> float | None:
        """The input as a fraction of the largest magnitude the task's input bounds allow."""
        if self.u is None:
            return None
        bounds = self.task.input_bounds
        assert bounds is not None  # set by Task.__post_init__
        span = max(abs(bounds.low[0]), abs(bounds.high[0]))
        if not np.isfinite(span) or span == 0:
            return None
        return float(np.clip(self.u / span, -1.5, 1.5))


def _drawn_plant(plant: Plant) -> Plant:
    """The innermost base plant of wrappers (``HistoryPlant.base`` and the like)."""
    for _ in range(8):
        base = getattr(plant, "base", None)
        if not isinstance(base, Plant):
            break
        plant = base
    return plant


def has_picture(task: Task) -> bool:
    """True when :func:`render_frame` can draw the task (its profile has a picture)."""
    return task.profile.picture is not None


def require_picture(task: Task) -> Picture:
    """The task's drawing function; a ValueError when its profile has none."""
    if task.profile.picture is None:
        raise ValueError(
            f"task {task.name!r}: plant {task.plant.name!r} has no picture (the task's "
            "profile sets none; TaskProfile.picture)"
        )
    return task.profile.picture


def check_size(size: Sequence[int]) -> tuple[int, int]:
    """(width, height) in pixels, at least (64, 48); a ValueError otherwise."""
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
        The task: its profile's picture draws it, its working set sets the view and its goal
        set is marked.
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
        When the task has no picture, or the state or the size is malformed.
    """
    draw = require_picture(task)
    width, height = check_size(size)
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
    canvas = Canvas((width, height))
    plant = _drawn_plant(task.plant)
    draw(Frame(canvas, task, plant, x, None if u is None else float(u[0])))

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
    canvas.text(width - 8, 6, task.name, MUTED, "ra")
    return canvas.finish()
