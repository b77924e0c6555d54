"""`loopfit bench`: list, run, compact and report the benchmark protocols.

A protocol runs by import (:mod:`loopfit.bench.scripts`), never from a file found in the
working folder; only an explicit path (``loopfit bench run path/to/script.py``) runs a file.
Its trials go to the results store (:mod:`loopfit.bench.store`), its compact file to
``bench/results/<name>.json``; the documents' tables are rendered from the compact files.
"""

from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from loopfit.bench.executors import EXECUTOR_ENV
from loopfit.bench.protocols import PROTOCOLS, protocol, script_arguments
from loopfit.bench.store import COMPACT_DIR, STORE_ENV, write_compact
from loopfit.bench.tables import blocks, documents, update
from loopfit.cli.common import console, fail


def bench_command(
    ctx: typer.Context,
    name: Annotated[
        str,
        typer.Argument(help="list, run NAME, report, compact, or a benchmark's NAME (its options)"),
    ],
) -> None:
    """Benchmarks: `bench list`, `bench run NAME [--trials N] [--workers K] [--out DIR]
    [--store DIR] [--quick] [--ray [ADDRESS]]`, `bench report [--check] [DOC ...]` (the
    generated tables of docs/*.md from the compact results), `bench compact FOLDER ...` (a
    finished run's compact file in bench/results/), or `bench NAME ...` with the script's own
    options. `bench run path/to/script.py ...` runs that file."""
    if name == "list":
        _bench_list()
        return
    args = _take_store(list(ctx.args))
    if name == "report":
        _bench_report(args)
        return
    if name == "compact":
        _bench_compact(args)
        return
    if name == "run":
        if not args or args[0].startswith("-"):
            fail("bench run needs a benchmark name; `loopfit bench list` names them")
        if args[0].endswith(".py"):
            _run_file(Path(args[0]), args[1:])
            return
        name, args = args[0], _bench_run_arguments(args[0], args[1:])
    elif name.endswith(".py"):
        _run_file(Path(name), args)
        return
    try:
        p = protocol(name)
    except KeyError as e:
        fail(str(e.args[0]))
    sys.argv = [f"loopfit bench {name}", *args]
    os.environ.setdefault("PYTHONHASHSEED", "0")
    p.load().main()


def _take_store(args: list[str]) -> list[str]:
    """``args`` without ``--store DIR``, which becomes ``$LOOPFIT_RESULTS`` for the run."""
    rest: list[str] = []
    i = 0
    while i < len(args):
        key, _, inline = args[i].partition("=")
        if key == "--store":
            value = inline or (args[i + 1] if i + 1 < len(args) else "")
            if not value or value.startswith("-"):
                fail("--store needs a folder")
            os.environ[STORE_ENV] = value
            i += 1 if inline else 2
            continue
        rest.append(args[i])
        i += 1
    return rest


def _run_file(script: Path, args: list[str]) -> None:
    """An explicitly named script file, run as ``__main__``."""
    if not script.is_file():
        fail(f"no script {script}")
    sys.argv = [str(script), *args]
    os.environ.setdefault("PYTHONHASHSEED", "0")
    runpy.run_path(str(script), run_name="__main__")


def _bench_compact(args: list[str]) -> None:
    """`bench compact [--to DIR] FOLDER ...`: each finished run's compact file."""
    to = COMPACT_DIR
    folders: list[str] = []
    i = 0
    while i < len(args):
        key, _, inline = args[i].partition("=")
        if key == "--to":
            value = inline or (args[i + 1] if i + 1 < len(args) else "")
            if not value:
                fail("--to needs a folder")
            to = Path(value)
            i += 1 if inline else 2
            continue
        if key.startswith("-"):
            fail(f"bench compact takes [--to DIR] FOLDER ..., got {args[i]}")
        folders.append(args[i])
        i += 1
    if not folders:
        fail("bench compact needs the folders of finished runs (each with results.json)")
    for folder in folders:
        try:
            target = write_compact(folder, to)
        except (FileNotFoundError, ValueError) as e:
            fail(str(e))
        console.print(f"{folder} -> {target}")


def _bench_report(args: list[str]) -> None:
    """`bench report [--check] [DOC ...]`: regenerate the documents' tables from the stored
    results (default: every page of docs/ with generated tables)."""
    check = "--check" in args
    rest = [a for a in args if a != "--check"]
    if any(a.startswith("-") for a in rest):
        fail(f"bench report takes [--check] [DOC ...], got {' '.join(args)}")
    docs = [Path(a) for a in rest] or documents("docs")
    if not docs:
        fail("no document with generated tables in docs/; name one: bench report DOC")
    stale_docs = []
    for doc in docs:
        if not doc.exists():
            fail(f"no document {doc}")
        try:
            stale = update(doc, check=check)
        except (FileNotFoundError, ValueError) as e:
            fail(f"{doc}: {e}")
        n = len(blocks(doc.read_text()))
        if check:
            if stale:
                stale_docs.append(doc)
                console.print(
                    f"{doc}: tables differ from the stored results; run loopfit bench report"
                )
            else:
                console.print(f"{doc}: all {n} generated tables match the stored results")
        else:
            console.print(f"{doc}: {n} tables " + ("rewritten" if stale else "already current"))
    if stale_docs:
        raise typer.Exit(1)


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
