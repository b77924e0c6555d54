"""Plots of runs, learned functions and data, saved for print as PNG and SVG.

Every plot function takes ``out`` as a path stem (``plots/value``) or a ``.png`` path
(``plots/value.png``), writes both ``<stem>.png`` and ``<stem>.svg`` through
:func:`save_figure`, and returns the PNG's path. Figures are drawn without pyplot
(:mod:`loopfit.report.figures`), so no display is ever needed. Each figure has
labelled axes with units, a legend and a title naming the task and the controller.

* :func:`plot_learning_curves` (and :func:`plot_learning_curve` for one ``metrics.csv``):
  test-set cost, success and failures, training episode cost and length against training
  episodes or interaction time, the median and interquartile band over trials;
* :func:`plot_value_map`: the learned value function and the policy over two state variables
  (Riedmiller et al. 2009, fig. 7);
* :func:`plot_policy_map_discrete`: the greedy action per cell of the Taxi map (the quadrotor
altitude thesis,
  fig. 3.3), or per state of any other finite Gymnasium (toy-text) task;
* :func:`plot_transitions`: where stored transitions lie in state space;
* :func:`plot_benchmark_vs_published`: loopfit's results beside the published ones;
* :func:`plot_test_trajectories`, :func:`plot_comparison`: closed-loop trajectories.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.lines import Line2D

from loopfit.control.base import Controller
from loopfit.data.store import read_transitions
from loopfit.data.transitions import Transitions
from loopfit.loop import Trajectories, run_episodes
from loopfit.report.curves import plot_learning_curve, plot_learning_curves
from loopfit.report.figures import (
    GOAL_STYLE,
    PNG_DPI,
    WORKING_STYLE,
    _axis_label,
    _box_outline,
    _finite_limits,
    _state_index,
    _subplots,
    figure_paths,
    save_figure,
)
from loopfit.report.maps import (
    ValuePolicy,
    plot_policy_map_discrete,
    plot_value_map,
    value_and_policy,
)
from loopfit.tasks.base import Task

__all__ = [
    "PNG_DPI",
    "ValuePolicy",
    "figure_paths",
    "plot_benchmark_vs_published",
    "plot_comparison",
    "plot_learning_curve",
    "plot_learning_curves",
    "plot_policy_map_discrete",
    "plot_test_trajectories",
    "plot_transitions",
    "plot_value_map",
    "save_figure",
    "value_and_policy",
]


# -- stored transitions -----------------------------------------------------------------------
def plot_transitions(
    transitions: Transitions | str | Path,
    task: Task,
    out: str | Path,
    x: str,
    y: str,
    title: str = "",
) -> Path:
    """Where stored transitions lie in the plane of state variables ``x`` and ``y``.

    Each transition's state s is a point coloured by its immediate cost; transitions that
    fail (s' in S-) are marked with a red cross and those that reach the goal (s' in S+) with
    a star, both at their successor s'. The goal set and the working set are outlined, and the
    title gives the number of transitions and episodes. ``transitions`` may also be the path
    of a ``transitions.parquet`` file or of a run directory holding one.
    """
    if not isinstance(transitions, Transitions):
        path = Path(transitions)
        transitions = read_transitions(path / "transitions.parquet" if path.is_dir() else path)
    ix, iy = _state_index(task, x), _state_index(task, y)
    if transitions.state_dim != task.plant.state_dim:
        raise ValueError(
            f"the transitions have {transitions.state_dim} state variables, task "
            f"{task.name!r} has {task.plant.state_dim} ({', '.join(task.plant.state_names)})"
        )
    t = transitions
    s, s_next = t.state, t.next_state
    fig, ax = _subplots(figsize=(8, 6.2), layout="constrained")
    n = len(t)
    size = float(np.clip(3000 / max(n, 1), 2, 30))
    points = ax.scatter(
        s[:, ix],
        s[:, iy],
        c=t.cost,
        s=size,
        cmap="viridis",
        lw=0,
        alpha=0.8,
        rasterized=True,
        label=f"state s ({n})",
    )
    fig.colorbar(points, ax=ax).set_label("immediate cost c(s, a, s')")
    failed, reached = t.failure, t.goal & ~t.failure
    if failed.any():
        ax.scatter(
            s_next[failed, ix],
            s_next[failed, iy],
            marker="x",
            s=30,
            color="tab:red",
            lw=1.2,
            label=f"failure: s' in S- ({int(failed.sum())})",
        )
    if reached.any():
        ax.scatter(
            s_next[reached, ix],
            s_next[reached, iy],
            marker="*",
            s=60,
            color="gold",
            edgecolors="black",
            lw=0.5,
            label=f"goal reached: s' in S+ ({int(reached.sum())})",
        )
    xs = [*s[:, ix], *s_next[failed | reached, ix]]
    ys = [*s[:, iy], *s_next[failed | reached, iy]]
    for box in (task.goal, task.working):
        if box is not None:
            xs += [box.low[ix], box.high[ix]]
            ys += [box.low[iy], box.high[iy]]
    xlim, ylim = _finite_limits(xs), _finite_limits(ys)
    goal = _box_outline(ax, task.goal, ix, iy, xlim, ylim, **GOAL_STYLE)
    work = _box_outline(ax, task.working, ix, iy, xlim, ylim, **WORKING_STYLE)
    if goal is not None:
        goal.set_label("goal set S+")
    if work is not None:
        work.set_label("working set")
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    ax.set_xlabel(_axis_label(task, ix))
    ax.set_ylabel(_axis_label(task, iy))
    ax.grid(alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    fig.legend(loc="outside lower center", ncols=min(len(handles), 4), fontsize=9, markerscale=1.5)
    episodes = t.n_episodes if n else 0
    fig.suptitle(
        f"{title or f'{task.name}: stored transitions'}\n{n} transitions from {episodes} episodes"
    )
    return save_figure(fig, out)


# -- benchmarks -------------------------------------------------------------------------------
def plot_benchmark_vs_published(
    rows: Sequence[Mapping[str, Any]], out: str | Path, title: str, ylabel: str
) -> Path:
    """loopfit's results beside the published values, one group per row.

    Each row is ``{"label": str, "ours": float or [per-trial floats], "published": float or
    None, "lower_is_better": bool}``, optionally ``"source"`` (default ``"loopfit"``; a peer
    library run in the same benchmark gets its own colour). A single value is a bar; per-trial
    values are a bar at their median with each trial as a dot. Where a value is negative (a
    return), bars from zero would mislead, so the median is drawn as a thick line instead. The
    published value is a black line with a diamond. The tick labels (wrapped) say whether lower
    or higher is better, and "published: n/a" where there is no published value.
    """
    import textwrap

    rows = list(rows)
    if not rows:
        raise ValueError("give at least one row")
    needed = {"label", "ours", "published", "lower_is_better"}
    for i, row in enumerate(rows):
        missing = needed - set(row)
        if missing:
            raise ValueError(f"row {i} lacks {sorted(missing)}; each row needs {sorted(needed)}")
        if len(np.atleast_1d(np.asarray(row["ours"], dtype=float))) == 0:
            raise ValueError(f"row {i} ({row['label']!r}): 'ours' holds no value")
    values = [np.atleast_1d(np.asarray(row["ours"], dtype=float)) for row in rows]
    as_bars = all((v >= 0).all() for v in values)
    sources = list(dict.fromkeys(str(row.get("source", "loopfit")) for row in rows))
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    colour = {name: colours[k % len(colours)] for k, name in enumerate(sources)}
    fig, ax = _subplots(figsize=(max(6.0, 1.7 * len(rows) + 2), 5.2), layout="constrained")
    shown: set[str] = set()

    def once(label: str) -> str | None:
        if label in shown:
            return None
        shown.add(label)
        return label

    for i, (row, ours) in enumerate(zip(rows, values, strict=True)):
        source = str(row.get("source", "loopfit"))
        centre = float(np.median(ours))
        if as_bars:
            ax.bar(i, centre, width=0.6, color=colour[source], alpha=0.8, label=once(source))
        else:
            ax.plot(
                [i - 0.3, i + 0.3],
                [centre, centre],
                color=colour[source],
                lw=5,
                solid_capstyle="butt",
                label=once(source),
            )
        ax.annotate(
            f"{centre:.3g}",
            (i - 0.3, centre),
            textcoords="offset points",
            xytext=(1, 4),
            ha="left",
            fontsize=8,
        )
        if len(ours) > 1:
            jitter = np.linspace(-0.18, 0.18, len(ours))
            ax.plot(
                i + jitter,
                ours,
                "o",
                ms=4,
                color="0.15",
                mec="white",
                mew=0.5,
                label=once("per trial"),
            )
        if row["published"] is not None:
            value = float(row["published"])
            ax.plot([i - 0.38, i + 0.38], [value, value], color="black", lw=1.5)
            ax.plot(i, value, "D", color="black", ms=7, label=once("published"))
    labels = [
        textwrap.fill(str(row["label"]), 26)
        + f"\n({'lower' if row['lower_is_better'] else 'higher'} is better"
        + ("; published: n/a)" if row["published"] is None else ")")
        for row in rows
    ]
    ax.set_xticks(range(len(rows)), labels, fontsize=8.5)
    ax.set_xlim(-0.6, len(rows) - 0.4)
    ax.set_ylabel(ylabel)
    ax.grid(axis="y", alpha=0.3)
    handles, names = ax.get_legend_handles_labels()
    if "published" in names:
        handles[names.index("published")] = Line2D([], [], color="black", lw=1.5, marker="D", ms=7)
    ax.legend(handles, names, loc="best", fontsize=9)
    ax.set_title(title)
    return save_figure(fig, out)


# -- closed-loop trajectories -----------------------------------------------------------------
def _mark_goal_and_label(task: Task, axes: np.ndarray, labels: list[str]) -> None:
    """Shade the goal band of each bounded state panel; label and grid every panel."""
    if task.goal is not None:
        for i in range(task.plant.state_dim):
            lo, hi = task.goal.low[i], task.goal.high[i]
            if np.isfinite(lo) and np.isfinite(hi):
                axes[i].axhspan(lo, hi, color="tab:green", alpha=0.15, lw=0)
    for ax, label in zip(axes, labels, strict=True):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)


def plot_test_trajectories(
    task: Task,
    controllers: dict[str, Controller],
    starts: np.ndarray,
    cycles: int,
    out: str | Path,
) -> Path:
    """Each state variable and the input over time, one line style per controller."""
    plant = task.plant
    names = [f"{v.name} [{v.unit}]" for v in plant.state_variables]
    inputs = [f"{v.name} [{v.unit}]" for v in plant.input_variables]
    rows = len(names) + len(inputs)
    fig, axes = _subplots(rows, 1, figsize=(9, 1.9 * rows), sharex=True)
    axes = np.atleast_1d(axes)
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    for c, (label, controller) in enumerate(controllers.items()):
        traj = run_episodes(
            task, controller, starts, cycles, record_transitions=False, record_trajectories=True
        ).trajectories
        assert traj is not None
        t = traj.time_s
        for s in range(len(starts)):
            style = dict(color=colours[s % len(colours)], ls=styles[c % len(styles)], lw=1.0)
            for i in range(len(names)):
                axes[i].plot(
                    t, traj.states[s, :, i], **style, label=label if i == 0 and s == 0 else None
                )
            for j in range(len(inputs)):
                axes[len(names) + j].step(t[:-1], traj.actions[s, :, j], where="post", **style)
    _mark_goal_and_label(task, axes, names + inputs)
    axes[0].legend(loc="upper right", title="line style")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(
        f"{task.name}: test trajectories of {', '.join(controllers)} from {len(starts)} test starts"
    )
    fig.tight_layout()
    return save_figure(fig, out)


def plot_comparison(
    task: Task,
    trajectories: dict[str, Trajectories],
    episode: int,
    out: str | Path,
) -> Path:
    """One test start, every controller overlaid: one panel per state variable and input.

    The figures 4.19 to 4.21 of the quadrotor altitude thesis are the model: the same case, one line
    per controller.
    """
    plant = task.plant
    names = [f"{v.name} [{v.unit}]" for v in plant.state_variables]
    inputs = [f"{v.name} [{v.unit}]" for v in plant.input_variables]
    rows = len(names) + len(inputs)
    fig, axes = _subplots(rows, 1, figsize=(8, 1.8 * rows + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    # the default cycle has 10 colours; beyond that each controller keeps a colour of its own
    colours = matplotlib.colormaps["tab10" if len(trajectories) <= 10 else "tab20"].colors
    for k, (label, traj) in enumerate(trajectories.items()):
        t = traj.time_s
        colour = colours[k % len(colours)]
        for i in range(len(names)):
            axes[i].plot(t, traj.states[episode, :, i], lw=1.2, label=label, color=colour)
        for j in range(len(inputs)):
            axes[len(names) + j].step(
                t[:-1],
                traj.actions[episode, :, j],
                where="post",
                lw=1.0,
                label=label,
                color=colour,
            )
    _mark_goal_and_label(task, axes, names + inputs)
    axes[0].legend(loc="upper right", fontsize=8, ncol=1 if len(trajectories) <= 6 else 3)
    axes[-1].set_xlabel("time [s]")
    start = next(iter(trajectories.values())).states[episode, 0]
    shown = ", ".join(
        f"{v.name}={x:.3g}" for v, x in zip(plant.state_variables, start, strict=True)
    )
    fig.suptitle(f"{task.name}: controllers from test start {episode} ({shown})", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out)
