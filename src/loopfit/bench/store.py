"""The results store, where benchmark runs write their trials, and the compact result files.

A benchmark run makes much more than its table needs: one folder per trial (summary,
metrics, configuration, networks, transitions), the run's full ``results.json``, figures.
All of it goes to the *store*, a folder outside the repository's tracked files:

- ``$LOOPFIT_RESULTS`` when set (``loopfit bench run NAME --store DIR`` sets it for the run),
- else ``bench/store/`` under the working folder (git-ignored).

A *results set* is one folder directly in the store, ``<store>/<set>/``: a protocol's
default ``--out`` is ``<store>/<protocol name>``, a variant names its own
(``--out <store>/nfq-mountaincar-g098``). When a run of a results set finishes it also writes
the set's *compact file* ``bench/results/<set>.json`` under the working folder: a copy of
the run's ``results.json`` (the benchmark's name, date, settings, machine, wall time, each
trial's figures and the failed trials; no files of the trials). The compact files are what
git keeps and what ``loopfit bench report`` renders the documentation's tables from; a run
whose ``--out`` lies elsewhere (a test, a scratch folder) writes none, and
``loopfit bench compact FOLDER`` makes one from any finished run's folder.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

STORE_ENV = "LOOPFIT_RESULTS"
"""The environment variable naming the store folder."""
DEFAULT_STORE = Path("bench") / "store"
"""The store without ``$LOOPFIT_RESULTS``: relative to the working folder, git-ignored."""
COMPACT_DIR = Path("bench") / "results"
"""Where the compact files go, relative to the working folder (tracked in git)."""
RESULTS_FILE = "results.json"
"""A run's complete results, in its folder in the store."""


def store_root() -> Path:
    """The store folder: ``$LOOPFIT_RESULTS``, else ``bench/store`` (not created here)."""
    return Path(os.environ.get(STORE_ENV) or DEFAULT_STORE)


def default_out(name: str) -> Path:
    """A protocol's default output folder, the results set ``name`` in the store."""
    return store_root() / name


def is_results_set(out: str | Path) -> bool:
    """Whether ``out`` is a folder directly in the store (its runs write a compact file)."""
    return Path(out).resolve().parent == store_root().resolve()


def compact_path(out: str | Path, compact_dir: str | Path = COMPACT_DIR) -> Path:
    """The compact file of the run folder ``out``: ``bench/results/<folder name>.json``."""
    return Path(compact_dir) / f"{Path(out).name}.json"


def write_compact(out: str | Path, compact_dir: str | Path = COMPACT_DIR) -> Path:
    """Write the compact file of the finished run in ``out`` (its results.json); its path."""
    source = Path(out) / RESULTS_FILE
    if not source.exists():
        raise FileNotFoundError(f"no {RESULTS_FILE} in {out}: the run has not finished")
    data = json.loads(source.read_text())
    if not isinstance(data, dict) or not data.get("benchmark"):
        raise ValueError(f"{source} names no benchmark (no 'benchmark' key)")
    target = compact_path(out, compact_dir)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float))
    os.replace(tmp, target)
    return target


def publish(out: str | Path) -> Path | None:
    """The compact file of a finished run of a results set, written; ``None`` elsewhere."""
    if not is_results_set(out):
        return None
    target = write_compact(out)
    print(f"compact file: {target}", flush=True)
    return target
