"""Scaling: one benchmark protocol run with 1, 2, ... workers, wall time and per-trial time.

Run with ``loopfit bench scaling [--protocol nfq-pole-balancing] [--trials 8]
[--workers-list 1,2]`` on an otherwise idle machine (other work on the cores distorts every
figure).

For each worker count K the protocol runs afresh (``loopfit bench run PROTOCOL --trials N
--workers K`` in a subprocess, into ``OUT/workers-K``, so no trial is reused) and the wall
time of the whole run is measured beside the mean wall time of one trial from the protocol's
stored results. Speed-up = wall(1) / wall(K); with independent trials it approaches K until the
cores run out. The per-trial time says what a larger machine or a Ray cluster would give:
about ``trials x per-trial time / cores`` plus start-up. ``OUT/results.json`` holds the rows and
``OUT/scaling.png`` the figure.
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


def run_protocol(protocol: str, trials: int, workers: int, out: Path, extra: list[str]) -> dict:
    """One fresh run of ``protocol`` on ``workers`` workers: wall time and per-trial times."""
    if out.exists():
        shutil.rmtree(out)
    command = [sys.executable, "-m", "loopfit.cli", "bench", "run", protocol]
    command += ["--trials", str(trials), f"--workers={workers}", "--out", str(out), *extra]
    env = {**os.environ, "LOOPFIT_PROGRESS": "0"}
    started = time.perf_counter()
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    results_files = sorted(out.parent.glob(out.name + "*/results.json"))  # --quick adds -quick
    per_trial = per_trial_seconds(json.loads(results_files[0].read_text())) if results_files else []
    return {
        "workers": workers,
        "wall_s": wall,
        "trials": trials,
        "per_trial_s_mean": float(np.mean(per_trial)) if per_trial else None,
        "per_trial_s": per_trial,
    }


def table(results: dict) -> str:
    rows = results["rows"]
    base = next((r["wall_s"] for r in rows if r["workers"] == 1), None)
    lines = [
        f"| workers | wall time [s] ({results['protocol']}, {rows[0]['trials']} trials) | "
        "speed-up | mean wall time per trial [s] |",
        "|---|---|---|---|",
    ]
    for r in rows:
        speedup = f"{base / r['wall_s']:.2f}x" if base else ""
        per = f"{r['per_trial_s_mean']:.1f}" if r["per_trial_s_mean"] is not None else ""
        lines.append(f"| {r['workers']} | {r['wall_s']:.1f} | {speedup} | {per} |")
    return "\n".join(lines)


def figure(results: dict, out: Path) -> Path:
    rows = results["rows"]
    workers = np.array([r["workers"] for r in rows])
    wall = np.array([r["wall_s"] for r in rows])
    fig, ax = _subplots(figsize=(6, 4), layout="constrained")
    ax.plot(workers, wall, "o-", label="measured")
    if 1 in workers:
        ideal = wall[workers == 1][0] / workers
        ax.plot(workers, ideal, "--", color="0.5", label="ideal (wall(1) / K)")
    ax.set_xlabel("worker processes K")
    ax.set_ylabel("wall time of the whole benchmark [s]")
    ax.set_xticks(workers)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"{results['protocol']}: {rows[0]['trials']} trials on {os.cpu_count()} cores")
    return save_figure(fig, out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--protocol", default="nfq-pole-balancing")
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--workers-list", default="1,2")
    parser.add_argument("--out", type=Path, default=default_out("scaling"))
    parser.add_argument("--quick", action="store_true", help="2 trials of a 2-episode run")
    args, extra = parser.parse_known_args()
    if args.quick:
        args.protocol, args.trials = "nfq-mountaincar", 2
        extra = ["--episodes", "2"]
        args.out = args.out.with_name(args.out.name + "-quick")
    counts = [int(k) for k in args.workers_list.split(",")]
    started = time.perf_counter()
    rows = [
        run_protocol(args.protocol, args.trials, k, args.out / f"workers-{k}", extra)
        for k in counts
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


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
