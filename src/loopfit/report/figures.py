"""Saving figures as PNG and SVG without pyplot, and the helpers every plot shares.

Figures are :class:`matplotlib.figure.Figure` objects drawn by the Agg canvas: no backend is
selected, no display is needed and a caller's own pyplot (a notebook's inline backend) is
left alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from loopfit.tasks.base import Task
from loopfit.tasks.regions import Box

#: resolution of the PNG files (the SVG files are vector graphics)
PNG_DPI = 150


# -- saving -----------------------------------------------------------------------------------
def figure_paths(out: str | Path) -> tuple[Path, Path]:
    """The (PNG, SVG) paths for ``out``: a path stem, or a path ending in .png (or .svg)."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix in (".png", ".svg"):
        return out.with_suffix(".png"), out.with_suffix(".svg")
    return out.with_name(out.name + ".png"), out.with_name(out.name + ".svg")


def save_figure(fig: Figure, out: str | Path) -> Path:
    """Write ``fig`` as ``<stem>.png`` and ``<stem>.svg``, close it and return the PNG path.

    ``out`` is a path stem or a ``.png`` path (see :func:`figure_paths`); missing folders are
    created; a figure made by pyplot is closed there. The files carry no creation date, so
    the same figure gives the same SVG.
    """
    png, svg = figure_paths(out)
    png.parent.mkdir(parents=True, exist_ok=True)
    try:
        with matplotlib.rc_context({"svg.hashsalt": "loopfit"}):
            fig.savefig(png, dpi=PNG_DPI)
            fig.savefig(svg, metadata={"Date": None})
    finally:
        if fig.canvas.manager is not None:  # made by pyplot: release it there
            import matplotlib.pyplot as plt

            plt.close(fig)
    return png


def _subplots(*args: Any, figsize: tuple[float, float], **kwargs: Any) -> tuple[Figure, Any]:
    """``pyplot.subplots`` without pyplot: a :class:`Figure` drawn by the Agg canvas.

    No backend is selected and no display is needed, and nothing changes for a caller's own
    pyplot (a notebook keeps its inline backend); the figure is freed with its last reference.
    """
    layout = kwargs.pop("layout", None)
    fig = Figure(figsize=figsize, layout=layout)
    return fig, fig.subplots(*args, **kwargs)


# -- shared helpers ---------------------------------------------------------------------------
def _state_index(task: Task, name: str, what: str = "state variable") -> int:
    names = list(task.plant.state_names)
    if name not in names:
        raise ValueError(f"task {task.name!r} has no {what} {name!r}; valid: {', '.join(names)}")
    return names.index(name)


def _axis_label(task: Task, i: int) -> str:
    v = task.plant.state_variables[i]
    return f"{v.name} [{v.unit}]" if v.unit else v.name


def _input_label(task: Task, j: int) -> str:
    v = task.plant.input_variables[j]
    return f"{v.name} [{v.unit}]" if v.unit else v.name


def _controller_label(controller: Any) -> str:
    """A short name of a controller (or learner) for titles."""
    known = {
        "GreedyQController": "NFQ greedy policy",
        "TabularPolicy": "tabular greedy policy",
        "RBFQController": "RBF-Q greedy policy",
        "PolicyController": "actor policy",
        "LookAheadController": "look-ahead policy",
        "LinearStateFeedback": "linear state feedback",
    }
    kind = type(controller).__name__
    if kind in known:
        return known[kind]
    name = getattr(controller, "name", None)
    if isinstance(name, str) and name:
        return f"{name.upper()} ({'learner' if hasattr(controller, 'iterate') else kind})"
    return kind


def _box_outline(
    ax: Axes,
    box: Box | None,
    ix: int,
    iy: int,
    xlim: tuple[float, float],
    ylim: tuple[float, float],
    **style: Any,
) -> Rectangle | None:
    """Outline the projection of ``box`` onto dimensions (ix, iy); unbounded sides run past
    the view. Nothing is drawn for a box unbounded in both dimensions."""
    if box is None:
        return None
    lo = np.array([box.low[ix], box.low[iy]], dtype=float)
    hi = np.array([box.high[ix], box.high[iy]], dtype=float)
    if not (np.isfinite(lo) | np.isfinite(hi)).any():
        return None
    span = np.array([xlim[1] - xlim[0], ylim[1] - ylim[0]])
    view_lo = np.array([xlim[0], ylim[0]]) - span
    view_hi = np.array([xlim[1], ylim[1]]) + span
    lo = np.where(np.isfinite(lo), lo, view_lo)
    hi = np.where(np.isfinite(hi), hi, view_hi)
    rect = Rectangle(tuple(lo), *(hi - lo), fill=False, **style)
    ax.add_patch(rect)
    return rect


def _finite_limits(values: Sequence[float], pad: float = 0.05) -> tuple[float, float]:
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) == 0:
        return -1.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    if hi - lo <= 1e-12 * max(1.0, abs(lo)):
        half = max(abs(lo), 1.0) * 0.1
        return lo - half, hi + half
    margin = pad * (hi - lo)
    return lo - margin, hi + margin


GOAL_STYLE: dict[str, Any] = {"edgecolor": "tab:green", "lw": 2.2, "ls": "-"}
WORKING_STYLE: dict[str, Any] = {"edgecolor": "black", "lw": 1.4, "ls": "--"}
FAILURE_STYLE: dict[str, Any] = {"facecolor": "0.55", "alpha": 0.45, "hatch": "//"}
