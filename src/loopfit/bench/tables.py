"""Benchmark tables rendered from the compact result files, and the docs kept in step with them.

Every protocol's script module (:mod:`loopfit.bench.scripts`) has a ``render(results)`` that
turns its stored results into Markdown. :func:`results_table` renders a compact file
(``bench/results/<set>.json``, :mod:`loopfit.bench.store`) or a run's ``results.json`` with
the renderer of the benchmark it names; :func:`regenerate` rewrites every generated block of
a Markdown document,

    <!-- table: bench/results/nfq-pole-balancing.json -->
    | ... the table ... |
    <!-- /table -->

from the results it names, so the document and the data cannot disagree. Only installed code
runs: no script is looked up in the working folder. ``loopfit bench report`` rewrites every
page of ``docs/`` with such blocks; ``--check`` only says whether they are current (a test
runs the check).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from loopfit.bench.protocols import protocol

BLOCK = re.compile(r"(<!-- table: (?P<path>\S+) -->\n)(?P<body>.*?)(<!-- /table -->)", re.S)


def script_module(name: str) -> ModuleType:
    """The script module of the registered benchmark ``name`` (a clear error otherwise)."""
    try:
        return protocol(name).load()
    except KeyError as e:
        raise ValueError(str(e.args[0])) from None


def renderer(name: str, function: str = "render") -> Callable | None:
    """The benchmark's ``render`` (or another named function, ``published_comparison``), if
    its script has one."""
    found = getattr(script_module(name), function, None)
    return found if callable(found) else None


def read_results(results: str | Path) -> dict:
    """A stored results file (compact or a run's results.json) that names its benchmark."""
    results = Path(results)
    if not results.exists():
        raise FileNotFoundError(f"no stored results at {results}")
    data = json.loads(results.read_text())
    if not isinstance(data, dict) or not data.get("benchmark"):
        raise ValueError(f"{results} names no benchmark (no 'benchmark' key)")
    return data


def table_of(data: dict) -> str:
    """The Markdown table of stored results ``data``, by its benchmark's renderer."""
    name = data["benchmark"]
    function = renderer(name)
    if function is None:
        raise ValueError(f"benchmark {name!r} renders no table")
    return function(data).strip()


def results_table(results: str | Path) -> str:
    """The Markdown table of a stored results file, by its benchmark's renderer."""
    return table_of(read_results(results))


def regenerate(text: str, root: str | Path = ".") -> str:
    """``text`` with every generated block's table rendered afresh from its results."""
    root = Path(root)

    def render(match: re.Match) -> str:
        body = results_table(root / match["path"])
        return f"{match.group(1)}{body}\n{match.group(4)}"

    return BLOCK.sub(render, text)


def blocks(text: str) -> list[str]:
    """The results paths of the generated blocks in ``text``."""
    return [m["path"] for m in BLOCK.finditer(text)]


def update(doc: str | Path, root: str | Path = ".", check: bool = False) -> bool:
    """Rewrite ``doc``'s generated blocks (or, with ``check``, only compare); True if stale."""
    doc = Path(doc)
    text = doc.read_text()
    fresh = regenerate(text, root)
    if fresh != text and not check:
        doc.write_text(fresh)
    return fresh != text


def documents(folder: str | Path = "docs") -> list[Path]:
    """The Markdown pages of ``folder`` (and below) that hold generated blocks, and the
    README.md beside ``folder`` if it holds some."""
    folder = Path(folder)
    pages = sorted(p for p in folder.rglob("*.md") if blocks(p.read_text()))
    readme = folder.parent / "README.md"
    if readme.exists() and blocks(readme.read_text()):
        pages.append(readme)
    return pages
