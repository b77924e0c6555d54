"""The quadrotor altitude thesis' study: DDPG with R2/R3/R4, NFQ, NFQCA and the GA-tuned PID.

Run with ``loopfit bench quadrotor-study [--episodes 40] [--workers 2]`` (then
``--report-only``); ``--quick`` for a smoke test. Protocol (the thesis, chapter 4; issue 6):

* each learner trains on its task with seed 0 for ``--episodes`` episodes of 500 cycles (5 s at
  100 Hz) from the training box z_err in [-2, 2] m, z_dot in [-2, 2] m/s:
  DDPG (the thesis' settings, :class:`loopfit.learn.ddpg.DDPGConfig` defaults without the
  critic's L2, which the thesis dropped for the quadrotor) on
  ``quadrotor-altitude-r2`` (observation z_err, z_dot, z_ddot), ``-r3`` and ``-r4`` (the
  lookback observation with the previous pwm); NFQ (one Q output per action on a 20-20 tanh
  trunk, three iterations per episode from fresh weights) and NFQCA (fresh critic weights)
  on ``quadrotor-altitude`` (R1, the nine pwm levels for NFQ, pwm 0..255 for NFQCA), both at
  gamma 0.98 (the task's 0.99999 is the DDPG setting: a bootstrapped sigmoid output cannot
  hold a 500-cycle undiscounted sum), collecting greedily (epsilon 0);
* each run evaluates its greedy policy on the three cases after every episode and keeps the
  best (the thesis reports "the best agent obtained"; a run with no successful policy, every
  case ending within 0.05 m, gives its latest); it flies the thesis' three evaluation cases,
  z_err(0) = -1, 0, +1 m at rest, 500 cycles, beside the GA-tuned PID
  (``bench/results/pid-quadrotor-altitude.json``, :data:`loopfit.control.presets.PID_GAINS`);
* per case: rise time (10 % to 90 % of the step), settling time (2 % band), overshoot,
  steady-state error (0 - mean z_err over the last 10 cycles) and the input's total
  variation (sum of abs(pwm changes), the first from the hover pwm 121 that held the start
  state at rest), from :func:`loopfit.metrics.response_metrics`; a
  controller that leaves the working set (abs(z_err) > 2 m) is marked as failed.

The thesis' finding: only the RL controller removed the steady-state error, with a more erratic
input than the PID. Issue 6's goal: a learned controller better than the PID on all five figures.
Overlay plots per case go to ``<out>/case-*.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from loopfit.bench.executors import read_json, recorded, run_parallel, write_results
from loopfit.bench.store import default_out
from loopfit.control.presets import HOVER_PWM, pid_preset
from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.experiment.compare import compare
from loopfit.metrics import applied_inputs, evaluate, smaller, trajectory_metrics
from loopfit.peers.sb3 import SB3Controller, episode_budget, sb3_continuous
from loopfit.report.plots import plot_comparison
from loopfit.tasks import TaskEnv, make_task

if TYPE_CHECKING:
    from loopfit.control.base import Controller

CASES = ("below (z_err(0) = -1 m)", "at the set-point (z_err(0) = 0)", "above (z_err(0) = +1 m)")
FIGURES = (
    ("rise_time_s", "rise [s]"),
    ("settling_time_s", "settling [s]"),
    ("overshoot_percent", "overshoot [%]"),
    ("steady_state_error", "steady-state error [m]"),
    ("input_total_variation", "input TV [pwm]"),
)
_NFQ = {
    "gamma": 0.98,
    "iterations_per_episode": 3,
    "nfq": {
        "reinitialise": True,
        "hidden": [20, 20],
        "q_form": "per_action",
        "hidden_activation": "tanh",
        "hint_to_goal_repeat": 0,
    },
}
# the quadrotor altitude thesis, sect. 4.3.1: "the use of L2 regularization of the critic
# networks was therefore omitted"
_DDPG = {"learner": "ddpg", "iterations_per_episode": 1, "options": {"critic_weight_decay": 0.0}}
# the integrating output (pwm increments, quadrotor-altitude-delta), see LEARNERS' note
_NFQ_DELTA = {
    "gamma": 0.98,
    "iterations_per_episode": 2,
    "epsilon": 0.1,
    "nfq": {"reinitialise": True, "hidden": [20, 20], "hint_to_goal_repeat": 0},
}
_NFQCA_DELTA = {
    "learner": "nfqca",
    "gamma": 0.995,
    "iterations_per_episode": 1,
    "epsilon": 0.15,
    "options": {"reinitialise": True, "exploration_noise": "uniform"},
}
_NFQ_DELTA_PER_ACTION = {
    **_NFQ_DELTA,
    "gamma": 0.995,
    "iterations_per_episode": 3,
    "nfq": _NFQ["nfq"],
}
PER_ACTION_WEIGHT_DECAY = 1e-5
"""Rprop's L2 penalty in the ``L2`` rows: it keeps the per-action outputs from collapsing
(docs/notebook.md, tests/learn/test_nfq_learning.py)."""


def _with_weight_decay(settings: dict) -> dict:
    return {
        **settings,
        "nfq": {**settings["nfq"], "rprop": {"weight_decay": PER_ACTION_WEIGHT_DECAY}},
    }


LEARNERS: dict[str, tuple[str, dict]] = {
    "DDPG R2": ("quadrotor-altitude-r2", _DDPG),
    "DDPG R3": ("quadrotor-altitude-r3", _DDPG),
    "DDPG R4": ("quadrotor-altitude-r4", _DDPG),
    "NFQ": ("quadrotor-altitude", _NFQ),
    "NFQCA": (
        "quadrotor-altitude",
        {
            "learner": "nfqca",
            "gamma": 0.98,
            "iterations_per_episode": 1,
            "options": {"reinitialise": True},
        },
    ),
    "NFQ delta": ("quadrotor-altitude-delta", _NFQ_DELTA),
    "NFQCA delta": ("quadrotor-altitude-delta", _NFQCA_DELTA),
    "NFQ delta tanh2": ("quadrotor-altitude-delta-tanh2", {**_NFQ_DELTA, "gamma": 0.995}),
    "NFQCA delta tanh2": ("quadrotor-altitude-delta-tanh2", _NFQCA_DELTA),
    "NFQ L2": ("quadrotor-altitude", _with_weight_decay(_NFQ)),
    "NFQ delta L2": ("quadrotor-altitude-delta", _with_weight_decay(_NFQ_DELTA_PER_ACTION)),
    "NFQ delta precise": (
        "quadrotor-altitude-delta-precise",
        {**_NFQ_DELTA, "gamma": 0.995, "prior": "pid", "prior_episodes": 20},
    ),
}
"""The learners of the study. ``NFQ delta`` and ``NFQCA delta`` choose pwm increments
(``quadrotor-altitude-delta``), the others the pwm; NFQ delta uses the state-action network
(2 iterations per episode, 10 % random increments), since the per-action one collapses on the
delta task. ``NFQCA delta tanh2`` is NFQCA delta on ``quadrotor-altitude-delta-tanh2`` (the
tanh^2 altitude cost with an increment penalty), ``NFQ delta tanh2`` NFQ delta there at gamma
0.995. ``NFQ L2`` and ``NFQ delta L2`` are the per-action network with Rprop's L2 penalty,
which ends the collapse. ``NFQ delta precise`` is NFQ delta tanh2's learner on
``quadrotor-altitude-delta-precise`` (two tanh^2 scales, an L1 increment penalty), its first 20
episodes flown by the GA-tuned PID behind the increments. The pilots that chose these settings
are in docs/notebook.md (the quadrotor altitude study)."""


PEERS: dict[str, str] = {
    "SB3 DDPG R4": "quadrotor-altitude-r4",
    "SB3 TD3 R4": "quadrotor-altitude-r4",
    "SB3 SAC R4": "quadrotor-altitude-r4",
}
"""Stable-Baselines3's learners (the optional peers extra, ``--learners ...,SB3 SAC R4``) on
R4, the cost on which loopfit's DDPG came closest (docs/benchmarks.md): their defaults, the
task's gamma 0.99999 as loopfit's DDPG, Gaussian exploration 0.1 of the input range for
DDPG and TD3, the same episode budget; the greedy policy is tested after every episode and the
best successful one kept, as for loopfit's learners."""


def train(label: str, seed: int, episodes: int, out: str) -> dict:
    """Train one learner (its run directory under ``out``); a finished record is reused."""
    slug = label.lower().replace(" ", "-")
    run_dir = Path(out) / slug / f"trial-{seed:03d}"
    learn = _train_sb3 if label in PEERS else _train
    return recorded(
        run_dir.parent / f"trial-{seed:03d}.json",
        episodes,
        lambda: learn(label, seed, episodes, run_dir),
    )


def _train(label: str, seed: int, episodes: int, run_dir: Path) -> dict:
    task, overrides = LEARNERS[label]
    started = time.perf_counter()
    config = LearnConfig.from_dict(
        {**overrides, "task": task, "episodes": episodes, "seed": seed, "evaluate_every": 1}
    )
    summary = learn(config, run_dir, force=True)
    return {
        "policy": "best" if summary.best is not None else "latest",
        "best_episode": summary.best.episode if summary.best is not None else None,
        "label": label,
        "task": task,
        "seed": seed,
        "episodes": episodes,
        "run_dir": str(run_dir),
        "cycles": summary.cycles_total,
        "wall_s": time.perf_counter() - started,
    }


def _train_sb3(label: str, seed: int, episodes: int, run_dir: Path) -> dict:
    from stable_baselines3.common.noise import NormalActionNoise

    algorithm = label.split()[1].lower()
    task = make_task(PEERS[label])
    started = time.perf_counter()
    env = TaskEnv(task, continuous=True)
    span = np.asarray(task.input_bounds.high) - np.asarray(task.input_bounds.low)
    noise = (
        {}
        if algorithm == "sac"
        else {"action_noise": NormalActionNoise(np.zeros(len(span)), 0.1 * span)}
    )
    model = sb3_continuous(algorithm)(
        "MlpPolicy", env, gamma=task.gamma, seed=seed, verbose=0, **noise
    )
    run_dir.mkdir(parents=True, exist_ok=True)
    best: dict = {}

    def on_episode(episode: int, length: int, info: dict) -> None:
        ev = evaluate(task, SB3Controller(model))
        if ev.success and ev.mean_cost < best.get("cost", np.inf):
            best.update(cost=float(ev.mean_cost), episode=episode)
            model.save(run_dir / "best.zip")

    budget = episode_budget(episodes, on_episode)
    model.learn(total_timesteps=episodes * task.train_cycles, callback=budget)
    model.save(run_dir / "latest.zip")
    return {
        "policy": "best" if best else "latest",
        "best_episode": best.get("episode"),
        "label": label,
        "task": task.name,
        "seed": seed,
        "episodes": episodes,
        "run_dir": str(run_dir),
        "sb3": algorithm,
        "cycles": budget.steps,
        "wall_s": time.perf_counter() - started,
    }


def _controller(record: dict) -> Controller:
    """The trained policy of a record: loopfit's from its run directory, a peer's from SB3."""
    if record.get("sb3"):
        model = sb3_continuous(record["sb3"]).load(
            Path(record["run_dir"]) / f"{record['policy']}.zip"
        )
        return SB3Controller(model)

    return RunDirectory(record["run_dir"]).load_controller(record["policy"])


def fly_cases(label: str, task_name: str, controller) -> tuple[dict, object]:
    """The controller on the thesis' three cases: per-case figures and the trajectories."""

    task = make_task(task_name)
    (row,) = compare(task, {label: controller})  # the per-case figures follow, once
    held = "pwm_held" if "pwm_held" in task.plant.state_names else None
    metrics = trajectory_metrics(
        task, row.trajectories, "z_err", 0.0, input_variable=held, input_before=HOVER_PWM
    )
    failed = row.trajectories.lengths < task.test_cycles
    cases = {
        case: {**m.as_dict(), "failed": bool(f)}
        for case, m, f in zip(CASES, metrics, failed, strict=True)
    }
    base = make_task("quadrotor-altitude").plant.state_dim
    trajectories = dataclasses.replace(
        row.trajectories,
        states=row.trajectories.states[:, :, :base],
        actions=applied_inputs(task, row.trajectories, held),  # the pwm, also for increments
    )
    return cases, trajectories


def evaluate_all(trained: list[dict], out: Path) -> list[dict]:
    """Every trained policy and the GA-tuned PID on the three cases; overlay plots per case."""

    base = make_task("quadrotor-altitude")
    rows, overlays = [], {}
    pid_cases, overlays["PID (GA-tuned)"] = fly_cases("PID (GA-tuned)", base.name, pid_preset(base))
    rows.append({"label": "PID (GA-tuned)", "episodes": None, "cases": pid_cases})
    order = [*LEARNERS, *PEERS]
    for record in sorted(trained, key=lambda r: order.index(r["label"])):
        controller = _controller(record)
        cases, overlays[record["label"]] = fly_cases(record["label"], record["task"], controller)
        rows.append(
            {
                "label": record["label"],
                "episodes": record["episodes"],
                "policy": record["policy"],
                "best_episode": record["best_episode"],
                "cases": cases,
            }
        )
    for k in range(len(CASES)):
        plot_comparison(base, overlays, k, out / f"case-{k}.png")
    return rows


def _number(value: float, failed: bool) -> str:
    if failed:
        return "failed"
    return "-" if not np.isfinite(value) else f"{value:.3g}"


def beats_pid(row: dict, pid: dict) -> bool:
    """Better than the PID on all five figures (smaller rise, settling, overshoot, abs(SSE),
    TV) in both step cases and no worse abs(SSE) and TV at the set-point; no failures. A
    figure equal to the PID's up to rounding is a tie (:func:`loopfit.metrics.smaller`)."""

    for case in CASES:
        ours, theirs = row["cases"][case], pid["cases"][case]
        if ours["failed"]:
            return False
        for key, _ in FIGURES:
            a, b = ours[key], theirs[key]
            if key == "steady_state_error":
                a, b = abs(a), abs(b)
            if np.isfinite(b) and not (np.isfinite(a) and smaller(a, b)):
                return False
    return True


def table(rows: list[dict]) -> str:
    pid = rows[0]
    header = "| controller | episodes | case | " + " | ".join(h for _, h in FIGURES) + " |"
    lines = [header, "|---" * (3 + len(FIGURES)) + "|"]
    for row in rows:
        trained = row["episodes"] or ""
        if row.get("best_episode") is not None:
            trained = f"{trained} (best: {row['best_episode']})"
        elif trained:
            trained = f"{trained} (latest)"
        for case in CASES:
            figures = row["cases"][case]
            cells = " | ".join(_number(figures[k], figures["failed"]) for k, _ in FIGURES)
            lines.append(f"| {row['label']} | {trained} | {case} | {cells} |")
    winners = [r["label"] for r in rows[1:] if beats_pid(r, pid)]
    lines.append("")
    lines.append(
        "Better than the PID on all five figures: " + (", ".join(winners) if winners else "none")
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--learners", default=",".join(LEARNERS), help="comma-separated")
    parser.add_argument("--out", type=Path, default=default_out("quadrotor-study"))
    parser.add_argument("--quick", action="store_true", help="2 episodes per learner")
    parser.add_argument("--report-only", action="store_true", help="table of the stored run")
    args = parser.parse_args()
    if args.quick:
        args.episodes = 2
        args.out = args.out.with_name(args.out.name + "-quick")
    if args.report_only:
        print(table(read_json(args.out / "results.json")["trials"]))
        return
    labels = [name.strip() for name in args.learners.split(",") if name.strip()]
    unknown = sorted(set(labels) - set(LEARNERS) - set(PEERS))
    if unknown:
        raise SystemExit(f"unknown learners {unknown}; valid: {', '.join([*LEARNERS, *PEERS])}")
    started = time.perf_counter()
    jobs = [(label, (label, args.seed, args.episodes, str(args.out))) for label in labels]
    trained = run_parallel(train, jobs, args.workers)
    for error in (r for r in trained if "error" in r):
        print(f"{error['key']}: FAILED {error['error']}")
    rows = evaluate_all([r for r in trained if "error" not in r], args.out)
    settings = {"episodes": args.episodes, "seed": args.seed, "training": trained}
    write_results(args.out, "quadrotor-study", settings, rows, started)
    print(table(rows))


def render(results: dict) -> str:
    """The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""
    return table(results["trials"])


if __name__ == "__main__":
    main()
