"""`loopfit tasks`: the registered tasks."""

from __future__ import annotations

import typer

from loopfit.tasks import make_task, task_names


def tasks_command() -> None:
    """List the registered tasks, one line each."""
    names = task_names()
    width = max(len(n) for n in names)
    for name in names:
        try:
            description = make_task(name).description
        except Exception as error:  # an optional dependency (MuJoCo) may be missing
            description = f"(unavailable here: {error})"
        typer.echo(f"{name:<{width}}  {description}")
