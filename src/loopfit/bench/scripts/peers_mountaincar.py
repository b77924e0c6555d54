"""NFQ 2005 Table 2's mountain car beside MushroomRL's FQI with extra trees, in one run.

Run with ``loopfit bench peers-mountaincar [--trials 3] [--episodes 100] [--workers 2]``
(builds ``.venv-peers/mushroom`` on first use; then ``--report-only``).

Protocol: the iterative-table protocol of ``nfq-mountaincar`` for both learners: training
episodes of at most 50 cycles from the task's training starts, the learner refitted on all
data after every episode, the greedy policy tested on the task's 1000 starts after every fit
(successful when none fails and all reach p >= 0.7 m; cost = mean cycles to the goal).

- ``loopfit-nfq``: the recorded Table 2 setting (``bench/configs/nfq-mountaincar.yaml``: two
  NFQ iterations per episode from fresh weights, hint-to-goal), run by
  :func:`loopfit.bench.nfq_tables.run_trials`;
- ``mushroom-fqi``: MushroomRL 1.10.2's FQI (Ernst et al. 2005) with one extra-trees ensemble
  per action (50 trees, min_samples_split 5, min_samples_leaf 2: MushroomRL's car-on-hill
  example) and ``--fqi-iterations`` iterations (default 50: the task's gamma is 1, so the
  horizon FQI sees is its iteration count), refitted from scratch on all data after every
  episode; its first episode uses random actions (there is nothing to be greedy about yet),
  the following ones its greedy policy (as NFQ's). It runs in its own environment
  (:mod:`loopfit.peers.env`); the policy is evaluated in loopfit on the same test starts.

Wall time per trial is measured in the same run on the same machine.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import (
    finished_records,
    read_json,
    recorded,
    run_parallel,
    write_results,
)
from loopfit.bench.nfq_tables import run_trials as table_trials
from loopfit.bench.scripts import nfq_mountaincar
from loopfit.bench.store import default_out
from loopfit.control import RandomController
from loopfit.data.transitions import Transitions
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate
from loopfit.peers.env import (
    PeerController,
    PeerPolicy,
    peer_environment,
    prepare_or_skip,
    write_peer_dataset,
)
from loopfit.tasks import make_task

LEARNERS = ("loopfit-nfq", "mushroom-fqi")
TASK = "mountaincar"
PAPER = {"first_episodes": 70.95, "best_cost": 28.7}  # NFQ 2005 Table 2


def _run_fqi(seed: int, episodes: int, run_dir: Path, fqi_iterations: int) -> dict:
    task = make_task(TASK)
    env = peer_environment("mushroom")
    rng = np.random.default_rng(seed)
    starts = task.test_start_states()
    settings = {"n_iterations": fqi_iterations, "seed": seed}
    dataset = run_dir / "dataset.npz"
    parts: list[Transitions] = []
    history: list[dict] = []
    policy = None
    fit_s = 0.0
    try:
        for episode in range(1, episodes + 1):
            controller = (
                RandomController(task.actions, rng)
                if policy is None
                else PeerController(policy, task.actions)
            )
            start = task.sample_train_starts(rng, 1)
            new = run_episodes(task, controller, start, task.train_cycles, rng=rng).transitions
            parts.append(dataclasses.replace(new, episode=np.full(len(new), episode)))
            data = Transitions.concat(parts)
            write_peer_dataset(dataset, data, len(task.actions), task.gamma, task.failure_cost)
            if policy is None:
                policy = PeerPolicy(env.python(), env.worker, dataset, settings, run_dir / "log")
            else:
                policy.refit(dataset)
            fit_s += policy.info["fit_s"]
            ev = evaluate(task, PeerController(policy, task.actions), starts, stop_on_failure=True)
            history.append(
                {
                    "episode": episode,
                    "cycles": len(data),
                    "success": bool(ev.success),
                    "cost": float(ev.mean_cycles_outside_goal),
                }
            )
        versions = policy.info["versions"] if policy else {}
    finally:
        if policy is not None:
            policy.close()
        dataset.unlink(missing_ok=True)
    successes = [h for h in history if h["success"]]
    best = min(successes, key=lambda h: h["cost"]) if successes else None
    return {
        "first_success": successes[0] if successes else None,
        "best": best,
        "fit_s": fit_s,
        "versions": versions,
        "history": history,
    }


def _run_nfq(seed: int, episodes: int, run_dir: Path) -> dict:
    overrides = copy.deepcopy(nfq_mountaincar.SETTING)
    summary = table_trials(TASK, [seed], episodes, str(run_dir), overrides)["trials"][0]["summary"]

    def point(record: dict | None) -> dict | None:
        if not record:
            return None
        return {"episode": record["episode"], "cycles": record["cycles"], "cost": record["cost"]}

    return {"first_success": point(summary["first_success"]), "best": point(summary["best"])}


def _record_file(who: str, seed: int, episodes: int, out: str) -> Path:
    return Path(out) / f"{who}-s{seed:02d}" / "record.json"


def run_trial(who: str, seed: int, episodes: int, out: str, fqi_iterations: int) -> dict:
    """One learner, one seed, ``episodes`` iterative episodes; its record (resumable)."""
    run_dir = _record_file(who, seed, episodes, out).parent
    run_dir.mkdir(parents=True, exist_ok=True)

    def compute() -> dict:
        started = time.perf_counter()
        if who == "mushroom-fqi":
            result = _run_fqi(seed, episodes, run_dir, fqi_iterations)
        else:
            result = _run_nfq(seed, episodes, run_dir)
        return {
            "who": who,
            "seed": seed,
            "episodes": episodes,
            **result,
            "wall_s": time.perf_counter() - started,
        }

    return recorded(run_dir / "record.json", episodes, compute)


def table(results: dict) -> str:
    """Per learner: successful trials, first success and best cost, beside NFQ 2005."""
    records = results.get("trials", [])
    lines = [
        "| learner | successful trials | first success: episodes mean (min-max) | "
        "best policy: cost mean (min) | wall time per trial [s] |",
        "|---|---|---|---|---|",
        f"| NFQ 2005 (paper, 500 episodes) | 20/20 | {PAPER['first_episodes']} (10-243) | "
        f"{PAPER['best_cost']} | |",
    ]
    for who in [w for w in LEARNERS if any(r["who"] == w for r in records)]:
        rows = [r for r in records if r["who"] == who]
        firsts = [r["first_success"]["episode"] for r in rows if r["first_success"]]
        bests = [r["best"]["cost"] for r in rows if r["best"]]
        first = f"{np.mean(firsts):.1f} ({min(firsts)}-{max(firsts)})" if firsts else "none"
        best = f"{np.mean(bests):.1f} ({min(bests):.1f})" if bests else "none"
        wall = np.mean([r["wall_s"] for r in rows])
        lines.append(
            f"| {who} ({rows[0]['episodes']} episodes) | {len(firsts)}/{len(rows)} | {first} | "
            f"{best} | {wall:.0f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--learners", default=",".join(LEARNERS))
    parser.add_argument("--fqi-iterations", type=int, default=50)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=default_out("peers-mountaincar"))
    parser.add_argument("--quick", action="store_true", help="1 trial, 3 episodes")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    learners = [w for w in args.learners.split(",") if w]
    unknown = sorted(set(learners) - set(LEARNERS))
    if unknown:
        parser.error(f"unknown learners {unknown}; known: {', '.join(LEARNERS)}")
    if args.quick:
        args.trials, args.episodes, args.fqi_iterations = 1, 3, 3
        args.out = args.out.with_name(args.out.name + "-quick")
    if min(args.trials, args.episodes, args.fqi_iterations, args.workers) < 1:
        parser.error("--trials, --episodes, --fqi-iterations and --workers must be >= 1")

    peers = [] if args.report_only else [w for w in learners if w == "mushroom-fqi"]
    skipped = prepare_or_skip("mushroom", peers, args.quick)
    learners = [w for w in learners if w not in skipped]
    started = time.perf_counter()
    jobs = [
        ((who, s), (who, s, args.episodes, str(args.out), args.fqi_iterations))
        for s in range(args.trials)
        for who in learners
    ]
    if args.report_only:
        records = finished_records(jobs, lambda *job: _record_file(*job[:4]))
    else:
        records = run_parallel(run_trial, jobs, args.workers)
    settings = {
        "trials": args.trials,
        "episodes": args.episodes,
        "learners": learners,
        "fqi_iterations": args.fqi_iterations,
        "skipped": skipped,
        "workers": args.workers,
    }
    trials = write_results(
        args.out, "peers-mountaincar", settings, records, started, report_only=args.report_only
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
