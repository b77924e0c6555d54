"""The quadrotor altitude thesis' REINFORCE on the 200-step cart-pole, with and without
return normalisation.

Run with ``loopfit bench online-reinforce-cartpole [--seeds 3] [--episodes 2000] [--workers 2]``
(then ``--report-only``); ``--quick`` for a smoke test. Protocol (the thesis, sect. 3.2;
issue 6): task ``cartpole-balance-200`` (CartPole-v0's limits, starts and 200-step
episodes on loopfit's cart-pole plant), REINFORCE with the thesis' 4-10-2-2 ReLU softmax network,
Adam lr 0.01, gamma 0.95, one update per episode (``iterations_per_episode`` 1), successful
episodes not trained on, with ``normalise_returns`` on and off. Figures per trial: the first
episode after which the mean training-episode length over the last 100 episodes is at least
195 (CartPole-v0's "solved"), the mean length over the last 100 episodes, and the greedy
policy's balanced fraction of the 1000 test starts (evaluated every 100 episodes; the best and
the last). The thesis shows learning curves for both variants over 2000 episodes, no table.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import read_json, recorded, run_parallel, write_results
from loopfit.bench.store import default_out
from loopfit.experiment import LearnConfig, learn

TASK = "cartpole-balance-200"
VARIANTS = {"normalised returns": True, "raw returns": False}


def run_trial(label: str, seed: int, episodes: int, out: str) -> dict:
    """One REINFORCE run's figures (module doc), reused when already recorded."""
    run_dir = _trial_dir(out, label, seed)
    return recorded(
        run_dir / "reinforce.json", episodes, lambda: _learn(label, seed, episodes, run_dir)
    )


def _learn(label: str, seed: int, episodes: int, run_dir: Path) -> dict:
    config = LearnConfig(
        task=TASK,
        learner="reinforce",
        episodes=episodes,
        seed=seed,
        iterations_per_episode=1,
        evaluate_every=100,
        stop_eval_on_failure=False,  # the balanced fraction needs every test episode
        gamma=0.95,
        settings={"normalise_returns": VARIANTS[label]},
    )
    started = time.perf_counter()
    learn(config, run_dir, force=True)
    lengths, balanced = [], []
    with open(run_dir / "metrics.csv", newline="") as f:
        for row in csv.DictReader(f):
            lengths.append(int(row["episode_cycles"]))
            if row["eval_failures"] not in ("", "nan"):
                balanced.append(1.0 - int(row["eval_failures"]) / 1000.0)
    moving = np.convolve(lengths, np.ones(100) / 100, mode="valid") if len(lengths) >= 100 else []
    solved = next((i + 100 for i, v in enumerate(moving) if v >= 195.0), None)
    return {
        "variant": label,
        "seed": seed,
        "episodes": episodes,
        "solved_at": solved,
        "last_100_mean_length": float(np.mean(lengths[-100:])),
        "best_balanced_fraction": max(balanced) if balanced else None,
        "last_balanced_fraction": balanced[-1] if balanced else None,
        "wall_s": time.perf_counter() - started,
    }


def _trial_dir(out: str, label: str, seed: int) -> Path:
    return Path(out) / label.replace(" ", "-") / f"trial-{seed:03d}"


def table(records: list[dict]) -> str:
    lines = [
        "| variant | solved (100-episode mean >= 195) at: mean / best / worst (trials) | "
        "mean length, last 100 episodes | greedy balances, best / last | wall time [s] |",
        "|---|---|---|---|---|",
    ]
    for label in VARIANTS:
        rows = [r for r in records if r["variant"] == label]
        if not rows:
            continue
        solved = [r["solved_at"] for r in rows if r["solved_at"] is not None]
        at = (
            f"{np.mean(solved):.0f} / {min(solved)} / {max(solved)} ({len(solved)} / {len(rows)})"
            if solved
            else f"never (0 / {len(rows)})"
        )
        best = [r["best_balanced_fraction"] or 0.0 for r in rows]
        last = [r["last_balanced_fraction"] or 0.0 for r in rows]
        lines.append(
            f"| {label} | {at} | {np.mean([r['last_100_mean_length'] for r in rows]):.1f} | "
            f"{np.mean(best):.1%} / {np.mean(last):.1%} | "
            f"{np.mean([r['wall_s'] for r in rows]):.0f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=default_out("online-reinforce-cartpole"))
    parser.add_argument("--quick", action="store_true", help="1 seed, 20 episodes")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.seeds, args.episodes = 1, 20
        args.out = args.out.with_name(args.out.name + "-quick")
    jobs = [
        ((label, seed), (label, seed, args.episodes, str(args.out)))
        for label in VARIANTS
        for seed in range(args.seeds)
    ]
    started = time.perf_counter()
    if args.report_only:
        records = [
            r
            for (label, seed), _ in jobs
            if (r := read_json(_trial_dir(str(args.out), label, seed) / "reinforce.json"))
        ]
    else:
        records = run_parallel(run_trial, jobs, args.workers)
    settings = {"seeds": args.seeds, "episodes": args.episodes}
    trials = write_results(args.out, "online-reinforce-cartpole", settings, records, started)
    print(table(trials))


def render(results: dict) -> str:
    """The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""
    return table(results["trials"])


if __name__ == "__main__":
    main()
