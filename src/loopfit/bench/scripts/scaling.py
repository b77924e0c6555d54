"""Scaling: trials per hour against the lockstep batch size K and against worker processes.

Run with ``loopfit bench scaling [--protocol nfq-cartpole-regulator] [--trials 32]
[--batch-list 1,2,4,8,16,32] [--workers-list 1,2] [PROTOCOL OPTIONS ...]`` on an otherwise
idle machine (other work on the cores distorts every figure); options the script does not know
go to the protocol (``--episodes 20 --config FILE``).

Every configuration runs the protocol afresh (``loopfit bench run PROTOCOL --trials N
--workers W --batch K`` in a subprocess, into ``OUT/w<W>-k<K>``, so no trial is reused) and
its wall time gives trials per hour. The batch sweep runs on one worker, K = each of
``--batch-list`` (the trials advanced together in one process,
:func:`~loopfit.experiment.lockstep.learn_many`); the worker sweep gives each of
``--workers-list`` workers one batch (K = trials / W). With independent trials the worker
speed-up approaches W until the cores run out; the batch gain is what one core does more.
``OUT/results.json`` holds the rows and ``OUT/scaling.png`` the figure. Protocols without
``--batch`` (an older results file) are rows with ``batch`` 1.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import write_json
from loopfit.bench.store import default_out, publish
from loopfit.experiment.rundir import environment_info
from loopfit.report.figures import _subplots, save_figure


def per_trial_seconds(results: dict) -> list[float]:
    """The wall time of each trial as a protocol stores it (``trial_wall_s`` or per trial)."""
    if results.get("trial_wall_s"):
        return [float(w) for w in results["trial_wall_s"]]
    trials = results.get("per_trial") or results.get("trials") or []
    return [float(t["wall_s"]) for t in trials if isinstance(t, dict) and "wall_s" in t]


def run_protocol(
    protocol: str, trials: int, workers: int, batch: int, out: Path, extra: list[str]
) -> dict:
    """One fresh run of ``protocol``: ``trials`` trials on ``workers`` workers in lockstep
    batches of ``batch``; its wall time, trials per hour and the stored per-trial times."""
    if out.exists():
        shutil.rmtree(out)
    command = [sys.executable, "-m", "loopfit.cli", "bench", "run", protocol]
    command += ["--trials", str(trials), f"--workers={workers}", f"--batch={batch}"]
    command += ["--out", str(out), *extra]
    env = {**os.environ, "LOOPFIT_PROGRESS": "0"}
    started = time.perf_counter()
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    results_files = sorted(out.parent.glob(out.name + "*/results.json"))  # --quick adds -quick
    per_trial = per_trial_seconds(json.loads(results_files[0].read_text())) if results_files else []
    return {
        "workers": workers,
        "batch": batch,
        "wall_s": wall,
        "trials": trials,
        "trials_per_hour": 3600.0 * trials / wall,
        "per_trial_s_mean": float(np.mean(per_trial)) if per_trial else None,
        "per_trial_s": per_trial,
    }


def configurations(trials: int, batches: list[int], workers: list[int]) -> list[tuple[int, int]]:
    """(workers, batch) pairs: the batch sweep on one worker, then one batch per worker."""
    pairs = [(1, k) for k in batches]
    pairs += [(w, -(-trials // w)) for w in workers]
    return list(dict.fromkeys(pairs))


def table(results: dict) -> str:
    rows = results["rows"]
    base = next((r["wall_s"] for r in rows if (r["workers"], r.get("batch", 1)) == (1, 1)), None)
    lines = [
        f"| workers | lockstep batch K | wall time [s] ({results['protocol']}, "
        f"{rows[0]['trials']} trials) | trials per hour | speed-up over 1 worker, K = 1 |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        speedup = f"{base / r['wall_s']:.2f}x" if base else ""
        per_hour = r.get("trials_per_hour", 3600.0 * r["trials"] / r["wall_s"])
        lines.append(
            f"| {r['workers']} | {r.get('batch', 1)} | {r['wall_s']:.1f} | {per_hour:,.0f} | "
            f"{speedup} |"
        )
    return "\n".join(lines)


def figure(results: dict, out: Path) -> Path:
    """Trials per hour against K on one worker, and against the workers (one batch each)."""
    rows = results["rows"]
    fig, (by_batch, by_workers) = _subplots(1, 2, figsize=(10, 4), layout="constrained")
    sweeps = (
        (by_batch, [r for r in rows if r["workers"] == 1], "batch", "lockstep batch K (1 worker)"),
        (by_workers, _one_batch_per_worker(rows), "workers", "worker processes (one batch each)"),
    )
    for ax, chosen, key, label in sweeps:
        x = np.array([r.get(key, 1) for r in chosen])
        per_hour = np.array([3600.0 * r["trials"] / r["wall_s"] for r in chosen])
        ax.plot(x, per_hour, "o-", label="measured")
        if len(x) and x.min() == 1 and key == "workers":
            ax.plot(x, per_hour[x == 1][0] * x, "--", color="0.5", label="ideal (W x one worker)")
        ax.set_xscale("log", base=2)
        ax.set_xticks(x, [str(v) for v in x])
        ax.set_xlabel(label)
        ax.set_ylabel("trials per hour")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"{results['protocol']}: {rows[0]['trials']} trials on {results['cores']} cores")
    return save_figure(fig, out)


def _one_batch_per_worker(rows: list[dict]) -> list[dict]:
    """The rows whose workers each ran one batch of the trials (an older file: every row)."""
    if not any("batch" in r for r in rows):
        return rows
    return [r for r in rows if r["batch"] == -(-r["trials"] // r["workers"])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--protocol", default="nfq-cartpole-regulator")
    parser.add_argument("--trials", type=int, default=32)
    parser.add_argument("--batch-list", default="1,2,4,8,16,32")
    parser.add_argument("--workers-list", default="1,2")
    parser.add_argument("--out", type=Path, default=default_out("scaling"))
    parser.add_argument("--quick", action="store_true", help="2 trials of a 2-episode run")
    args, extra = parser.parse_known_args()
    if args.quick:
        args.protocol, args.trials, args.batch_list = "nfq-mountaincar", 2, "1,2"
        extra = ["--episodes", "2"]
        args.out = args.out.with_name(args.out.name + "-quick")
    batches = _counts(parser, "--batch-list", args.batch_list)
    workers = _counts(parser, "--workers-list", args.workers_list)
    started = time.perf_counter()
    rows = [
        run_protocol(args.protocol, args.trials, w, k, args.out / f"w{w}-k{k}", extra)
        for w, k in configurations(args.trials, batches, workers)
    ]
    results = {
        "benchmark": "scaling",
        "date": time.strftime("%Y-%m-%d"),
        "protocol": args.protocol,
        "extra_arguments": extra,
        "cores": os.cpu_count(),
        "environment": environment_info(),
        "wall_s": time.perf_counter() - started,
        "rows": rows,
    }
    write_json(args.out / "results.json", results)
    publish(args.out)
    figure(results, args.out / "scaling")
    print(table(results))


def _counts(parser: argparse.ArgumentParser, option: str, text: str) -> list[int]:
    """A comma-separated list of positive integers, or a one-line error naming ``option``."""
    try:
        counts = [int(k) for k in text.split(",")]
    except ValueError:
        counts = []
    if not counts or min(counts) < 1:
        parser.error(f"{option} must be positive integers separated by commas, got {text!r}")
    return counts


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
