"""``report.html`` for a run directory or a comparison folder.

:func:`write_report` picks the kind from what the folder holds: ``config.yaml`` (a learning
run, :func:`write_run_report`) or ``comparison.json`` (``loopfit compare``,
:func:`write_comparison_report`). A benchmark's results have their page in
:mod:`loopfit.bench.report` (the benchmarks stand on this layer, not the other way). Each page
is self-contained (see :mod:`loopfit.report.html`); its pictures are also kept as PNG and SVG
under ``plots/``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.control.baselines import baseline_controllers
from loopfit.control.held_input import on_task
from loopfit.data.store import read_transitions
from loopfit.experiment import LearnConfig, RunDirectory
from loopfit.experiment.compare import compare
from loopfit.experiment.verdict import verdict_of
from loopfit.report.animation import animate_trajectory, has_picture
from loopfit.report.html import Page
from loopfit.report.plots import (
    plot_comparison,
    plot_learning_curves,
    plot_transitions,
    plot_value_map,
)
from loopfit.tasks import judging_task

REPORT_STARTS = 100
"""Test starts the report's statistics table and trajectories run (the first of the test set):
a report should take seconds; the run's own evaluation on the full test set is beside it."""


def write_report(path: str | Path, out: str | Path | None = None) -> Path:
    """Write the report of the run or comparison in ``path``; returns the page's path."""
    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"{path} is not a folder (a run directory or a comparison)")
    if (path / "config.yaml").exists():
        return write_run_report(path, out)
    if (path / "comparison.json").exists():
        return write_comparison_report(path, out)
    raise FileNotFoundError(f"{path} holds no run (config.yaml) or comparison (comparison.json)")


def map_variables(task: Any) -> tuple[str, str] | None:
    """The value-map variables of ``task`` (its profile's, else the plant's first two state
    variables), or ``None`` for a one-state plant."""
    return task.profile.value_map(task.plant.state_names)


def report_stamp() -> str:
    """The time a report is written, as a page shows it (local time, minutes)."""
    return time.strftime("%Y-%m-%d %H:%M")


def write_run_report(
    run_dir: str | Path, out: str | Path | None = None, *, starts: int = REPORT_STARTS
) -> Path:
    """The report of a learning run: configuration, statistics beside the baselines, the
    learning curve, test trajectories, the value map, the data and an animation."""

    run = RunDirectory(run_dir)
    if not run.config.exists():
        raise FileNotFoundError(f"{run.path} is not a run directory (no config.yaml)")
    config = LearnConfig.load(run.config)
    task = config.make_task()
    plots = run.plots
    plots.mkdir(parents=True, exist_ok=True)
    learner = config.learner.upper()
    page = Page(
        f"{task.name}: {learner}, seed {config.seed}",
        f"run directory {run.path} - report written {report_stamp()}",
    )
    page.paragraph(task.description)
    all_starts = task.test_start_states()
    stored = _stored_learner(run)  # loaded once: the controller and the value map share it

    page.heading("Result of the run")
    if run.summary.exists():
        summary = run.load_summary()
        page.paragraph(
            f"{summary.episodes} episodes, {summary.cycles_total} cycles "
            f"({summary.cycles_total * task.plant.dt_s:.1f} s of interaction), "
            f"{summary.wall_s:.0f} s of wall time; policies judged on the full test set of "
            f"{len(all_starts)} starts x {task.test_cycles} cycles."
        )
        rows = []
        for label, rec in (("first successful", summary.first_success), ("best", summary.best)):
            if rec is None:
                rows.append((label, "none", "", "", ""))
            else:
                rows.append(
                    (
                        label,
                        rec.episode,
                        rec.cycles,
                        f"{rec.interaction_time_s:.1f} s",
                        f"{rec.cost:.2f}",
                    )
                )
        page.table(("policy", "episode", "cycles", "interaction time", "cost"), rows)
        if summary.selection is not None:
            _selection_section(page, summary.selection)
    else:
        page.note("summary.json is missing: the run has not finished an episode yet.")

    page.heading("Test statistics beside the designed controllers")
    controllers = {}
    judge = judging_task(task)
    if judge is not task:
        page.paragraph(
            f"Learned on {task.name}, judged on {judge.name}: its test starts and designed "
            "controllers."
        )
    if stored is None:
        page.note(f"{run.path} holds no network yet: only the designed controllers run.")
    else:
        learned_label = f"{learner} ({stored[1]})"
        controllers[learned_label] = on_task(stored[0].controller(), task, judge)
    controllers.update(baseline_controllers(judge))
    test_starts = judge.test_start_states()[:starts]
    cycles = min(judge.test_cycles, 1000)
    comparison = compare(judge, controllers, test_starts, cycles) if controllers else []
    if comparison:
        page.paragraph(
            f"The first {len(test_starts)} test starts, {cycles} cycles each "
            f"({cycles * judge.plant.dt_s:.1f} s)."
        )
        page.table(
            ("controller", "failure rate", "ended in goal", "cycles outside goal", "mean cost"),
            [
                (
                    r.label,
                    f"{r.statistics.failure_rate:.3f}",
                    f"{r.statistics.ended_in_goal:.3f}",
                    f"{r.statistics.mean_cycles_outside_goal:.1f}",
                    f"{r.statistics.mean_cost:.3f}",
                )
                for r in comparison
            ],
        )
        if stored is not None:
            sentence = verdict_of(comparison, learned_label, judge.goal is not None)
            if sentence is not None:
                page.paragraph(f"In words, on these starts: {sentence}")

    page.heading("Learning curve")
    if run.metrics.exists():
        for x, label in (("episode", "episodes"), ("interaction_time_s", "interaction time")):
            picture = plot_learning_curves(
                [run.path], plots / f"learning_curve_{x}", x=x, title=f"{task.name}: {learner}"
            )
            page.image(picture, f"Learning curve against {label}.")
    else:
        page.note("metrics.csv is missing: no learning curve.")

    if comparison:
        page.heading("Test trajectories")
        trajectories = {r.label: r.trajectories for r in comparison}
        for k in range(min(2, len(test_starts))):
            picture = plot_comparison(judge, trajectories, k, plots / f"test_start{k}.png")
            page.image(picture, f"Test start {k}: every controller from the same state.")

    variables = map_variables(task)
    data = read_transitions(run.transitions) if run.transitions.exists() else None
    page.heading("Value function and policy")
    learner_object = None if stored is None else stored[0]
    if learner_object is None:
        page.note("No learned networks yet.")
    elif variables is None:
        page.note(f"The plant {task.plant.name} has one state variable: no map over two.")
    else:
        bounds = _map_bounds(task, variables, data, comparison)
        picture = plot_value_map(
            task,
            learner_object,
            plots / "value_map",
            *variables,
            bounds=bounds,
            title=f"{task.name}: {learner} over {variables[0]}, {variables[1]}",
        )
        page.image(
            picture,
            "Learned value and greedy policy of the best policy; the other state variables "
            "at the goal's centre.",
        )

    page.heading("The data")
    if data is not None and variables is not None:
        picture = plot_transitions(
            data, task, plots / "transitions", *variables, title=f"{task.name}: stored data"
        )
        page.image(picture, f"Where the {len(data)} stored transitions lie.")
    else:
        page.note("No stored transitions (or a one-state plant).")

    page.heading("Animation")
    if comparison and has_picture(judge):
        traj = comparison[0].trajectories
        steps = int(traj.lengths[0])
        gif = animate_trajectory(
            judge,
            traj.states[0, : steps + 1],
            plots / "animation.gif",
            actions=traj.actions[0, :steps],
            dt_s=traj.dt_s,
        )
        page.image(gif, f"{comparison[0].label} from test start 0.")
    else:
        page.note(f"No animation: the plant {task.plant.name} has no picture, or no policy.")

    page.heading("Configuration")
    page.pre(run.config.read_text())
    if run.summary.exists():
        page.heading("Environment")
        env = json.loads(run.summary.read_text()).get("environment", {})
        page.table(("package / machine", "version"), sorted(env.items()))
    return page.write(out or run.path / "report.html")


def write_comparison_report(folder: str | Path, out: str | Path | None = None) -> Path:
    """The report of a ``loopfit compare`` folder: its table and overlay plots."""
    folder = Path(folder)
    record = json.loads((folder / "comparison.json").read_text())
    page = Page(
        f"{record['task']}: controllers side by side",
        f"{folder} - report written {report_stamp()}",
    )
    page.heading("Statistics")
    page.paragraph(f"{record['starts']} test starts.")
    rows = record["controllers"]
    columns = sorted({k for figures in rows.values() for k in figures})
    page.table(
        ("controller", *columns),
        [(label, *(table_cell(f.get(c)) for c in columns)) for label, f in rows.items()],
    )
    pictures = sorted(folder.glob("compare_start*.png"))
    if pictures:
        page.heading("Trajectories")
        for picture in pictures:
            page.image(picture, picture.stem.replace("compare_start", "test start "))
    else:
        page.note("No overlay plots in the folder (loopfit compare --plots 0).")
    return page.write(out or folder / "report.html")


def _stored_learner(run: Any) -> tuple[Any, str] | None:
    """The run's learner holding its best (else latest) networks and which those are, or
    ``None`` without any (the same fallback as ``RunDirectory.load_controller("best")``)."""
    config, task, cls = run.load_learner_class()
    learner = cls(task, config.learner_settings(), seed=config.seed)
    for which in ("best", "latest"):
        try:
            learner.load_networks(run.load_networks(learner, which))
        except FileNotFoundError:
            continue
        return learner, which
    return None


def _map_bounds(
    task: Any, variables: tuple[str, str], data: Any, comparison: list
) -> dict[str, tuple[float, float]]:
    """Grid bounds per map variable: the working set where it bounds the variable, else the
    1st to 99th percentile of the stored states (or of the test trajectories), widened 10 %."""
    names = list(task.plant.state_names)
    bounds = {}
    for name in variables:
        i = names.index(name)
        low, high = float(task.working.low[i]), float(task.working.high[i])
        if np.isfinite(low) and np.isfinite(high):
            bounds[name] = (low, high)
            continue
        if data is not None and len(data):
            values = data.state[:, i]
        else:
            values = np.concatenate([r.trajectories.states[:, :, i].ravel() for r in comparison])
        values = values[np.isfinite(values)]
        lo, hi = np.percentile(values, [1, 99]) if len(values) else (-1.0, 1.0)
        pad = 0.1 * (hi - lo) if hi > lo else max(abs(lo), 1.0) * 0.1
        bounds[name] = (float(lo - pad), float(hi + pad))
    return bounds


def table_cell(value: object) -> str:
    """A figure as a report table shows it: floats to 4 significant digits, None empty."""
    if isinstance(value, float):
        return f"{value:.4g}" if np.isfinite(value) else str(value)
    return "" if value is None else str(value)


def _checked_cost(cost: float | None) -> str:
    if cost is None:
        return "stopped at the first failure (no mean cost)"
    return (
        f"cost {cost:.4g} (the mean cycles outside the goal, or the mean path cost for a task "
        "without one)"
    )


def _selection_section(page: Page, selection: dict) -> None:
    """How an offline run chose its best policy without testing each iteration."""
    test = selection["test"]
    page.paragraph(
        f"No iteration was tested while learning: the best policy is the one of iteration "
        f"{selection['chosen_iteration']}, the lowest path cost that Fitted Q Evaluation "
        f"({selection['fqe_iterations']} iterations, on the same data) estimated among the "
        f"candidates. Its one test, which the choice did not use: "
        f"{'success' if test['success'] else 'no success'}, {_checked_cost(test['cost'])}."
    )
    rows = [
        (k, f"{cost:.4g}", "chosen" if k == selection["chosen_iteration"] else "")
        for k, cost in sorted(selection["ranking"])
    ]
    page.table(("iteration", "estimated path cost", ""), rows)
