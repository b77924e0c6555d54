"""`loopfit compare`: controllers side by side on a task's test set."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from loopfit.cli.common import console, fail, single_thread
from loopfit.cli.report import report_or_fail
from loopfit.experiment.compare import compare, resolve_controller
from loopfit.report import plot_comparison
from loopfit.tasks import make_task


def compare_command(
    task_name: Annotated[str, typer.Argument(help="registered task, see `loopfit tasks`")],
    controllers: Annotated[
        str, typer.Option(help="comma-separated: lqr, linear, pid, pid:FILE.json, run:DIR")
    ] = "lqr,linear",
    starts: Annotated[int | None, typer.Option(help="test starts (default: all)")] = None,
    cycles: Annotated[int | None, typer.Option(help="cycles per episode")] = None,
    variable: Annotated[
        str | None, typer.Option(help="state variable for errors and step-response figures")
    ] = None,
    target: Annotated[float | None, typer.Option(help="its target (default: goal centre)")] = None,
    after_cycle: Annotated[int, typer.Option(help="errors counted from this cycle on")] = 0,
    discrete: Annotated[
        bool, typer.Option(help="map continuous controllers onto the task's action set")
    ] = False,
    plots: Annotated[int, typer.Option(help="overlay plots of the first N test starts")] = 3,
    out: Annotated[Path, typer.Option(help="folder for comparison.json and plots")] = Path(
        "runs/compare"
    ),
    report: Annotated[bool, typer.Option(help="write report.html into --out")] = True,
) -> None:
    """Run controllers on a task's test set side by side: statistics table and overlay plots."""
    single_thread()
    try:
        task = make_task(task_name)
        resolved = dict(resolve_controller(task, spec.strip()) for spec in controllers.split(","))
        if variable is not None:
            task.plant.state_index(variable)
        test_starts = task.test_start_states(starts)
        rows = compare(task, resolved, test_starts, cycles, variable, target, after_cycle, discrete)
    except (KeyError, ValueError, FileNotFoundError) as e:
        fail(str(e).strip("'\""))
    table = Table(title=f"{task.name}: {len(test_starts)} test starts")
    columns = ["controller", "failure rate", "ended in goal", "cycles outside goal", "mean cost"]
    if variable is not None:
        columns += [
            f"{variable} error mean / max",
            "rise [s]",
            "settling [s]",
            "overshoot [%]",
            "steady-state error",
            "input variation",
        ]
    for col in columns:
        table.add_column(col)
    for row in rows:
        s = row.statistics
        cells = [
            row.label,
            f"{s.failure_rate:.3f}",
            f"{s.ended_in_goal:.3f}",
            f"{s.mean_cycles_outside_goal:.1f}",
            f"{s.mean_cost:.3f}",
        ]
        if variable is not None:
            r = row.response
            cells += [
                f"{s.error_mean:.3g} / {s.error_max:.3g}",
                f"{r['rise_time_s']:.2f}",
                f"{r['settling_time_s']:.2f}",
                f"{r['overshoot_percent']:.1f}",
                f"{r['steady_state_error']:.3g}",
                f"{r['input_total_variation']:.3g}",
            ]
        table.add_row(*cells)
    console.print(table)
    out.mkdir(parents=True, exist_ok=True)
    record = {
        "task": task.name,
        "starts": len(test_starts),
        "variable": variable,
        "controllers": {r.label: {**r.statistics.as_dict(), **r.response} for r in rows},
    }
    (out / "comparison.json").write_text(json.dumps(record, indent=2))
    trajectories = {r.label: r.trajectories for r in rows}
    paths = [
        plot_comparison(task, trajectories, k, out / f"compare_start{k}.png")
        for k in range(min(plots, len(test_starts)))
    ]
    console.print(f"written: {out / 'comparison.json'}" + "".join(f", {p}" for p in paths))
    if report:
        console.print(f"report: {report_or_fail(out)}")
