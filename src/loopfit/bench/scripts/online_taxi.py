"""The quadrotor altitude thesis' Taxi: tabular Q-learning, three exploration schedules.

Run with ``loopfit bench online-taxi [--seeds 3] [--episodes 10000] [--workers 2]`` (then
``--report-only``); ``--quick`` for a smoke test. Protocol (the thesis, sect. 3.1):
``gym/Taxi`` (Gymnasium's Taxi, one-hot observations, 200-step limit), Q-learning with alpha
0.1 and gamma 0.6, epsilon 0.1, 0.2 or 0.2 e^(-t/5000) (t the episode count). Episodes run
in rounds of 10 (the transition file is rewritten once per round instead of once per episode;
the table still learns every cycle and the schedules count episodes). The learning curve is
the mean training return per window of 500 episodes over the seeds, in Gymnasium's reward
(return = -100 cost + 20 per delivery: the task's cost is 0.01 per step, 0.1 per illegal move,
0 for the drop-off); the greedy policy is tested every 1000 episodes on the task's test starts.
The thesis shows curves (its figures 3.1 and 3.2) and no table; it finds the decaying epsilon
best.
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
from loopfit.tasks import make_task

SCHEDULES = {
    "epsilon 0.1": 0.1,
    "epsilon 0.2": 0.2,
    "epsilon 0.2 exp(-t/5000)": {"kind": "exponential", "start": 0.2, "time_constant": 5000.0},
}
WINDOW = 500


def run_trial(label: str, seed: int, episodes: int, out: str) -> dict:
    """One Q-learning run: per-episode training returns and the greedy tests (reused if done)."""
    run_dir = _trial_dir(out, label, seed)
    return recorded(run_dir / "taxi.json", episodes, lambda: _learn(label, seed, episodes, run_dir))


def _learn(label: str, seed: int, episodes: int, run_dir: Path) -> dict:
    config = LearnConfig(
        task="gym/Taxi",
        learner="qlearning",
        episodes=episodes,
        seed=seed,
        episodes_per_round=10,
        evaluate_every=1000,
        settings={"alpha": 0.1, "gamma": 0.6, "epsilon": SCHEDULES[label]},
    )
    started = time.perf_counter()
    learn(config, run_dir, force=True)
    limit = make_task("gym/Taxi").train_cycles
    returns, tests = [], []
    with open(run_dir / "metrics.csv", newline="") as f:
        for row in csv.DictReader(f):
            cycles = int(row["episode_cycles"])
            returns.append(-100.0 * float(row["episode_cost"]) + 20.0 * (cycles < limit))
            if row["eval_mean_cycles_outside_goal"] not in ("", "nan"):
                tests.append(
                    {
                        "episode": int(row["episode"]),
                        "delivered": int(row["eval_ended_in_goal"]),
                        "mean_cycles": float(row["eval_mean_cycles_outside_goal"]),
                    }
                )
    return {
        "schedule": label,
        "seed": seed,
        "episodes": episodes,
        "returns": returns,
        "tests": tests,
        "wall_s": time.perf_counter() - started,
    }


def compact(record: dict) -> dict:
    """A trial's record for results.json: the mean return per window of ``WINDOW`` episodes
    instead of every episode's (10,000 numbers per trial; the run directory keeps them)."""
    if "returns" not in record:
        return record
    returns = record["returns"]
    windows = [float(np.mean(returns[i : i + WINDOW])) for i in range(0, len(returns), WINDOW)]
    rest = {k: v for k, v in record.items() if k != "returns"}
    return {**rest, "window": WINDOW, "window_returns": windows}


def _window_means(record: dict, start: int) -> float | None:
    if "window_returns" in record:
        index = start // record["window"]
        windows = record["window_returns"]
        return windows[index] if index < len(windows) else None
    chunk = record["returns"][start : start + WINDOW]
    return float(np.mean(chunk)) if chunk else None


def table(records: list[dict], episodes: int) -> str:
    """Mean training return per window of episodes (mean over seeds), one column per
    schedule; the seeds' count in the header."""
    labels = [label for label in SCHEDULES if any(r["schedule"] == label for r in records)]
    windows = range(0, episodes, max(1, min(WINDOW, episodes)))
    lines = [
        "| episodes | "
        + " | ".join(
            f"{label} (seeds: {sum(r['schedule'] == label for r in records)})" for label in labels
        )
        + " |",
        "|---|" + "---|" * len(labels),
    ]
    for start in windows:
        cells = []
        for label in labels:
            means = [_window_means(r, start) for r in records if r["schedule"] == label]
            cells.append(f"{np.mean([m for m in means if m is not None]):.1f}")
        lines.append(f"| {start + 1}-{min(start + WINDOW, episodes)} | " + " | ".join(cells) + " |")
    last = []
    for label in labels:
        finals = [r["tests"][-1] for r in records if r["schedule"] == label and r["tests"]]
        delivered = np.mean([t["delivered"] for t in finals]) if finals else float("nan")
        last.append(f"{delivered:.0f} delivered")

    n_starts = make_task("gym/Taxi").n_test_starts
    lines.append(f"| greedy test at the end (of {n_starts} starts) | " + " | ".join(last) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=10000)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=default_out("online-taxi"))
    parser.add_argument("--quick", action="store_true", help="1 seed, 50 episodes")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.seeds, args.episodes = 1, 50
        args.out = args.out.with_name(args.out.name + "-quick")
    started = time.perf_counter()
    jobs = [
        ((label, seed), (label, seed, args.episodes, str(args.out)))
        for label in SCHEDULES
        for seed in range(args.seeds)
    ]
    if args.report_only:
        records = [r for _, a in jobs if (r := _stored(*a))]
    else:
        records = run_parallel(run_trial, jobs, args.workers)
    settings = {"seeds": args.seeds, "episodes": args.episodes, "workers": args.workers}
    compacted = [compact(r) for r in records]
    trials = write_results(args.out, "online-taxi", settings, compacted, started)
    print(table(trials, args.episodes))


def _trial_dir(out: str, label: str, seed: int) -> Path:
    slug = label.replace(" ", "_").replace("(", "").replace(")", "").replace("/", "-")
    return Path(out) / slug / f"trial-{seed:03d}"


def _stored(label: str, seed: int, episodes: int, out: str) -> dict | None:
    return read_json(_trial_dir(out, label, seed) / "taxi.json")


def render(results: dict) -> str:
    """The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""
    return table(results["trials"], results["episodes"])


if __name__ == "__main__":
    main()
