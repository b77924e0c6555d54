"""`loopfit collect`: episodes under a fixed controller, for offline learning."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from loopfit.cli.common import OUTPUT_ERRORS, console, fail, single_thread, task_named
from loopfit.experiment import collect


def collect_command(
    task: Annotated[str, typer.Argument(help="registered task name (see `loopfit tasks`)")],
    episodes: Annotated[
        int | None,
        typer.Option(
            min=1, help="training episodes to collect (default 50; with --resume: as started)"
        ),
    ] = None,
    controller: Annotated[
        str,
        typer.Option(
            help="random (uniform over the actions), uniform (over the input bounds, "
            "continuous), pid, lqr, run:DIR[:which], ..."
        ),
    ] = "random",
    epsilon: Annotated[
        float, typer.Option(min=0.0, max=1.0, help="share of random actions beside it")
    ] = 0.0,
    seed: Annotated[int, typer.Option(help="seed of the start states and random actions")] = 0,
    cycles: Annotated[
        int | None, typer.Option(min=1, help="cycles per episode (default: the task's)")
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="folder for the data (default: data/TASK)")
    ] = None,
    force: Annotated[bool, typer.Option(help="replace a non-empty output folder")] = False,
    resume: Annotated[
        bool, typer.Option(help="continue the collection in the output folder (same settings)")
    ] = False,
) -> None:
    """Collect episodes under a fixed controller, without learning, for `learn --data`."""
    single_thread()
    task_obj = task_named(task)
    out = out or Path("data") / task
    try:
        done = collect(task_obj, out, episodes, controller, seed, epsilon, cycles, force, resume)
    except OUTPUT_ERRORS as e:
        fail(str(e))
    console.print(
        f"{done.episodes} episodes of {task} under {controller}: {done.cycles} cycles "
        f"({done.interaction_time_s:.1f} s of interaction), {done.failures} ended in failure"
    )
    console.print(
        f"data: {out / 'transitions.parquet'} (learn from it: loopfit learn {task} --data {out})"
    )
