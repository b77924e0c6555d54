"""`loopfit tune`: a learner's settings searched with Optuna."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from loopfit.bench.tune import tune
from loopfit.cli.common import console, fail, parse_settings, single_thread, task_named


def tune_command(
    task: Annotated[str, typer.Argument(help="task to tune on, e.g. pole-balance")],
    learner: Annotated[str, typer.Option(help="learner whose settings are searched")] = "nfq",
    trials: Annotated[int, typer.Option(min=1, help="settings to try (finished, in all)")] = 20,
    episodes: Annotated[int, typer.Option(min=1, help="episodes per learning run")] = 50,
    seeds: Annotated[int, typer.Option(min=1, help="learning runs per setting")] = 1,
    workers: Annotated[int, typer.Option(min=1, help="worker processes")] = 1,
    batch: Annotated[
        int, typer.Option(min=1, help="settings per worker, their runs advanced in lockstep")
    ] = 1,
    seed: Annotated[int, typer.Option(help="seed of the sampler")] = 0,
    out: Annotated[
        Path | None, typer.Option(help="study folder (default runs/tune/<task>)")
    ] = None,
    option: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="a learner setting every trial shares, KEY=VALUE as for loopfit learn "
            "(rprop.kernel=compiled); the sampled settings win",
        ),
    ] = None,
    executor: Annotated[
        str, typer.Option(help="local (worker processes), ray, or ray:ADDRESS")
    ] = "local",
) -> None:
    """Search a learner's settings with Optuna: minimise the episodes to the first success."""
    single_thread()
    task_named(task)
    out = out or Path("runs") / "tune" / task
    try:
        result = tune(
            task,
            learner,
            trials,
            out,
            episodes=episodes,
            seeds=seeds,
            workers=workers,
            batch=batch,
            fixed={"settings": parse_settings(option or [])},
            seed=seed,
            executor=executor,
        )
    except (ValueError, ImportError) as e:
        fail(str(e))
    table = Table(title=f"{task}, {learner}: {result.finished} trials in {out / 'study.db'}")
    for column in ("trial", "episodes to first success (mean)", "settings"):
        table.add_column(column)
    ranked = sorted((t for t in result.study.trials if t.value is not None), key=lambda t: t.value)
    for t in ranked[:10]:
        table.add_row(
            str(t.number), f"{t.value:.1f}", ", ".join(f"{k}={v}" for k, v in t.params.items())
        )
    console.print(table)
    if result.best_overrides:
        console.print(f"best setting: {out / 'best.yaml'} (value {result.best_value:.1f})")
