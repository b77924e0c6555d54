"""`loopfit eval`: a run's policy on its test set beside the designed controllers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from loopfit.cli.common import console, fail, single_thread
from loopfit.control.baselines import baseline_controllers
from loopfit.experiment import LearnConfig, RunDirectory
from loopfit.metrics import evaluate
from loopfit.tasks import judging_task, make_task


def eval_command(
    run_dir: Annotated[Path, typer.Argument(help="a run directory written by `loopfit learn`")],
    which: Annotated[str, typer.Option(help="best or latest network")] = "best",
) -> None:
    """Evaluate a run's policy on its task's test set, beside the designed controllers (a run
    learned on a variant of a task, ``Task.judged_on``, on that task)."""
    single_thread()
    run = RunDirectory(run_dir)
    if not run.config.exists():
        fail(f"{run_dir} is not a run directory (no config.yaml)")
    config = LearnConfig.load(run.config)
    learned_on = make_task(config.task)
    # a policy learned on a variant (another cost, the input driven by increments) is judged
    # on the task the variant names, beside that task's designed controllers
    task = judging_task(learned_on)
    try:
        learned = run.load_controller(which, task)
    except (FileNotFoundError, ValueError) as e:
        fail(str(e))
    title = f"{task.name}: {task.n_test_starts} test starts x {task.test_cycles} cycles"
    if task is not learned_on:
        title += f" (learned on {learned_on.name})"
    table = Table(title=title)
    for col in ("controller", "success", "failures", "ended in goal", "mean cycles outside goal"):
        table.add_column(col)
    for label, controller in {
        f"{config.learner.upper()} ({which})": learned,
        **baseline_controllers(task),
    }.items():
        ev = evaluate(task, controller)
        table.add_row(
            label,
            "yes" if ev.success else "no",
            str(ev.failures),
            str(ev.ended_in_goal),
            f"{ev.mean_cycles_outside_goal:.1f}",
        )
    console.print(table)
