"""`loopfit report`, and the plots and report that `learn` and `compare` write.

The command dispatches through :func:`loopfit.bench.report.write_report`: a benchmark's
results have their page there, a run directory or a comparison folder is handed on to
:mod:`loopfit.report.reports`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from loopfit.bench.report import write_report
from loopfit.cli.common import console, fail, single_thread
from loopfit.control.baselines import baseline_controllers
from loopfit.experiment import LearnConfig, RunDirectory
from loopfit.report import plot_learning_curve, plot_test_trajectories
from loopfit.tasks import make_task


def report_or_fail(path: Path) -> Path:
    try:
        return write_report(path)
    except (FileNotFoundError, ValueError) as e:
        fail(str(e))
    raise AssertionError  # unreachable


def report_command(
    path: Annotated[
        Path, typer.Argument(help="a run directory, a compare folder or a benchmark's results")
    ],
    out: Annotated[
        Path | None, typer.Option(help="where to write (default: PATH/report.html)")
    ] = None,
) -> None:
    """Write report.html for a run, a comparison or a benchmark: one self-contained page."""
    single_thread()
    try:
        page = write_report(path, out)
    except (FileNotFoundError, ValueError) as e:
        fail(str(e))
    console.print(f"report: {page}")


def write_plots(run_dir: Path) -> list[Path]:
    """Learning curve and test trajectories (learned beside LQR) of a run directory."""
    run = RunDirectory(run_dir)
    run.plots.mkdir(exist_ok=True)
    task_name = LearnConfig.load(run.config).task
    curve = plot_learning_curve(run.metrics, run.plots / "learning_curve.png", task_name)
    return [curve, trajectory_plot(run_dir)]


def trajectory_plot(run_dir: Path) -> Path:
    """Test trajectories of a run's policy beside LQR (where the plant has one)."""
    run = RunDirectory(run_dir)
    run.plots.mkdir(exist_ok=True)
    task = make_task(LearnConfig.load(run.config).task)
    config = LearnConfig.load(run.config)
    which = "best" if run.best_network.exists() else "latest"
    controllers = {f"{config.learner.upper()} ({which})": run.load_controller("best")}
    baselines = baseline_controllers(task)
    if "LQR" in baselines:
        controllers["LQR"] = baselines["LQR"]
    starts = task.test_start_states(3)
    return plot_test_trajectories(
        task, controllers, starts, min(task.test_cycles, 300), run.plots / "test_trajectories.png"
    )
