"""Learning curves of one or several runs: test-set cost, success, failures, training cost."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.ticker import MaxNLocator

from loopfit.experiment.rundir import METRICS_COLUMNS
from loopfit.report.figures import (
    _subplots,
    save_figure,
)


# -- learning curves --------------------------------------------------------------------------
def _read_metrics(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))

    def column(name: str) -> np.ndarray:
        values = []
        for row in rows:
            v = row.get(name, "")
            values.append(
                np.nan
                if v in ("", None)
                else float(v == "True")
                if v in ("True", "False")
                else float(v)
            )
        return np.asarray(values)

    names = rows[0].keys() if rows else []
    return {name: column(name) for name in names}


def _complete_metrics(m: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every metrics column (NaN where a file lacks it); an offline run's ``iteration``
    stands for the episode (``offline`` marks it)."""

    n = len(next(iter(m.values()))) if m else 0
    out = {name: m.get(name, np.full(n, np.nan)) for name in METRICS_COLUMNS}
    offline = "episode" not in m and "iteration" in m
    if offline:
        out["episode"] = m["iteration"]
    out["offline"] = np.full(n, offline)
    return out


def _metrics_file(run: str | Path) -> Path:
    path = Path(run)
    if path.is_dir():
        path = path / "metrics.csv"
    if not path.exists():
        raise FileNotFoundError(f"no metrics.csv at {path} (give a run directory or its CSV)")
    return path


def _run_config(metrics: Path) -> dict[str, Any]:
    """The run's config.yaml beside its metrics.csv (empty when absent or unreadable)."""
    import yaml

    try:
        data = yaml.safe_load((metrics.parent / "config.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return {}
    return data if isinstance(data, dict) else {}


X_AXES = {
    "episode": "training episode",
    "interaction_time_s": "interaction time [s]",
    "cycles_total": "interaction [control cycles]",
}

#: (metrics column or derived quantity, y label, aggregation over trials)
_CURVES = (
    ("test_cost", "mean cycles outside goal\n(test set, complete evals)", "median"),
    ("eval_success", "successful policy\n(fraction of trials)", "mean"),
    ("eval_failures", "failed test episodes\n[count]", "median"),
    ("episode_cost", "training episode\ncost (sum of c)", "median"),
    ("episode_cycles", "training episode\nlength [cycles]", "median"),
)


def _curve_values(m: dict[str, np.ndarray], name: str) -> np.ndarray:
    n = len(m.get("episode", []))
    if name == "test_cost":
        cost = m.get("eval_mean_cycles_outside_goal", np.full(n, np.nan))
        complete = m.get("eval_complete", np.zeros(n)) == 1.0
        return np.where(complete, cost, np.nan)
    return m.get(name, np.full(n, np.nan))


def _resample(x: np.ndarray, y: np.ndarray, grid: np.ndarray, step: bool) -> np.ndarray:
    """``y(x)`` at ``grid``: linear (or, with ``step``, the last value before), NaN outside
    the range of the valid points."""
    ok = np.isfinite(x) & np.isfinite(y)
    out = np.full(len(grid), np.nan)
    if not ok.any():
        return out
    xs, ys = x[ok], y[ok]
    order = np.argsort(xs, kind="stable")
    xs, ys = xs[order], ys[order]
    inside = (grid >= xs[0]) & (grid <= xs[-1])
    if step:
        out[inside] = ys[np.searchsorted(xs, grid[inside], side="right") - 1]
    else:
        out[inside] = np.interp(grid[inside], xs, ys)
    return out


def _aggregate(
    trials: list[dict[str, np.ndarray]], x: str, name: str, how: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(grid, centre, q25, q75) of quantity ``name`` over ``trials``: aligned on the episode,
    or interpolated onto a common grid of the interaction time (or cycles)."""
    if x == "episode":
        grid = np.unique(np.concatenate([t["episode"] for t in trials]))
        table = np.full((len(trials), len(grid)), np.nan)
        for k, t in enumerate(trials):
            table[k, np.searchsorted(grid, t["episode"])] = _curve_values(t, name)
    else:
        top = max(float(np.nanmax(t[x])) if len(t[x]) else 0.0 for t in trials)
        grid = np.linspace(0.0, top, 200)
        step = name == "eval_success"
        table = np.stack([_resample(t[x], _curve_values(t, name), grid, step) for t in trials])
    has = np.isfinite(table).any(axis=0)
    grid, table = grid[has], table[:, has]
    if table.shape[1] == 0:
        return grid, grid, grid, grid
    if how == "mean":
        centre = np.nanmean(table, axis=0)
        return grid, centre, centre, centre
    q25, centre, q75 = np.nanpercentile(table, [25, 50, 75], axis=0)
    return grid, centre, q25, q75


def _groups(
    runs: Mapping[str, Sequence[str | Path] | str | Path] | Sequence[str | Path] | str | Path,
) -> dict[str, list[Path]]:
    if isinstance(runs, str | Path):
        runs = [runs]
    if isinstance(runs, Mapping):
        groups = {
            str(label): [_metrics_file(r) for r in ([v] if isinstance(v, str | Path) else v)]
            for label, v in runs.items()
        }
    else:
        files = [_metrics_file(r) for r in runs]
        config = _run_config(files[0]) if files else {}
        groups = {str(config.get("learner", "loopfit")).upper(): files}
    empty = [label for label, files in groups.items() if not files]
    if not groups or empty:
        raise ValueError(f"give at least one run directory per label (empty: {empty or 'all'})")
    return groups


def plot_learning_curves(
    runs: Mapping[str, Sequence[str | Path]] | Sequence[str | Path] | str | Path,
    out: str | Path,
    x: str = "episode",
    title: str = "",
) -> Path:
    """Learning curves of one or several runs, stacked panels against ``x``.

    Parameters
    ----------
    runs
        ``{label: [run directory, ...]}``, one entry per curve with its trials (seeds); or a
        list of run directories, the trials of one curve (labelled by the runs' learner). A
        run's ``metrics.csv`` may be given in place of its directory.
    out
        Path stem or ``.png`` path; ``<stem>.png`` and ``<stem>.svg`` are written.
    x
        ``"episode"`` (training episodes), ``"interaction_time_s"`` (interaction time with
        the plant in s) or ``"cycles_total"`` (control cycles).
    title
        The title; default: the task(s) and the labels.

    The panels (columns of :data:`loopfit.experiment.rundir.METRICS_COLUMNS`): the test-set
    cost ``eval_mean_cycles_outside_goal`` where the evaluation was complete
    (``eval_complete``), the success rate (``eval_success``: the fraction of trials whose
    evaluated policy succeeded), the failed test episodes (``eval_failures``), the training
    episode's cost and length. One trial is drawn as it is; several trials as their median
    (the mean for the success rate) and interquartile band: aligned on the episode, or against
    interaction time linearly interpolated (the success rate held) onto a common grid of 200
    points, each trial within its own range only. An offline run's ``metrics.csv`` (column
    ``iteration``, :mod:`loopfit.experiment.offline`) is drawn against its learning iterations.
    """
    if x not in X_AXES:
        raise ValueError(f"x must be one of {', '.join(X_AXES)}; got {x!r}")
    groups = _groups(runs)
    data = {
        label: [_complete_metrics(_read_metrics(f)) for f in files]
        for label, files in groups.items()
    }
    offline = all(t["offline"].all() for trials in data.values() for t in trials)
    fig, axes = _subplots(
        len(_CURVES), 1, figsize=(8, 1.9 * len(_CURVES) + 1.0), sharex=True, layout="constrained"
    )
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for g, (label, trials) in enumerate(data.items()):
        trials = [t for t in trials if np.isfinite(t[x]).any()]
        colour = colours[g % len(colours)]
        if not trials:
            continue
        for ax, (name, _, how) in zip(axes, _CURVES, strict=True):
            if len(trials) == 1:
                t = trials[0]
                y = _curve_values(t, name)
                ok = np.isfinite(y) & np.isfinite(t[x])
                style = "o-" if name != "episode_cost" and name != "episode_cycles" else "-"
                ax.plot(t[x][ok], y[ok], style, color=colour, ms=3, lw=1.0, label=label)
            else:
                grid, centre, q25, q75 = _aggregate(trials, x, name, how)
                what = "mean" if how == "mean" else "median, band: interquartile range"
                ax.plot(
                    grid, centre, color=colour, lw=1.4, label=f"{label} ({what} of {len(trials)})"
                )
                if how != "mean":
                    ax.fill_between(grid, q25, q75, color=colour, alpha=0.25, lw=0)
    for ax, (name, ylabel, _) in zip(axes, _CURVES, strict=True):
        if not any(len(line.get_xdata()) for line in ax.lines):
            what = "complete test-set evaluation" if name == "test_cost" else "values"
            ax.text(
                0.5,
                0.5,
                f"no {what} yet",
                transform=ax.transAxes,
                ha="center",
                va="center",
                color="0.4",
            )
        ax.set_ylabel(ylabel, fontsize=9)
        ax.grid(alpha=0.3)
        if name == "eval_success":
            ax.set_ylim(-0.05, 1.05)
    axes[-1].set_xlabel(
        "learning iteration (offline, on stored data)" if offline and x == "episode" else X_AXES[x]
    )
    if x != "interaction_time_s":
        axes[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    handles, labels = axes[0].get_legend_handles_labels()
    if not handles:
        for ax in axes[1:]:
            handles, labels = ax.get_legend_handles_labels()
            if handles:
                break
    if handles:
        axes[0].legend(handles, labels, loc="upper right", fontsize=8)
    if not title:
        tasks = sorted(
            {str(_run_config(f).get("task", "")) for files in groups.values() for f in files} - {""}
        )
        title = f"{', '.join(tasks) or 'learning curves'}: {', '.join(data)}"
    fig.suptitle(title)
    return save_figure(fig, out)


def plot_learning_curve(metrics_csv: str | Path, out: str | Path, title: str = "") -> Path:
    """The learning curves (:func:`plot_learning_curves`) of one run's ``metrics.csv``."""
    path = _metrics_file(metrics_csv)
    label = str(_run_config(path).get("learner", "loopfit")).upper()
    return plot_learning_curves({label: [path]}, out, title=title)
