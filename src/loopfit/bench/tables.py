"""Benchmark tables rendered from stored results, and docs/benchmarks.md kept in step with them.

Each benchmark script in ``bench/`` has a ``table`` function that turns its stored results
into Markdown (some via :mod:`loopfit.bench.nfq_tables`). :func:`results_table` renders a stored
``results.json`` with its script's own function; :func:`regenerate` rewrites every generated
block of a Markdown document,

    <!-- table: bench/results/nfq-pole-balancing/results.json -->
    | ... the table ... |
    <!-- /table -->

from the results it names, so the document and the data cannot disagree. ``loopfit bench
report`` rewrites docs/benchmarks.md; ``--check`` only says whether it is current (a test runs
the check).
"""

from __future__ import annotations

import json
import re
import runpy
from pathlib import Path
from typing import Any

from loopfit.bench.executors import find_bench_script

BLOCK = re.compile(r"(<!-- table: (?P<path>\S+) -->\n)(?P<body>.*?)(<!-- /table -->)", re.S)


def bench_module(name: str) -> dict | None:
    """The globals of ``bench/<name>.py`` where it can be found, else ``None``."""
    try:
        script = find_bench_script(name)
    except FileNotFoundError:
        return None
    return runpy.run_path(str(script), run_name="loopfit_bench_tables")


def bench_function(module: dict | None, name: str) -> Any:
    """``name`` from the script, or from :mod:`loopfit.bench.nfq_tables` for the scripts that run
    its iterative-table protocol (they import its ``main``)."""
    if module is None:
        return None
    if callable(module.get(name)):
        return module[name]
    from loopfit.bench import nfq_tables

    if module.get("main") is nfq_tables.main:
        return getattr(nfq_tables, name, None)
    return None


def script_table(module: dict | None, data: dict) -> str | None:
    """The benchmark script's own Markdown table of ``data``, where it takes these results.

    The scripts' ``table`` functions take the whole results or their list of trials, some
    with a second argument (the published rows, the episode count).
    """
    function = bench_function(module, "table")
    if function is None:
        return None
    firsts = [data, data.get("per_trial"), data.get("trials"), data.get("rows")]
    seconds = [(), (data.get("paper"),), (data.get("episodes"),), (data,)]
    for first in firsts:
        for rest in seconds:
            if first is None or any(r is None for r in rest):
                continue
            try:
                text = function(first, *rest)
            except Exception:  # a table of another shape: try the next arguments
                continue
            if isinstance(text, str) and "|" in text:
                return text
    return None


def results_table(results: str | Path) -> str:
    """The Markdown table of a stored ``results.json``, by its benchmark script."""
    results = Path(results)
    if not results.exists():
        raise FileNotFoundError(f"no stored results at {results}")
    data = json.loads(results.read_text())
    name = data.get("benchmark")
    if not name:
        raise ValueError(f"{results} names no benchmark (no 'benchmark' key)")
    text = script_table(bench_module(name), data)
    if text is None:
        raise ValueError(f"bench/{name.replace('-', '_')}.py renders no table of {results}")
    return text.strip()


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
