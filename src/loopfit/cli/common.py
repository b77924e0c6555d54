"""What every command shares: the console, one-line errors, task look-up, one torch thread."""

from __future__ import annotations

import re
import sys
from typing import Any, NoReturn

import torch
import typer
import yaml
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


_SCIENTIFIC = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def put_setting(mapping: dict, path: str, value: Any) -> None:
    """Set ``value`` at the dotted ``path`` of the nested ``mapping``."""
    *parents, leaf = path.split(".")
    node = mapping
    for parent in parents:
        node = node.setdefault(parent, {})
    node[leaf] = value


def parse_settings(items: list[str]) -> dict:
    """``["critic_hidden=[20, 20]", "rprop.epochs=100"]`` as a nested dict (YAML values)."""
    settings: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise typer.BadParameter(f"--set expects KEY=VALUE, got {item!r}")
        parsed = yaml.safe_load(value)
        # YAML 1.1 reads 1e-5 (no dot) as a string; a number is meant
        if isinstance(parsed, str) and _SCIENTIFIC.fullmatch(parsed.strip()):
            parsed = float(parsed)
        put_setting(settings, key, parsed)
    return settings


OUTPUT_ERRORS = (
    FileExistsError,
    FileNotFoundError,
    NotADirectoryError,
    PermissionError,
    FloatingPointError,
    ValueError,
)
"""What a command reports as one line (:func:`fail`): its output folder refused, its data,
files or settings invalid."""
