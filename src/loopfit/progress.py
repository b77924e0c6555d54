"""Progress bars for the long loops, shown only on a terminal and only where a caller asks.

Library calls stay silent: the loops of loopfit (closed-loop cycles of collection and
evaluation, fitting epochs, benchmark trials) wrap their range in :func:`track`, which returns
the iterable untouched unless a display is active. The command line opens one with
:func:`progress_display` around a whole job; every :func:`track` inside it then shows a
transient bar beneath the job's own (episode, cost, successes, time left), removed when its
loop ends. :func:`progress_display` does nothing when stderr is not a terminal (CI logs, pipes,
worker processes) or when the environment sets ``LOOPFIT_PROGRESS=0``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TypeVar

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

T = TypeVar("T")

_active: ContextVar[Progress | None] = ContextVar("loopfit_progress", default=None)


def progress_wanted(console: Console | None = None) -> bool:
    """True when progress should show: a terminal, and ``LOOPFIT_PROGRESS`` is not ``0``."""
    if os.environ.get("LOOPFIT_PROGRESS", "1").strip().lower() in ("0", "false", "no", "off"):
        return False
    console = console or Console(file=sys.stderr)
    return console.is_terminal


def default_columns(*fields: str) -> tuple:
    """Description, count, bar, the named task fields, elapsed and remaining time."""
    return (
        TextColumn("[bold]{task.description}"),
        MofNCompleteColumn(),
        BarColumn(),
        *(TextColumn(f"{name} {{task.fields[{name}]}}") for name in fields),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )


@contextmanager
def progress_display(
    *columns: object, console: Console | None = None, enabled: bool | None = None
) -> Iterator[Progress | None]:
    """Open a live display for the block (``None`` when progress is not wanted).

    ``columns`` are rich progress columns for the caller's own bar (default:
    :func:`default_columns`); the nested bars of :func:`track` use the same columns, so give
    fields that every bar has, or none. ``enabled`` overrides :func:`progress_wanted`.
    """
    console = console or Console(file=sys.stderr)
    if not (progress_wanted(console) if enabled is None else enabled):
        yield None
        return
    with Progress(*(columns or default_columns()), console=console, transient=False) as progress:
        token = _active.set(progress)
        try:
            yield progress
        finally:
            _active.reset(token)


def active_display() -> Progress | None:
    """The display opened by an enclosing :func:`progress_display`, if any."""
    return _active.get()


def track(
    iterable: Iterable[T],
    description: str | None,
    total: int | None = None,
    *,
    standalone: bool = False,
) -> Iterable[T]:
    """``iterable`` itself, or a generator advancing a bar of the active display.

    Nothing is shown when ``description`` is ``None`` or no display is active, unless
    ``standalone``: then a loop run outside any display opens its own when progress is wanted
    (benchmark trials started from a script). The bar is removed when the loop ends or breaks.
    """
    if description is None:
        return iterable
    progress = _active.get()
    if progress is None and not standalone:
        return iterable
    if total is None:
        total = len(iterable) if hasattr(iterable, "__len__") else None  # type: ignore[arg-type]
    if progress is None:
        return _standalone(iterable, description, total)
    return _advance(progress, iterable, description, total)


def _advance(
    progress: Progress, iterable: Iterable[T], description: str, total: int | None
) -> Iterator[T]:
    fields = {name: "" for name in _field_names(progress)}
    bar = progress.add_task(description, total=total, **fields)
    try:
        for item in iterable:
            yield item
            progress.advance(bar)
    finally:
        progress.remove_task(bar)


def _standalone(iterable: Iterable[T], description: str, total: int | None) -> Iterator[T]:
    with progress_display() as progress:
        if progress is None:
            yield from iterable
            return
        bar = progress.add_task(description, total=total)
        for item in iterable:
            yield item
            progress.advance(bar)


def _field_names(progress: Progress) -> list[str]:
    """The ``task.fields[...]`` names the display's columns format (so nested bars render)."""
    names = []
    for column in progress.columns:
        text = getattr(column, "text_format", "")
        start = 0
        while (i := text.find("task.fields[", start)) >= 0:
            j = text.find("]", i)
            names.append(text[i + len("task.fields[") : j].strip("'\""))
            start = j
    return names
