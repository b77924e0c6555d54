"""Riedmiller et al. 2009, case study II: DC motor speed control learned offline from random data.

Run with ``loopfit bench nfq-dcmotor-offline [--trials 5] [--workers 2]``.

Protocol (Riedmiller et al. 2009, sect. 5.4): 50 episodes of 150 cycles (5 s each, 250 s of
interaction in all) with uniformly random delta-U actions on ``dcmotor-speed`` (a new set-point and
load per episode, measurement noise), then 30 NFQ iterations purely offline; the policy after 30
(and 60) iterations is tested. Deviations from the paper: gamma 0.98 and weights re-initialised
every iteration (``GAMMA``, ``NFQ_OPTIONS``). The same again from 25 episodes (half the data). The
baseline is the GA-tuned PI of ``loopfit bench pid-tuning`` (``PID_GAINS["dcmotor-speed"]``), whose
continuous voltage steps are clipped to the action set's +-0.3 V per cycle.

``--cost tanh2`` relearns from the same data with the tanh^2 cost on the speed error
(:data:`TANH2_COST`) and ``--hindsight N`` adds N hindsight set-point copies of every episode;
the recorded run with both is ``bench/results/nfq-dcmotor-offline-tanh2-hindsight.json``.

``--fqe N`` chooses one of the tested iterations without the plant: Fitted Q Evaluation
(:mod:`loopfit.learn.fqe`, N iterations) estimates each tested policy's path cost from the same
transitions and the test starts, and the cheapest estimate is the trial's choice (the row
"iteration chosen by FQE"; beside it the row of the iteration that was best on the tests, which
no offline rule can know).

Figures per controller, on two test sets: ``dcmotor-speed`` (``--test-starts`` of its test starts,
at rest, set-points in [-1, 1] rad/s, loads in [-0.02, 0.02] N m, 300 cycles) and
``dcmotor-speed-tracking`` (the set-point steps every 100 cycles, Riedmiller et al. 2009, fig. 11):
the mean absolute speed error over all cycles (rad/s), over the last 50 cycles of every set-point
(steady state), and the mean number of cycles outside the 0.02 rad/s tolerance (the task's cost /
0.01).

The trials run in lockstep batches of ``--batch`` (default: the trials to run shared evenly over
``--workers``), one batch per worker (:mod:`loopfit.bench.offline`): their NFQ iterations are
fitted together, each trial recording what it records alone but its ``wall_s`` (its share of the
batch's time, plus its own FQE time). Results go to ``<out>/results.json`` after every batch;
finished trials are not run again.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from loopfit.bench.executors import random_episodes, read_json, write_json
from loopfit.bench.offline import add_batch_option, batch_size, iterate_in_lockstep, run_batches
from loopfit.bench.store import default_out, publish
from loopfit.control.base import Controller
from loopfit.control.presets import pid_preset
from loopfit.data.relabel import hindsight_set_points, relabel
from loopfit.data.transitions import Transitions
from loopfit.experiment.rundir import environment_info
from loopfit.learn import NFQ, NFQConfig
from loopfit.learn.fqe import rank_policies
from loopfit.loop import run_episodes
from loopfit.tasks import make_task
from loopfit.tasks.base import Task
from loopfit.tasks.costs import Tanh2Cost

BUDGETS = (50, 25)
GAMMA = 0.98
"""Discount of the recorded run (the task's own is Riedmiller et al. 2009's 1.0; with gamma 1
the Q values of this NoTG task drift, docs/notebook.md)."""
NFQ_OPTIONS: dict = {"reinitialise": True, "hint_to_goal_repeat": 10}
"""Fresh weights every iteration and hint-to-goal x10 at the task's 63 equilibrium hint
states (x100 would outnumber the 7500 data patterns six to one)."""
TANH2_COST = Tanh2Cost(index=2, mu=0.05, scale=0.01)
"""``--cost tanh2``: the smooth cost of Riedmiller, Neural RL for Control (lecture slides) on
the speed error E (state index 2), 95 % of C = 0.01 at abs(E) = mu = 0.05 rad/s, zero only on
the set-point: unlike Riedmiller et al. 2009's flat 0 / 0.01 it rewards accuracy inside the
0.02 rad/s tolerance. ``--tanh2-mu`` sets another tolerance parameter."""


def tracking_figures(task_name: str, controller, n_starts: int) -> dict:
    """Mean |E| over all cycles and over each set-point's last 50 cycles; cycles outside."""

    task = make_task(task_name)
    starts = task.test_start_states(n_starts)
    rollout = run_episodes(
        task,
        controller,
        starts,
        task.test_cycles,
        record_transitions=False,
        record_trajectories=True,
        rng=np.random.default_rng(task.test_seed),
    )
    error = np.abs(rollout.trajectories.states[:, :-1, task.plant.state_index("E")])
    cycles = np.arange(error.shape[1])
    period = 100 if task.exogenous is not None else task.test_cycles
    steady = (cycles % period) >= period - 50
    return {
        "mae_rad_s": float(np.nanmean(error)),
        "steady_mae_rad_s": float(np.nanmean(error[:, steady])),
        "cycles_outside": float(rollout.stats.cycles_outside_goal.mean()),
    }


@dataclass
class _Trial:
    """One seed and budget of a lockstep batch: its task, data, learner and tests so far."""

    seed: int
    episodes: int
    task: Task
    data: Transitions
    interaction_s: float
    learner: NFQ
    tested: dict[str, dict] = field(default_factory=dict)
    policies: dict[str, Controller] = field(default_factory=dict)


def run_trials(
    trials: list[tuple[int, int]],
    iterations: tuple[int, ...],
    hidden: tuple,
    n_starts: int,
    cost: str = "minimum-time",
    hindsight: int = 0,
    tanh2_mu: float = TANH2_COST.mu,
    fqe_iterations: int = 0,
) -> dict:
    """The trials ``(seed, episodes)`` of one lockstep batch: per trial, NFQ offline on its
    ``episodes`` random episodes, the learners iterating together, each policy tested after
    each of ``iterations`` (:func:`tracking_figures`, trial by trial).

    ``cost`` ``"tanh2"`` relabels the data with :data:`TANH2_COST` (tolerance parameter
    ``tanh2_mu`` [rad/s]) before learning;
    ``hindsight`` > 0 adds that many hindsight set-point copies of every episode
    (:func:`loopfit.data.relabel.hindsight_set_points`, strategy "random"): more patterns from
    the same interaction, which the reported interaction time does not count twice.
    ``fqe_iterations`` > 0 ranks each trial's tested policies by Fitted Q Evaluation on its
    data (:func:`loopfit.learn.fqe.rank_policies`) and records the estimates and the choice.
    Returns ``{"trials": [record, ...]}``, each record the one the trial gets alone, but for
    ``wall_s``: the batch's lockstep time shared evenly over its trials, plus the trial's own
    FQE time.
    """
    started = time.perf_counter()
    batch = [_start_trial(s, b, hidden, cost, hindsight, tanh2_mu) for s, b in trials]

    def test(iteration: int) -> None:
        if iteration in iterations:
            for trial in batch:
                _test(trial, iteration, n_starts)

    learners, datasets = [t.learner for t in batch], [t.data for t in batch]
    iterate_in_lockstep(learners, datasets, max(iterations), test)
    shared_s = (time.perf_counter() - started) / len(batch)
    return {"trials": [_record(t, n_starts, fqe_iterations, shared_s) for t in batch]}


def _start_trial(
    seed: int, episodes: int, hidden: tuple, cost: str, hindsight: int, tanh2_mu: float
) -> _Trial:
    """The trial's random episodes (relabelled with ``cost``, with ``hindsight`` copies),
    its task (gamma :data:`GAMMA`) and its fresh NFQ (seeded by ``seed``)."""
    task = make_task("dcmotor-speed")
    data = random_episodes(task, seed, episodes, of=max(BUDGETS))
    interaction_s = len(data) * task.plant.dt_s
    task = dataclasses.replace(task, gamma=GAMMA)
    if cost == "tanh2":
        task = dataclasses.replace(task, cost=dataclasses.replace(TANH2_COST, mu=tanh2_mu))
        data = relabel(data, task)
    elif cost != "minimum-time":
        raise ValueError(f"cost must be 'minimum-time' or 'tanh2', got {cost!r}")
    if hindsight:
        data = hindsight_set_points(
            data,
            task,
            "E",
            "w",
            strategy="random",
            copies=hindsight,
            rng=np.random.default_rng(seed),
        )
    nfq = NFQ(task, NFQConfig(hidden=tuple(hidden), **NFQ_OPTIONS), seed=seed)
    return _Trial(seed, episodes, task, data, interaction_s, nfq)


def _test(trial: _Trial, iteration: int, n_starts: int) -> None:
    """The trial's policy after ``iteration`` on both test sets (kept for FQE)."""
    controller = trial.policies[str(iteration)] = trial.learner.controller()
    trial.tested[str(iteration)] = {
        "regulation": tracking_figures("dcmotor-speed", controller, n_starts),
        "tracking": tracking_figures("dcmotor-speed-tracking", controller, n_starts),
    }


def _record(trial: _Trial, n_starts: int, fqe_iterations: int, shared_s: float) -> dict:
    """The trial's record (its FQE ranking first, with ``fqe_iterations`` > 0); ``wall_s``
    is ``shared_s``, its share of the batch, plus its FQE time."""
    record = {
        "seed": trial.seed,
        "episodes": trial.episodes,
        "interaction_s": trial.interaction_s,
        "patterns": len(trial.data),
        "iterations": trial.tested,
    }
    if fqe_iterations:
        record["fqe"] = _fqe(trial, n_starts, fqe_iterations)
    return {**record, "wall_s": shared_s + record.get("fqe", {}).get("wall_s", 0.0)}


def _fqe(trial: _Trial, n_starts: int, fqe_iterations: int) -> dict:
    """The trial's tested policies ranked by Fitted Q Evaluation from ``n_starts`` test
    starts: the estimates and the cheapest one."""
    started = time.perf_counter()
    starts = trial.task.test_start_states(n_starts)
    ranking = rank_policies(
        trial.task, trial.data, trial.policies, fqe_iterations, seed=trial.seed, states=starts
    )
    return {
        "estimates": dict(ranking),
        "chosen": ranking[0][0],
        "wall_s": time.perf_counter() - started,
    }


def pi_rows(n_starts: int) -> dict:
    controller = pid_preset(make_task("dcmotor-speed"))
    return {
        "regulation": tracking_figures("dcmotor-speed", controller, n_starts),
        "tracking": tracking_figures("dcmotor-speed-tracking", controller, n_starts),
    }


def table(results: dict) -> str:
    lines = [
        "| controller | data | regulation MAE [rad/s] | steady MAE | cycles outside | "
        "tracking MAE | steady MAE | cycles outside |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def cells(row: dict) -> str:
        r, t = row["regulation"], row["tracking"]
        return (
            f"{r['mae_rad_s']:.4f} | {r['steady_mae_rad_s']:.4f} | {r['cycles_outside']:.1f} | "
            f"{t['mae_rad_s']:.4f} | {t['steady_mae_rad_s']:.4f} | {t['cycles_outside']:.1f}"
        )

    lines.append(f"| PI (GA-tuned) | designed | {cells(results['pi'])} |")
    for key, row in results["rows"].items():
        b, k = key.split("@")
        if k == "fqe":
            which = f"iteration chosen by FQE ({', '.join(row['picked'])})"
        elif k == "best-test":
            which = f"iteration best on the tests ({', '.join(row['picked'])})"
        else:
            which = f"{k} iterations"
        lines.append(
            f"| NFQ, {which}, median of {row['trials']} | {b} random episodes "
            f"({row['interaction_s']:.0f} s) | {cells(row)} |"
        )
    return "\n".join(lines)


def summarise(records: list[dict], budgets: tuple[int, ...], iterations: tuple) -> dict:
    """Medians over trials per (budget, iterations), keyed ``"<episodes>@<iterations>"``."""
    rows = {}
    for b in budgets:
        done = [r for r in records if r["episodes"] == b]
        for k in iterations:
            tested = [r["iterations"][str(k)] for r in done if str(k) in r["iterations"]]
            if not tested:
                continue
            rows[f"{b}@{k}"] = {
                "trials": len(tested),
                "interaction_s": float(np.mean([r["interaction_s"] for r in done])),
                **_median_figures(tested),
            }
        _add_choice_rows(rows, b, [r for r in done if "fqe" in r])
    return rows


def _median_figures(tested: list[dict]) -> dict:
    return {
        part: {key: float(np.median([t[part][key] for t in tested])) for key in tested[0][part]}
        for part in ("regulation", "tracking")
    }


def _best_on_tests(record: dict) -> str:
    """The tested iteration with the fewest regulation cycles outside the tolerance."""
    tested = record["iterations"]
    return min(tested, key=lambda k: tested[k]["regulation"]["cycles_outside"])


def _add_choice_rows(rows: dict, budget: int, chosen_by_fqe: list[dict]) -> None:
    """Rows ``"<episodes>@fqe"`` (FQE's choice per trial) and ``"<episodes>@best-test"`` (the
    iteration best on the tests, :func:`_best_on_tests`: what no offline rule sees)."""
    if not chosen_by_fqe:
        return
    interaction_s = float(np.mean([r["interaction_s"] for r in chosen_by_fqe]))
    for label, picks in (
        ("fqe", [r["fqe"]["chosen"] for r in chosen_by_fqe]),
        ("best-test", [_best_on_tests(r) for r in chosen_by_fqe]),
    ):
        figures = [r["iterations"][k] for r, k in zip(chosen_by_fqe, picks, strict=True)]
        rows[f"{budget}@{label}"] = {
            "trials": len(chosen_by_fqe),
            "interaction_s": interaction_s,
            "picked": picks,
            **_median_figures(figures),
        }


def main() -> None:
    parser = argparse.ArgumentParser(
        description="Riedmiller et al. 2009 DC motor, offline NFQ against a PI"
    )
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--iterations", default="30,60", help="iterations to test after")
    parser.add_argument("--hidden", default="20,20")
    parser.add_argument("--test-starts", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    add_batch_option(parser)
    parser.add_argument("--out", type=Path, default=default_out("nfq-dcmotor-offline"))
    parser.add_argument(
        "--cost",
        choices=("minimum-time", "tanh2"),
        default="minimum-time",
        help="Riedmiller et al. 2009's flat cost (default) or the tanh^2 cost on the speed error",
    )
    parser.add_argument(
        "--tanh2-mu",
        type=float,
        default=TANH2_COST.mu,
        help="tolerance parameter of --cost tanh2 [rad/s]: 95 %% of the cost at this error",
    )
    parser.add_argument(
        "--hindsight", type=int, default=0, help="hindsight set-point copies per episode"
    )
    parser.add_argument(
        "--budgets",
        default=",".join(map(str, BUDGETS)),
        help=f"episodes of random data per trial, comma-separated, each at most {max(BUDGETS)}",
    )
    parser.add_argument(
        "--fqe",
        type=int,
        default=0,
        help="choose among the tested iterations by Fitted Q Evaluation with this many "
        "iterations (0: off)",
    )
    parser.add_argument("--quick", action="store_true", help="1 trial, 3 iterations")
    args = parser.parse_args()
    if args.quick:
        args.trials, args.iterations, args.test_starts = 1, "3", 20
        args.out = args.out.with_name(args.out.name + "-quick")
    if args.fqe < 0:
        parser.error(f"--fqe must be an iteration count >= 0, got {args.fqe}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if not (np.isfinite(args.tanh2_mu) and args.tanh2_mu > 0):
        parser.error(f"--tanh2-mu must be a positive error in rad/s, got {args.tanh2_mu!r}")
    hidden = tuple(int(h) for h in args.hidden.split(","))
    iterations = tuple(int(k) for k in args.iterations.split(","))
    budgets = tuple(int(b) for b in args.budgets.split(","))
    if not budgets or any(not 0 < b <= max(BUDGETS) for b in budgets):
        parser.error(f"--budgets must be episode counts in 1..{max(BUDGETS)}, got {args.budgets!r}")
    path = args.out / "results.json"
    settings = {
        "iterations": list(iterations),
        "hidden": list(hidden),
        "starts": args.test_starts,
        "gamma": GAMMA,
        "nfq": NFQ_OPTIONS,
        "cost": args.cost if args.cost == "minimum-time" else f"tanh2 mu={args.tanh2_mu}",
        "hindsight": args.hindsight,
    }
    if args.fqe:  # absent when off, so that runs recorded before the option stay valid
        settings["fqe"] = args.fqe
    stored = read_json(path, {})
    records = stored.get("per_trial", []) if stored.get("settings") == settings else []
    done = {(r["seed"], r["episodes"]) for r in records}
    todo = [(s, b) for s in range(args.trials) for b in budgets if (s, b) not in done]
    size = batch_size(parser, args.batch, len(todo), args.workers)
    trial_args = (
        iterations,
        hidden,
        args.test_starts,
        args.cost,
        args.hindsight,
        args.tanh2_mu,
        args.fqe,
    )
    started = time.perf_counter()
    pi = pi_rows(args.test_starts)

    def save(record: dict | None = None) -> dict:
        if record is not None:
            if "error" in record:
                print(f"trial {record['key']}: FAILED {record['error']}", flush=True)
            else:
                records.append(record)
        results = {
            "benchmark": "nfq-dcmotor-offline",
            "date": time.strftime("%Y-%m-%d"),
            "settings": settings,
            "budgets": list(budgets),
            "environment": environment_info(),
            "wall_s": time.perf_counter() - started,
            "pi": pi,
            "rows": summarise(records, budgets, iterations),
            "per_trial": sorted(records, key=lambda r: (r["episodes"], r["seed"])),
        }
        write_json(path, results)
        return results

    run_batches(run_trials, todo, size, trial_args, args.workers, on_trial=save)
    results = save()
    publish(args.out)
    print(table(results))
    print(f"\nwritten: {path}")


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
