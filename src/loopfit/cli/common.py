"""What every command shares: the console, one-line errors, task look-up, one torch thread."""

from __future__ import annotations

import sys
from typing import NoReturn

import torch
import typer
from rich.console import Console

from loopfit.tasks import make_task
from loopfit.tasks.base import Task

console = Console(width=None if sys.stdout.isatty() else 200)


def fail(message: str) -> NoReturn:
    console.print(f"[bold red]error:[/] {message}", soft_wrap=True)
    raise typer.Exit(2)


def task_named(name: str) -> Task:
    """The registered task ``name``, or a clear error (exit code 2) naming the valid ones."""
    try:
        return make_task(name)
    except KeyError as e:
        fail(str(e.args[0]))


def single_thread() -> None:
    """One torch thread: the NFQ networks are too small to gain from more (docs/benchmarks.md)."""
    torch.set_num_threads(1)
