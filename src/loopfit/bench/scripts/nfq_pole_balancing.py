"""NFQ 2005 Table 1: pole balancing learned offline from random episodes, 50 repetitions.

Run with ``loopfit bench nfq-pole-balancing [--repetitions 50] [--workers 2]``.

Protocol (NFQ 2005, Table 1; Riedmiller, Neural RL for Control (lecture slides), "Pole
(avoidance) - NFQ"): training data are episodes of uniformly random actions from near upright
(``pole-balance`` training starts), each running until the pole falls (about 6 cycles); NFQ
with a 3-5-5-1 sigmoid network, gamma 0.95, fits them offline for ``--iterations`` iterations
(the paper does not give the number; 20 here); weights re-initialised before every iteration
(``NFQ_OPTIONS``); the greedy policy is tested on 1000 episodes of at most 3000 cycles and a
trial succeeds when it balances every one.
Repetition r draws its episodes from one Generator seeded by r
(:func:`loopfit.bench.executors.random_episodes`): a larger budget's start states contain a smaller
one's (the random actions are drawn anew).

Two figures per budget: the policy after the last iteration ("final", what a user would take
without a test set), and whether any of the policies tested at ``--checkpoints`` (default
iterations 10 and 15, and the last) succeeded ("any checkpoint", the reading of the paper's
iterative tables, which test every policy). With ``--test-every-iteration`` the policy after
every iteration is tested until one succeeds ("any iteration"; its iteration is recorded as
``first_success_iteration``), so the figure no longer depends on which iterations are
checkpoints.

The trials run in lockstep batches of ``--batch`` (default: the trials to run shared evenly over
``--workers``), one batch per worker (:mod:`loopfit.bench.offline`): their NFQ iterations are
fitted together and the policies due a test tested together, each trial recording what it
records alone but its ``wall_s`` (its share of the batch's time, plus its own FQE time).
Results go to ``<out>/results.json`` after every batch, per trial; finished trials are not run
again.

``--fqe N`` chooses among the checkpoints and the last iteration without the test set: Fitted
Q Evaluation (:mod:`loopfit.learn.fqe`, N iterations on the same random episodes) estimates
each one's path cost from the test starts, and the row "FQE's choice" counts the trials whose
cheapest estimate is a successful policy: what a user without a test set gets beside "final
policy".

``--learner nfqca`` runs the same protocol with NFQCA (its default settings,
:class:`loopfit.learn.nfqca.NFQCAConfig`; ``--epochs`` is NFQ's only) on the same episodes:
its actor's continuous forces are tested as NFQ's greedy policy is, and FQE values them at the
actor's own input (docs/guide.md). ``--nfqca-options '{"reinitialise": true}'`` sets NFQCA
settings (a JSON object of :class:`~loopfit.learn.nfqca.NFQCAConfig` fields). ``--budgets``
runs a subset of the budgets.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from loopfit.bench.executors import random_episodes, read_json, write_json
from loopfit.bench.offline import add_batch_option, batch_size, iterate_in_lockstep, run_batches
from loopfit.bench.store import default_out, publish
from loopfit.control.base import Controller
from loopfit.data.transitions import Transitions
from loopfit.experiment.lockstep import evaluate_together
from loopfit.experiment.rundir import environment_info
from loopfit.learn import NFQ, NFQConfig, RpropConfig
from loopfit.learn.base import BatchLearner
from loopfit.learn.fqe import rank_policies
from loopfit.learn.registry import learner_config, make_learner
from loopfit.tasks import make_task
from loopfit.tasks.base import Task

PAPER = {50: 23, 100: 44, 150: 48, 200: 50, 300: 50, 400: 50}  # successes of 50 (Table 1)
BUDGETS = (50, 100, 150, 200, 300, 400)
NFQ_OPTIONS: dict = {"reinitialise": True}
"""Fresh weights before every NFQ iteration, as in the Table 3 configuration (with the weights
kept the greedy policy succeeds only now and then; the pilot is in docs/notebook.md)."""


@dataclass
class _Trial:
    """One repetition and budget of a lockstep batch: its data, learner and tests so far."""

    repetition: int
    episodes: int
    data: Transitions
    learner: BatchLearner
    successes: dict[int, bool] = field(default_factory=dict)
    candidates: dict[str, Controller] = field(default_factory=dict)


def run_trials(
    trials: list[tuple[int, int]],
    iterations: int,
    epochs: int,
    checkpoints: tuple[int, ...],
    test_every_iteration: bool = False,
    fqe_iterations: int = 0,
    learner: str = "nfq",
    learner_options: dict | None = None,
) -> dict:
    """The trials ``(repetition, episodes)`` of one lockstep batch: per trial, NFQ on its
    ``episodes`` random episodes of repetition ``repetition``, the learners iterating together;
    the policies due (checkpoints, the last iteration and with ``test_every_iteration`` every
    iteration until one succeeds) are tested together; ``fqe_iterations`` > 0 ranks each
    trial's checkpoint policies by Fitted Q Evaluation. Returns ``{"trials": [record, ...]}``,
    each record the one the trial gets alone, but for ``wall_s``: the batch's lockstep time
    shared evenly over its trials, plus the trial's own FQE time."""
    started = time.perf_counter()
    task = make_task("pole-balance")
    batch = [_start_trial(task, r, b, epochs, learner, learner_options) for r, b in trials]
    test_starts = task.test_start_states()

    def test(iteration: int) -> None:
        checkpoint = iteration in checkpoints or iteration == iterations
        _test_due(task, batch, test_starts, iteration, checkpoint, test_every_iteration)

    iterate_in_lockstep([t.learner for t in batch], [t.data for t in batch], iterations, test)
    shared_s = (time.perf_counter() - started) / len(batch)
    return {
        "trials": [
            _record(task, t, iterations, test_every_iteration, fqe_iterations, shared_s)
            for t in batch
        ]
    }


def _start_trial(
    task: Task,
    repetition: int,
    episodes: int,
    epochs: int,
    learner: str,
    learner_options: dict | None,
) -> _Trial:
    """The trial's random episodes and its fresh learner (seeded by the repetition)."""
    data = random_episodes(task, repetition, episodes, of=max(BUDGETS))
    if learner == "nfq":
        config = NFQConfig(hidden=(5, 5), rprop=RpropConfig(epochs=epochs), **NFQ_OPTIONS)
        fitted: BatchLearner = NFQ(task, config, seed=repetition)
    else:
        fitted = make_learner(learner, task, dict(learner_options or {}), seed=repetition)
    return _Trial(repetition, episodes, data, fitted)


def _test_due(
    task: Task,
    batch: list[_Trial],
    test_starts: np.ndarray,
    iteration: int,
    checkpoint: bool,
    test_every_iteration: bool,
) -> None:
    """Test, all together, the policies of the trials due a test after ``iteration``: every
    one at a ``checkpoint`` (kept as FQE's candidates), and with ``test_every_iteration``
    each one whose policy has not yet succeeded."""
    searching = [t for t in batch if test_every_iteration and not any(t.successes.values())]
    due = batch if checkpoint else searching
    controllers = [t.learner.controller() for t in due]
    tested = evaluate_together(task, controllers, test_starts, stop_on_failure=True)
    for trial, controller, ev in zip(due, controllers, tested, strict=True):
        trial.successes[iteration] = bool(ev.success)
        if checkpoint:
            trial.candidates[str(iteration)] = controller


def _record(
    task: Task,
    trial: _Trial,
    iterations: int,
    test_every_iteration: bool,
    fqe_iterations: int,
    shared_s: float,
) -> dict:
    """The trial's record (its FQE ranking first, with ``fqe_iterations`` > 0); ``wall_s``
    is ``shared_s``, its share of the batch, plus its FQE time."""
    successes = trial.successes
    first = min((i for i, ok in successes.items() if ok), default=None)
    fqe = _fqe(task, trial, fqe_iterations) if fqe_iterations else {}
    return {
        "repetition": trial.repetition,
        "episodes": trial.episodes,
        "transitions": len(trial.data),
        "success_at_iteration": successes,
        "final_success": successes[iterations],
        "any_success": any(successes.values()),
        "first_success_iteration": first if test_every_iteration else None,
        **fqe,
        "wall_s": shared_s + (fqe["fqe"]["wall_s"] if fqe else 0.0),
    }


def _fqe(task: Task, trial: _Trial, fqe_iterations: int) -> dict:
    """``{"fqe": ...}``: the trial's candidates ranked by Fitted Q Evaluation, its choice and
    whether that one succeeded on the test set."""
    started = time.perf_counter()
    ranking = rank_policies(
        task, trial.data, trial.candidates, fqe_iterations, seed=trial.repetition
    )
    chosen = int(ranking[0][0])
    return {
        "fqe": {
            "estimates": dict(ranking),
            "chosen": chosen,
            "success": trial.successes[chosen],
            "wall_s": time.perf_counter() - started,
        }
    }


def table(results: dict) -> str:
    lines = [
        "| random training episodes | " + " | ".join(str(b) for b in results["budgets"]) + " |",
        "|---|" + "---|" * len(results["budgets"]),
        "| NFQ 2005 (paper) | "
        + " | ".join(f"{PAPER[b]}/50 ({2 * PAPER[b]}%)" for b in results["budgets"])
        + " |",
    ]
    any_label = "any iteration" if results.get("test_every_iteration") else "any checkpoint"
    who = "loopfit" if results.get("learner", "nfq") == "nfq" else f"loopfit {results['learner']}"
    if results.get("nfqca_options"):
        who += " (" + ", ".join(f"{k} {v}" for k, v in results["nfqca_options"].items()) + ")"
    labels = [("final", f"{who}, final policy"), ("any", f"{who}, {any_label}")]
    if results.get("fqe"):
        labels.insert(1, ("fqe", f"{who}, FQE's choice of the checkpoints"))
    for key, label in labels:
        cells = []
        for b in results["budgets"]:
            row = results["rows"][str(b)]
            cells.append(f"{row[key]}/{row['trials']} ({100 * row[key] / row['trials']:.0f}%)")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    if results.get("test_every_iteration"):
        lines.append(
            "| first successful iteration (mean) | "
            + " | ".join(
                _mean_cell(results["rows"][str(b)].get("mean_first_success_iteration"))
                for b in results["budgets"]
            )
            + " |"
        )
    lines.append(
        "| mean transitions | "
        + " | ".join(
            f"{results['rows'][str(b)]['mean_transitions']:.0f}" for b in results["budgets"]
        )
        + " |"
    )
    return "\n".join(lines)


def _mean_cell(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def published_comparison(results: dict) -> tuple[list[dict], str]:
    """Per budget, the share of trials whose final policy succeeds beside the paper's."""
    rows = []
    for b in results["budgets"]:
        row = results["rows"].get(str(b))
        if row:
            rows.append(
                {
                    "label": f"{b} episodes",
                    "ours": 100.0 * row["final"] / row["trials"],
                    "published": 2.0 * PAPER[b],
                    "lower_is_better": False,
                }
            )
    return rows, "successful trials [%]"


def summarise(records: list[dict], budgets: tuple[int, ...], repetitions: int) -> dict:
    rows = {}
    for b in budgets:
        done = [r for r in records if r.get("episodes") == b and r["repetition"] < repetitions]
        firsts = [r["first_success_iteration"] for r in done if r.get("first_success_iteration")]
        rows[str(b)] = {
            "trials": len(done),
            "final": sum(r["final_success"] for r in done),
            "any": sum(r["any_success"] for r in done),
            "mean_transitions": float(np.mean([r["transitions"] for r in done])) if done else 0.0,
            "mean_wall_s": float(np.mean([r["wall_s"] for r in done])) if done else 0.0,
            "mean_first_success_iteration": float(np.mean(firsts)) if firsts else None,
        }
        if any("fqe" in r for r in done):
            rows[str(b)]["fqe"] = sum(r["fqe"]["success"] for r in done)
            rows[str(b)]["mean_fqe_wall_s"] = float(np.mean([r["fqe"]["wall_s"] for r in done]))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description="NFQ 2005 Table 1, pole balancing")
    parser.add_argument("--repetitions", type=int, default=50)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--epochs", type=int, default=300)
    parser.add_argument("--checkpoints", default="10,15", help="iterations also tested")
    parser.add_argument(
        "--test-every-iteration",
        action="store_true",
        help="also test after every iteration until a policy succeeds",
    )
    parser.add_argument(
        "--fqe",
        type=int,
        default=0,
        help="rank the checkpoints' policies by Fitted Q Evaluation of this many iterations",
    )
    parser.add_argument(
        "--learner", choices=("nfq", "nfqca"), default="nfq", help="the learner fitting the data"
    )
    parser.add_argument(
        "--nfqca-options",
        default="",
        help="NFQCA settings as a JSON object, e.g. '{\"reinitialise\": true}' (--learner nfqca)",
    )
    parser.add_argument(
        "--budgets",
        default=",".join(map(str, BUDGETS)),
        help=f"episode budgets to run, comma-separated, of {', '.join(map(str, BUDGETS))}",
    )
    parser.add_argument("--workers", type=int, default=2)
    add_batch_option(parser)
    parser.add_argument("--out", type=Path, default=default_out("nfq-pole-balancing"))
    parser.add_argument("--quick", action="store_true", help="2 repetitions, 50 and 100 episodes")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    try:
        budgets = tuple(int(b) for b in args.budgets.split(","))
    except ValueError:
        parser.error(f"--budgets must be episode counts, got {args.budgets!r}")
    if not budgets or any(b not in BUDGETS for b in budgets):
        valid = ", ".join(map(str, BUDGETS))
        parser.error(f"--budgets must be among {valid}, got {args.budgets!r}")
    if args.quick:
        args.repetitions, args.iterations, budgets = 2, 5, (50, 100)
        args.checkpoints = "3"
        args.out = args.out.with_name(args.out.name + "-quick")
    if min(args.repetitions, args.iterations, args.epochs, args.workers) < 1:
        parser.error("--repetitions, --iterations, --epochs and --workers must be >= 1")
    if args.fqe < 0:
        parser.error(f"--fqe must be an iteration count >= 0, got {args.fqe}")
    checkpoints = tuple(int(c) for c in args.checkpoints.split(",") if c)
    path = args.out / "results.json"
    stored = read_json(path, {})
    settings = {
        "iterations": args.iterations,
        "epochs": args.epochs,
        "checkpoints": checkpoints,
        "test_every_iteration": args.test_every_iteration,
    }
    if args.fqe:  # absent when off, so that runs recorded before the option stay valid
        settings["fqe"] = args.fqe
    if args.learner != "nfq":  # likewise
        settings["learner"] = args.learner
    try:
        nfqca_options = json.loads(args.nfqca_options) if args.nfqca_options else {}
    except json.JSONDecodeError as e:
        parser.error(f"--nfqca-options must be a JSON object, got {args.nfqca_options!r}: {e}")
    if not isinstance(nfqca_options, dict) or (nfqca_options and args.learner != "nfqca"):
        parser.error(
            f"--nfqca-options must be a JSON object and needs --learner nfqca, got "
            f"{args.nfqca_options!r}"
        )
    if nfqca_options:
        try:
            learner_config("nfqca", nfqca_options)
        except (TypeError, ValueError) as e:
            parser.error(f"--nfqca-options: {e}")
        settings["nfqca_options"] = nfqca_options
    same = all(
        stored.get(k, False if k == "test_every_iteration" else None)
        == (list(v) if isinstance(v, tuple) else v)
        for k, v in settings.items()
    )
    records = [r for r in stored.get("per_trial", []) if "error" not in r] if same else []
    done = {(r["repetition"], r["episodes"]) for r in records}
    todo = [(r, b) for r in range(args.repetitions) for b in budgets if (r, b) not in done]
    size = batch_size(parser, args.batch, len(todo), args.workers)
    trial_args = (
        args.iterations,
        args.epochs,
        checkpoints,
        args.test_every_iteration,
        args.fqe,
        args.learner,
        nfqca_options,
    )
    started = time.perf_counter()
    errors: list[dict] = []

    def save(record: dict | None = None) -> dict:
        if record is not None:
            (errors if "error" in record else records).append(record)
            if "error" in record:
                print(f"trial {record['key']}: FAILED {record['error']}", flush=True)
        results = {
            "benchmark": "nfq-pole-balancing",
            "date": time.strftime("%Y-%m-%d"),
            "repetitions": args.repetitions,
            "iterations": args.iterations,
            "epochs": args.epochs,
            "checkpoints": list(checkpoints),
            "test_every_iteration": args.test_every_iteration,
            **({"fqe": args.fqe} if args.fqe else {}),
            **({"learner": args.learner} if args.learner != "nfq" else {}),
            **({"nfqca_options": nfqca_options} if nfqca_options else {}),
            "budgets": list(budgets),
            "workers": args.workers,
            "environment": environment_info(),
            "wall_s": stored.get("wall_s", 0.0) + time.perf_counter() - started,
            "rows": summarise(records, budgets, args.repetitions),
            "paper": {str(k): v for k, v in PAPER.items()},
            "errors": errors,
            "per_trial": sorted(records, key=lambda r: (r["episodes"], r["repetition"])),
        }
        write_json(path, results)
        return results

    if not args.report_only and todo:
        print(
            f"{len(todo)} trials to run in lockstep batches of {size} ({len(done)} found finished)",
            flush=True,
        )
        run_batches(run_trials, todo, size, trial_args, args.workers, on_trial=save)
    results = save()
    publish(args.out)
    print(table(results))
    print(f"\nwritten: {path}; wall time {results['wall_s']:.0f} s on {args.workers} workers")


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
