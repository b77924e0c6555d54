"""Ali, cart-pole dissertation: SARSA, Q-learning and RBF Q-learning, with NFQ beside them.

Run with ``loopfit bench online-cartpole-study [--seeds 10] [--episodes 1500] [--nfq-episodes 100]
[--workers 2]`` (then ``--report-only``); ``--quick`` for a smoke test. Protocol (the dissertation,
sect. 3 and appendix I; issue 6): task ``cartpole-balance-200`` (CartPole-v0's limits and starts,
200-cycle episodes, gamma 0.98); each learner with the dissertation's defaults learns for
``--episodes`` episodes (NFQ: ``--nfq-episodes``, iterative greedy collection, three iterations per
episode from fresh weights) at seeds 0..N-1, one episode per round. Per trial:

* ``first_balanced``: the first training episode that ran all 200 cycles without failure
  (the dissertation: "for 200 time steps the pole is balanced");
* ``first_success``: the first episode after which the greedy policy balanced all 1000 test
  starts for 200 cycles (evaluated every ``--evaluate-every`` episodes for the online learners,
  after every episode for NFQ);
* the final greedy policy's balanced fraction, and its pole-angle range in degrees over the
  200 cycles from the first test start, whole and after cycle 50 ("once balanced"; the dissertation:
  -3.43 to +2.29 deg for RBF-Q, then within [-1.14, 0]).

``--nfq-config YAML`` replaces NFQ's LearnConfig overrides (:data:`NFQ_OPTIONS`); give it its
own ``--out``, since a trial recorded under other options is refused, not reused.

The dissertation reports each of its agents solving the task "within 1500 episodes" without a
number; the goal of issue 6 is NFQ needing at least ten times fewer episodes than the online
learners.

Peer (``--learners ...,sb3-dqn``, the optional peers extra): Stable-Baselines3's DQN with
rl-baselines3-zoo's CartPole-v1 settings (:data:`ZOO_DQN`) on the same task through loopfit's
Gymnasium adapter, stopped after the same number of episodes, its greedy policy tested on the
same 1000 starts every ``--evaluate-every`` episodes; the same figures as the others.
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
from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate
from loopfit.peers.sb3 import SB3DiscreteController, episode_budget, require_sb3
from loopfit.tasks import TaskEnv, make_task

TASK = "cartpole-balance-200"
ONLINE = ("sarsa", "qlearning", "rbfq")
PEERS = ("sb3-dqn",)
NFQ_OPTIONS = {"iterations_per_episode": 3, "nfq": {"reinitialise": True}}
ZOO_DQN = {
    "learning_rate": 2.3e-3,
    "batch_size": 64,
    "buffer_size": 100_000,
    "learning_starts": 1000,
    "gamma": 0.99,
    "target_update_interval": 10,
    "train_freq": 256,
    "gradient_steps": 128,
    "exploration_fraction": 0.16,
    "exploration_final_eps": 0.04,
    "policy_kwargs": {"net_arch": [256, 256]},
}
"""rl-baselines3-zoo's DQN hyperparameters for CartPole-v1 (hyperparams/dqn.yml); the
exploration fraction is of the step budget, here ``episodes x 200``."""


def run_trial(
    learner: str, seed: int, episodes: int, every: int, out: str, nfq_options: dict | None = None
) -> dict:
    """One learning run's figures (module doc), reused when already recorded.

    ``nfq_options`` are NFQ's LearnConfig overrides (default :data:`NFQ_OPTIONS`); an NFQ
    record stored under other options is refused rather than reused.
    """
    run_dir = Path(out) / learner / f"trial-{seed:03d}"
    options = NFQ_OPTIONS if nfq_options is None else nfq_options
    if learner == "nfq" and (why := _nfq_conflict(run_dir, options)):
        raise ValueError(why)
    return recorded(
        run_dir / "study.json",
        episodes,
        lambda: _learn(learner, seed, episodes, every, run_dir, options),
    )


def _nfq_conflict(run_dir: Path, options: dict) -> str | None:
    """Why the NFQ record in ``run_dir`` cannot be reused under ``options`` (None: it can, or
    there is none). A record from before ``--nfq-config`` was learned with :data:`NFQ_OPTIONS`."""
    stored = read_json(run_dir / "study.json")
    before = None if stored is None else stored.get("nfq_options", NFQ_OPTIONS)
    if before is None or before == options:
        return None
    return f"{run_dir} holds an NFQ trial learned with {before}, not {options}: give another --out"


def _learn(
    learner: str,
    seed: int,
    episodes: int,
    every: int,
    run_dir: Path,
    nfq_options: dict | None = None,
) -> dict:
    if learner in PEERS:
        return _learn_sb3_dqn(seed, episodes, every, run_dir)

    nfq_options = NFQ_OPTIONS if nfq_options is None else nfq_options
    base = nfq_options if learner == "nfq" else {"evaluate_every": every}
    config = LearnConfig.from_dict(
        {**base, "task": TASK, "learner": learner, "episodes": episodes, "seed": seed}
    )
    started = time.perf_counter()
    summary = learn(config, run_dir, force=True)
    first_balanced = None
    with open(RunDirectory(run_dir).metrics, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["episode_cycles"]) == 200 and row["episode_failed"] == "False":
                first_balanced = int(row["episode"])
                break
    first = summary.first_success.episode if summary.first_success else None
    controller = RunDirectory(run_dir).load_controller("latest")
    record = _record(learner, seed, episodes, first_balanced, first, controller, started)
    return {**record, "nfq_options": nfq_options} if learner == "nfq" else record


def _record(
    learner: str,
    seed: int,
    episodes: int,
    first_balanced: int | None,
    first_success: int | None,
    controller,
    started: float,
) -> dict:
    """A trial's figures, the final greedy policy's measured on the test starts."""

    task = make_task(TASK)
    starts = task.test_start_states()
    rollout = run_episodes(task, controller, starts, 200, record_trajectories=True)
    theta = np.rad2deg(rollout.trajectories.states[0, :, 2])
    theta = theta[np.isfinite(theta)]
    return {
        "learner": learner,
        "seed": seed,
        "episodes": episodes,
        "first_balanced": first_balanced,
        "first_success": first_success,
        "final_balanced_fraction": float(np.mean(~rollout.stats.failed)),
        "theta_range_deg": [float(theta.min()), float(theta.max())],
        "theta_range_after_50_deg": (
            [float(theta[50:].min()), float(theta[50:].max())] if len(theta) > 50 else None
        ),
        "wall_s": time.perf_counter() - started,
    }


def _learn_sb3_dqn(seed: int, episodes: int, every: int, run_dir: Path) -> dict:
    """Stable-Baselines3 DQN for ``episodes`` episodes, tested every ``every`` episodes."""

    sb3 = require_sb3()
    task = make_task(TASK)
    started = time.perf_counter()
    seen = {"episodes": 0, "first_balanced": None, "first_success": None}

    def on_episode(episode: int, length: int, info: dict) -> None:
        """Records the first balanced episode; tests the greedy policy every ``every``."""
        seen["episodes"] = episode
        if seen["first_balanced"] is None and length == 200 and not info["failure"]:
            seen["first_balanced"] = episode
        if seen["first_success"] is None and episode % every == 0:
            policy = SB3DiscreteController(model, task.actions)
            if evaluate(task, policy, stop_on_failure=True).success:
                seen["first_success"] = episode

    budget = episode_budget(episodes, on_episode)
    model = sb3.DQN("MlpPolicy", TaskEnv(TASK), seed=seed, verbose=0, **ZOO_DQN)
    model.learn(total_timesteps=episodes * 200, callback=budget)
    run_dir.mkdir(parents=True, exist_ok=True)
    model.save(run_dir / "sb3-dqn.zip")
    controller = SB3DiscreteController(model, task.actions)
    return _record(
        "sb3-dqn",
        seed,
        seen["episodes"],
        seen["first_balanced"],
        seen["first_success"],
        controller,
        started,
    )


def _stat(values: list) -> str:
    found = [v for v in values if v is not None]
    if not found:
        return f"never (0 / {len(values)})"
    return f"{np.mean(found):.1f} / {min(found)} / {max(found)} ({len(found)} / {len(values)})"


def table(records: list[dict]) -> str:
    """One row per learner: episodes to the first balanced episode and to a greedy success."""
    lines = [
        "| learner | first 200-cycle episode: mean / best / worst (trials) | "
        "greedy success on 1000 starts: mean / best / worst (trials) | final policy balances | "
        "pole angle range, first test start [deg] | wall time per trial [s] |",
        "|---|---|---|---|---|---|",
    ]
    for learner in ("nfq", *ONLINE, *PEERS):
        rows = [r for r in records if r.get("learner") == learner]
        if not rows:
            continue
        ranges = np.array([r["theta_range_deg"] for r in rows])
        lines.append(
            f"| {learner} | {_stat([r['first_balanced'] for r in rows])} | "
            f"{_stat([r['first_success'] for r in rows])} | "
            f"{np.mean([r['final_balanced_fraction'] for r in rows]):.1%} | "
            f"{np.median(ranges[:, 0]):.2f} to {np.median(ranges[:, 1]):.2f} (median) | "
            f"{np.mean([r['wall_s'] for r in rows]):.0f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=1500)
    parser.add_argument("--nfq-episodes", type=int, default=100)
    parser.add_argument("--evaluate-every", type=int, default=50)
    parser.add_argument("--learners", default="nfq," + ",".join(ONLINE))
    parser.add_argument(
        "--nfq-config",
        type=Path,
        default=None,
        help=f"YAML of NFQ's LearnConfig overrides (default {NFQ_OPTIONS})",
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=default_out("online-cartpole-study"))
    parser.add_argument("--quick", action="store_true", help="2 seeds, 20 / 5 episodes")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.seeds, args.episodes, args.nfq_episodes, args.evaluate_every = 2, 20, 5, 10
        args.out = args.out.with_name(args.out.name + "-quick")
    learners = [name.strip() for name in args.learners.split(",") if name.strip()]
    unknown = set(learners) - {"nfq", *ONLINE, *PEERS}
    if unknown:
        valid = ", ".join(("nfq", *ONLINE, *PEERS))
        parser.error(f"unknown learners {sorted(unknown)}; valid: {valid}")
    nfq_options = NFQ_OPTIONS
    if args.nfq_config is not None:
        import yaml

        nfq_options = yaml.safe_load(args.nfq_config.read_text()) or {}
        if not isinstance(nfq_options, dict):
            parser.error(f"--nfq-config {args.nfq_config} must hold a mapping of overrides")
    if "nfq" in learners and not args.report_only:
        for seed in range(args.seeds):
            if why := _nfq_conflict(args.out / "nfq" / f"trial-{seed:03d}", nfq_options):
                parser.error(why)
    started = time.perf_counter()
    jobs = []
    for learner in learners:
        episodes = args.nfq_episodes if learner == "nfq" else args.episodes
        for seed in range(args.seeds):
            job = (learner, seed, episodes, args.evaluate_every, str(args.out), nfq_options)
            jobs.append(((learner, seed), job))
    if args.report_only:
        records = [
            r
            for (learner, seed), _ in jobs
            if (r := read_json(args.out / learner / f"trial-{seed:03d}" / "study.json"))
        ]
    else:
        records = run_parallel(
            run_trial,
            jobs,
            args.workers,
            on_result=lambda r: print(
                f"{r.get('key')}: first balanced {r.get('first_balanced')}, "
                f"greedy success {r.get('first_success')}",
                flush=True,
            ),
        )
    settings = {
        "task": TASK,
        "seeds": args.seeds,
        "episodes": args.episodes,
        "nfq_episodes": args.nfq_episodes,
        "nfq_options": nfq_options,
        "workers": args.workers,
    }
    trials = write_results(args.out, "online-cartpole-study", settings, records, started)
    print()
    print(table(trials))


def render(results: dict) -> str:
    """The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""
    return table(results["trials"])


if __name__ == "__main__":
    main()
