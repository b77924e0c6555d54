"""The quadrotor altitude thesis' DDPG on the pendulum, gamma 0.99 and 0.999, beside SB3's DDPG.

Run with ``loopfit bench online-ddpg-pendulum [--seeds 3] [--episodes 100] [--workers 2]
[--peers]`` (then ``--report-only``); ``--quick`` for a smoke test. Protocol (the thesis,
sect. 3.3; issue 6): task ``pendulum-swingup`` (Gymnasium Pendulum-v1's dynamics to
1e-9, cost = -reward, 200-cycle episodes); loopfit's DDPG with the thesis' settings (400-300
networks, Adam 1e-4 / 1e-3, batch 64, tau 0.001, critic L2 1e-3, OU noise theta 0.15 sigma 0.2)
for ``--episodes`` episodes (100 = 20k steps) at gamma 0.99 and 0.999. The greedy policy is
tested on the task's test starts; the figure is the mean return (= -mean cost per episode)
after the last episode and its best over the run. With ``--peers``, Stable-Baselines3's DDPG
(its defaults, Gaussian action noise 0.1) learns on Gymnasium's Pendulum-v1 for the same
number of steps and its deterministic policy is tested on the same starts through loopfit's
loop; ``--peers ddpg,td3,sac`` adds SB3's TD3 (Gaussian noise 0.1) and SAC (its own
stochastic policy), each at its defaults, at the gammas of ``--peer-gammas``.
Published: the SB3 zoo reaches about -150 after 20k steps; the thesis reports a swing-up
before 200 episodes, better with gamma 0.999.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import recorded, run_parallel, write_results
from loopfit.bench.store import default_out
from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.metrics import evaluate
from loopfit.peers.sb3 import SB3_CONTINUOUS, SB3Controller, sb3_continuous
from loopfit.tasks import make_task

TASK = "pendulum-swingup"
GAMMAS = (0.99, 0.999)


def _test_return(task, controller) -> float:
    return -evaluate(task, controller).mean_cost


def run_ours(gamma: float, seed: int, episodes: int, out: str) -> dict:
    run_dir = Path(out) / f"loopfit-gamma{gamma}" / f"trial-{seed:03d}"
    return recorded(run_dir / "ddpg.json", episodes, lambda: _learn(gamma, seed, episodes, run_dir))


def _learn(gamma: float, seed: int, episodes: int, run_dir: Path) -> dict:
    started = time.perf_counter()
    config = LearnConfig(
        task=TASK,
        learner="ddpg",
        episodes=episodes,
        seed=seed,
        iterations_per_episode=1,
        evaluate_every=max(1, episodes // 10),
        settings={"gamma": gamma},
    )
    summary = learn(config, run_dir, force=True)
    run = RunDirectory(run_dir)
    task = make_task(TASK)
    return {
        "who": f"loopfit DDPG, gamma {gamma}",
        "seed": seed,
        "episodes": episodes,
        "final_return": _test_return(task, run.load_controller("latest")),
        "best_return": -summary.best.cost if summary.best else None,
        "wall_s": time.perf_counter() - started,
    }


def run_peer(algorithm: str, gamma: float, seed: int, episodes: int, out: str) -> dict:
    """Stable-Baselines3's ``algorithm`` (ddpg, td3, sac) on Pendulum-v1, same steps, tested."""
    import gymnasium

    learner = sb3_continuous(algorithm)
    from stable_baselines3.common.noise import NormalActionNoise

    folder = "sb3" if algorithm == "ddpg" else f"sb3-{algorithm}"  # DDPG's first records
    record_file = Path(out) / f"{folder}-gamma{gamma}" / f"trial-{seed:03d}.json"

    # Gaussian exploration 0.1 for the deterministic policies (the zoo's setting); SAC explores
    # through its own stochastic policy
    noise = (
        {}
        if algorithm == "sac"
        else {"action_noise": NormalActionNoise(np.zeros(1), 0.1 * np.ones(1))}
    )

    def train_and_test() -> dict:
        started = time.perf_counter()
        env = gymnasium.make("Pendulum-v1")
        model = learner("MlpPolicy", env, gamma=gamma, seed=seed, verbose=0, **noise)
        model.learn(total_timesteps=episodes * 200)
        return {
            "who": f"Stable-Baselines3 {algorithm.upper()}, gamma {gamma}",
            "seed": seed,
            "episodes": episodes,
            "final_return": _test_return(make_task(TASK), SB3Controller(model)),
            "best_return": None,
            "wall_s": time.perf_counter() - started,
        }

    return recorded(record_file, episodes, train_and_test)


def _run(kind: str, gamma: float, seed: int, episodes: int, out: str) -> dict:
    if kind == "loopfit":
        return run_ours(gamma, seed, episodes, out)
    return run_peer(kind.removeprefix("sb3-"), gamma, seed, episodes, out)


def table(records: list[dict]) -> str:
    lines = [
        "| learner | test return after the last episode: mean (min, max) | best during the run | "
        "wall time per trial [s] |",
        "|---|---|---|---|",
    ]
    for who in dict.fromkeys(r["who"] for r in records):
        rows = [r for r in records if r["who"] == who]
        final = [r["final_return"] for r in rows]
        best = [r["best_return"] for r in rows if r["best_return"] is not None]
        lines.append(
            f"| {who} | {np.mean(final):.1f} ({min(final):.1f}, {max(final):.1f}) | "
            f"{np.mean(best):.1f} | {np.mean([r['wall_s'] for r in rows]):.0f} |"
            if best
            else f"| {who} | {np.mean(final):.1f} ({min(final):.1f}, {max(final):.1f}) | | "
            f"{np.mean([r['wall_s'] for r in rows]):.0f} |"
        )
    return "\n".join(lines)


ZOO_RETURN = -150.0
"""rl-baselines3-zoo's DDPG on Pendulum-v1 after 20,000 steps: about -150 (the issue's figure)."""


def published_comparison(results: dict) -> tuple[list[dict], str]:
    """Test return after the last episode per learner, beside the zoo's figure."""
    records = results.get("trials", [])
    rows = [
        {
            "label": who,
            "ours": [r["final_return"] for r in records if r["who"] == who],
            "published": ZOO_RETURN,
            "lower_is_better": False,
            "source": "loopfit" if who.startswith("loopfit") else "Stable-Baselines3 (peer)",
        }
        for who in dict.fromkeys(r["who"] for r in records)
    ]
    return rows, "test return (higher is better)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument(
        "--peers",
        nargs="?",
        const="ddpg",
        default="",
        help="also Stable-Baselines3's learners: ddpg (bare --peers), or e.g. ddpg,td3,sac",
    )
    parser.add_argument(
        "--peer-gammas", default=",".join(map(str, GAMMAS)), help="gammas the peers run at"
    )
    parser.add_argument(
        "--peer-seeds", type=int, default=None, help="seeds of the peers (default: --seeds)"
    )
    parser.add_argument("--out", type=Path, default=default_out("online-ddpg-pendulum"))
    parser.add_argument("--quick", action="store_true", help="1 seed, 3 episodes")
    args = parser.parse_args()
    if args.quick:
        args.seeds, args.episodes = 1, 3
        args.out = args.out.with_name(args.out.name + "-quick")

    peers = [p for p in args.peers.split(",") if p]
    if set(peers) - set(SB3_CONTINUOUS):
        parser.error(f"--peers takes {', '.join(SB3_CONTINUOUS)}, got {args.peers!r}")
    peer_gammas = [float(g) for g in args.peer_gammas.split(",") if g]
    peer_seeds = args.seeds if args.peer_seeds is None else args.peer_seeds
    if peer_seeds < 0:
        parser.error(f"--peer-seeds must be >= 0, got {peer_seeds}")
    jobs = [
        (("loopfit", gamma, seed), ("loopfit", gamma, seed, args.episodes, str(args.out)))
        for gamma in GAMMAS
        for seed in range(args.seeds)
    ] + [
        ((f"sb3-{p}", gamma, seed), (f"sb3-{p}", gamma, seed, args.episodes, str(args.out)))
        for p in peers
        for gamma in peer_gammas
        for seed in range(peer_seeds)
    ]
    started = time.perf_counter()
    records = run_parallel(_run, jobs, args.workers)
    settings = {"seeds": args.seeds, "peer_seeds": peer_seeds, "episodes": args.episodes}
    trials = write_results(args.out, "online-ddpg-pendulum", settings, records, started)
    for error in (r for r in records if "error" in r):
        print(f"{error['key']}: FAILED {error['error']}")
    if trials:
        print(table(trials))


def render(results: dict) -> str:
    """The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""
    return table(results["trials"])


if __name__ == "__main__":
    main()
