"""`loopfit bench`: list, run and report the benchmark protocols."""

from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from loopfit.bench.executors import EXECUTOR_ENV, find_bench_script
from loopfit.bench.protocols import PROTOCOLS, protocol, script_arguments
from loopfit.bench.tables import blocks, update
from loopfit.cli.common import console, fail


def _find_bench_script(name: str) -> Path:
    try:
        return find_bench_script(name)
    except FileNotFoundError as e:
        fail(str(e))
    raise AssertionError  # unreachable


def bench_command(
    ctx: typer.Context,
    name: Annotated[
        str, typer.Argument(help="list, run NAME, or a benchmark's NAME (its script's options)")
    ],
) -> None:
    """Benchmarks: `bench list`, `bench run NAME [--trials N] [--workers K] [--out DIR]
    [--quick] [--ray [ADDRESS]]`, `bench report [--check]` (docs/benchmarks.md's tables from
    the stored results), or `bench NAME ...` with the script's own options."""
    if name == "list":
        _bench_list()
        return
    args = list(ctx.args)
    if name == "report":
        _bench_report(args)
        return
    if name == "run":
        if not args or args[0].startswith("-"):
            fail("bench run needs a benchmark name; `loopfit bench list` names them")
        name, args = args[0], _bench_run_arguments(args[0], args[1:])
    script = _find_bench_script(name)
    sys.argv = [str(script), *args]
    os.environ.setdefault("PYTHONHASHSEED", "0")
    runpy.run_path(str(script), run_name="__main__")


def _bench_report(args: list[str]) -> None:
    """`bench report [--check] [DOC]`: regenerate DOC's tables from the stored results."""
    check = "--check" in args
    rest = [a for a in args if a != "--check"]
    if any(a.startswith("-") for a in rest) or len(rest) > 1:
        fail(f"bench report takes [--check] [DOC], got {' '.join(args)}")
    doc = Path(rest[0]) if rest else Path("docs/benchmarks.md")
    if not doc.exists():
        fail(f"no document {doc}")
    try:
        stale = update(doc, check=check)
    except (FileNotFoundError, ValueError) as e:
        fail(str(e))
    n = len(blocks(doc.read_text()))
    if check:
        if stale:
            console.print(f"{doc}: tables differ from the stored results; run loopfit bench report")
            raise typer.Exit(1)
        console.print(f"{doc}: all {n} generated tables match the stored results")
    else:
        console.print(f"{doc}: {n} tables " + ("rewritten" if stale else "already current"))


def _bench_list() -> None:
    table = Table(title=f"{len(PROTOCOLS)} benchmark protocols (loopfit bench run NAME)")
    for column in ("name", "published figure", "what", "trials"):
        table.add_column(column)
    for p in PROTOCOLS:
        table.add_row(p.name, p.source, p.summary, p.trials_option or "-")
    console.print(table)


def _bench_run_arguments(name: str, args: list[str]) -> list[str]:
    """The script's arguments for `bench run NAME`'s uniform options (the rest pass on)."""
    try:
        p = protocol(name)
    except KeyError as e:
        fail(str(e.args[0]))
    values: dict[str, object] = {"quick": False}
    extra: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        key, _, inline = arg.partition("=")
        if key in ("--trials", "--workers", "--out"):
            value = inline if inline else (args[i + 1] if i + 1 < len(args) else None)
            if value is None:
                fail(f"{key} needs a value")
            i += 1 if inline else 2
            try:
                values[key[2:]] = value if key == "--out" else int(value)
            except ValueError:
                fail(f"{key} must be an integer, got {value!r}")
            continue
        if arg == "--quick":
            values["quick"] = True
        elif key == "--ray":
            address = inline or (
                args[i + 1] if i + 1 < len(args) and not args[i + 1].startswith("-") else ""
            )
            if address and not inline:
                i += 1
            os.environ[EXECUTOR_ENV] = f"ray:{address}" if address else "ray"
        else:
            extra.append(arg)
        i += 1
    try:
        return script_arguments(p, extra=extra, **values)  # type: ignore[arg-type]
    except ValueError as e:
        fail(str(e))
    raise AssertionError  # unreachable
