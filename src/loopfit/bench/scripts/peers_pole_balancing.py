"""NFQ 2005 Table 1's datasets beside d3rlpy's NFQ and DQN: pole balancing offline, one run.

Run with ``loopfit bench peers-pole-balancing [--repetitions 10] [--budgets 50,100,200]
[--workers 2]`` (builds ``.venv-peers/d3rlpy`` on first use; then ``--report-only``).

Protocol: repetition r and budget b give the same random episodes as ``nfq-pole-balancing``
(:func:`loopfit.bench.executors.random_episodes`, the Table 1 training data); every learner fits
the same transitions offline and its greedy policy runs in loopfit on the task's 1000 test
starts for 3000 cycles (all of them, so the table can say how many fail). Learners:

- ``loopfit-nfq``: Table 1's NFQ (3-5-5-1 sigmoid, 20 iterations of 300 Rprop epochs, fresh
  weights before every iteration), the final policy; ``loopfit-nfq-20-20`` the same with a
  20-20 sigmoid trunk (:data:`HIDDEN`);
- ``d3rlpy-nfq`` and ``d3rlpy-dqn`` (d3rlpy 2.8.1 in its own environment,
  :mod:`loopfit.peers.env`): d3rlpy's defaults (256-256 ReLU Q network, Adam at 6.25e-5,
  minibatch 32) with the task's gamma 0.95, its StandardObservationScaler, ``--peer-steps``
  gradient steps (default 5000) and, for DQN, a target update every 1000 steps (d3rlpy's
  default 8000 would never update within that budget).

Wall time is measured for each fit in the same run on the same machine (the worker times its
own fit; process start and data transfer are not in it). Each trial's record lands beside the
results, so an interrupted run resumes with the trials it lacks.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from loopfit.bench.executors import (
    finished_records,
    random_episodes,
    read_json,
    recorded,
    run_parallel,
    write_results,
)
from loopfit.bench.scripts import nfq_pole_balancing
from loopfit.bench.store import default_out
from loopfit.learn import NFQ, NFQConfig, RpropConfig
from loopfit.metrics import evaluate
from loopfit.peers.env import (
    PeerController,
    PeerPolicy,
    peer_environment,
    prepare_or_skip,
    write_peer_dataset,
)
from loopfit.tasks import make_task

if TYPE_CHECKING:
    from loopfit.control.base import Controller
    from loopfit.data.transitions import Transitions
    from loopfit.tasks.base import Task

LEARNERS = ("loopfit-nfq", "loopfit-nfq-20-20", "d3rlpy-nfq", "d3rlpy-dqn")
HIDDEN = {"loopfit-nfq": (5, 5), "loopfit-nfq-20-20": (20, 20)}
"""loopfit's networks: Table 1's 3-5-5-1, and the 20-20 sigmoid trunk of the double cart-pole
and swing-up settings (the pilot that chose it is in docs/notebook.md)."""
PEER_SETTINGS = {
    "d3rlpy-nfq": {"algorithm": "nfq"},
    "d3rlpy-dqn": {"algorithm": "dqn", "target_update_interval": 1000},
}
TASK = "pole-balance"
OF = 400  # Table 1's largest budget: the starts of every budget are the first of 400


def _fit_ours(
    who: str, data: Transitions, task: Task, repetition: int, iterations: int
) -> Controller:
    nfq = NFQ(
        task,
        NFQConfig(hidden=HIDDEN[who], rprop=RpropConfig(epochs=300), reinitialise=True),
        seed=repetition,
    )
    nfq.iterate(data, iterations)
    return nfq.controller()


def _record_file(who: str, repetition: int, episodes: int, out: str) -> Path:
    return Path(out) / f"{who}-r{repetition:02d}-e{episodes:03d}" / "record.json"


def run_trial(
    who: str, repetition: int, episodes: int, out: str, iterations: int, peer_steps: int
) -> dict:
    """One learner on repetition ``repetition``'s ``episodes`` random episodes, tested."""
    run_dir = _record_file(who, repetition, episodes, out).parent
    run_dir.mkdir(parents=True, exist_ok=True)

    def compute() -> dict:
        started = time.perf_counter()
        task = make_task(TASK)
        data = random_episodes(task, repetition, episodes, of=OF)
        starts = task.test_start_states()
        record = {"who": who, "repetition": repetition, "episodes": episodes}
        if who in HIDDEN:
            fit_started = time.perf_counter()
            controller = _fit_ours(who, data, task, repetition, iterations)
            record["fit_s"] = time.perf_counter() - fit_started
            ev = evaluate(task, controller, starts, stop_on_failure=False)
        else:
            env = peer_environment("d3rlpy")
            dataset = write_peer_dataset(
                run_dir / "dataset.npz", data, len(task.actions), task.gamma, task.failure_cost
            )
            settings = {**PEER_SETTINGS[who], "n_steps": peer_steps, "seed": repetition}
            with PeerPolicy(
                env.python(), env.worker, dataset, settings, run_dir / "worker.log"
            ) as p:
                record["fit_s"] = p.info["fit_s"]
                record["versions"] = p.info["versions"]
                ev = evaluate(task, PeerController(p, task.actions), starts, stop_on_failure=False)
            dataset.unlink()
        record.update(
            transitions=len(data),
            success=bool(ev.success),
            failing_starts=int(ev.failures),
            wall_s=time.perf_counter() - started,
        )
        return record

    return recorded(run_dir / "record.json", episodes, compute)


def _paper() -> dict[int, int]:
    """NFQ 2005 Table 1's successes of 50 per budget, from the Table 1 script itself."""
    return nfq_pole_balancing.PAPER


def table(results: dict) -> str:
    """The stored results as Markdown: per learner and budget, successes and failing starts."""
    records, budgets, paper = results.get("trials", []), results.get("budgets", []), _paper()
    lines = [
        "| learner | "
        + " | ".join(f"{b} episodes: successful trials / failing starts (median)" for b in budgets)
        + " | fit wall time per trial [s] |",
        "|---|" + "---|" * (len(budgets) + 1),
        "| NFQ 2005 (paper, of 50) | "
        + " | ".join(f"{2 * paper[b]}%" if b in paper else "" for b in budgets)
        + " | |",
    ]
    for who in [w for w in LEARNERS if any(r["who"] == w for r in records)]:
        cells = []
        for b in budgets:
            rows = [r for r in records if r["who"] == who and r["episodes"] == b]
            if rows:
                ok = sum(r["success"] for r in rows)
                median = np.median([r["failing_starts"] for r in rows])
                cells.append(f"{ok}/{len(rows)} ({100 * ok / len(rows):.0f}%) / {median:.0f}")
            else:
                cells.append("")
        fit = np.mean([r["fit_s"] for r in records if r["who"] == who])
        lines.append(f"| {who} | " + " | ".join(cells) + f" | {fit:.1f} |")
    return "\n".join(lines)


def published_comparison(results: dict) -> tuple[list[dict], str]:
    """Per learner and budget, the share of successful trials beside the paper's NFQ."""
    paper = _paper()
    rows = []
    records = results.get("trials", [])
    for who in [w for w in LEARNERS if any(r["who"] == w for r in records)]:
        for b in results.get("budgets", []):
            done = [r for r in records if r["who"] == who and r["episodes"] == b]
            if done and b in paper:
                rows.append(
                    {
                        "label": f"{who}, {b} episodes",
                        "ours": 100.0 * sum(r["success"] for r in done) / len(done),
                        "published": 2.0 * paper[b],
                        "lower_is_better": False,
                        "source": "loopfit" if who.startswith("loopfit") else "d3rlpy (peer)",
                    }
                )
    return rows, "successful trials [%]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repetitions", type=int, default=10)
    parser.add_argument("--budgets", default="50,100,200", help="random training episodes")
    parser.add_argument("--learners", default=",".join(LEARNERS))
    parser.add_argument("--iterations", type=int, default=20, help="loopfit NFQ iterations")
    parser.add_argument("--peer-steps", type=int, default=5000, help="d3rlpy gradient steps")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=default_out("peers-pole-balancing"))
    parser.add_argument("--quick", action="store_true", help="1 repetition, 50 episodes")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    learners = [w for w in args.learners.split(",") if w]
    unknown = sorted(set(learners) - set(LEARNERS))
    if unknown:
        parser.error(f"unknown learners {unknown}; known: {', '.join(LEARNERS)}")
    budgets = [int(b) for b in args.budgets.split(",") if b]
    if args.quick:
        args.repetitions, budgets, args.iterations, args.peer_steps = 1, [50], 3, 200
        args.out = args.out.with_name(args.out.name + "-quick")
    if min([args.repetitions, args.iterations, args.peer_steps, args.workers, *budgets]) < 1:
        parser.error("--repetitions, --budgets, --iterations, --peer-steps, --workers: >= 1")

    peers = [] if args.report_only else [w for w in learners if w.startswith("d3rlpy")]
    skipped = prepare_or_skip("d3rlpy", peers, args.quick)
    learners = [w for w in learners if w not in skipped]
    started = time.perf_counter()
    jobs = [
        ((who, r, b), (who, r, b, str(args.out), args.iterations, args.peer_steps))
        for b in budgets
        for r in range(args.repetitions)
        for who in learners
    ]
    if args.report_only:
        records = finished_records(jobs, lambda *job: _record_file(*job[:4]))
    else:
        records = run_parallel(run_trial, jobs, args.workers)
    settings = {
        "repetitions": args.repetitions,
        "budgets": budgets,
        "learners": learners,
        "iterations": args.iterations,
        "peer_steps": args.peer_steps,
        "peer_settings": PEER_SETTINGS,
        "skipped": skipped,
        "workers": args.workers,
    }
    trials = write_results(
        args.out, "peers-pole-balancing", settings, records, started, report_only=args.report_only
    )
    for error in (r for r in records if "error" in r):
        print(f"{error['key']}: FAILED {error['error']}")
    for who, why in skipped.items():
        print(f"{who}: skipped ({why})")
    if trials:
        print(table(read_json(args.out / "results.json")))


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
