"""Offline learning: a batch learner (NFQ by default) from stored transitions.

The plant is not touched while learning (a model-based learner still asks its model), as for the
DC motor controller of Riedmiller et al. 2009 (sect. 5.4), fitted to data collected beforehand.

``learn_offline`` reads a ``transitions.parquet`` (or a run directory holding one), relabels it
with the task's costs and flags (:func:`loopfit.data.relabel`), runs learner iterations on it and
evaluates the greedy policy on the task's test set after each, keeping the first successful and
the best policy as the online loop does. The run directory has the same files as an online run;
its ``metrics.csv`` has one row per iteration (``iteration`` instead of ``episode``).

Testing every iteration needs the plant (or its simulator) after all. ``select="fqe"`` chooses
without it: the policies of a few candidate iterations are kept (and stored, under
``candidates/``), Fitted Q Evaluation (:mod:`loopfit.learn.fqe`) estimates each one's path
cost from the same transitions, and the cheapest estimate becomes the run's best policy. That
policy alone is then tested once on the task's test set, as a check that the choice did not
use (how well FQE chooses: docs/design-notes.md).
"""

from __future__ import annotations

import copy
import csv
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from loopfit.data.relabel import relabel
from loopfit.data.store import TransitionStore, read_transitions
from loopfit.data.transitions import Transitions
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.folders import prepare_output
from loopfit.experiment.rundir import (
    METRICS_COLUMNS,
    LearnSummary,
    RunDirectory,
    environment_info,
    policy_record,
    record_policy,
)
from loopfit.learn.base import BatchLearner
from loopfit.learn.fqe import rank_policies
from loopfit.learn.models import Model
from loopfit.learn.nfq import NFQConfig
from loopfit.learn.registry import make_learner
from loopfit.metrics import Evaluation, evaluate
from loopfit.tasks.base import Task

SELECTIONS = ("test", "fqe")
"""How :func:`learn_offline` chooses the run's best policy: ``test`` every iteration on the
task's test set, or rank a few candidate iterations by Fitted Q Evaluation (module doc)."""

OFFLINE_COLUMNS = ("iteration", *METRICS_COLUMNS[METRICS_COLUMNS.index("nfq_mse") :])
"""Columns of an offline run's ``metrics.csv``: an iteration's row, the fit and test columns of
:data:`~loopfit.experiment.rundir.METRICS_COLUMNS`."""


def _data_file(path: Path) -> Path:
    candidate = path / "transitions.parquet" if path.is_dir() else path
    if not candidate.exists():
        raise FileNotFoundError(f"no stored transitions at {candidate}")
    return candidate


def candidate_iterations(iterations: int, count: int = 4) -> list[int]:
    """``count`` evenly spaced iterations ending at ``iterations`` (30, 4: 8, 15, 22, 30)."""
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count!r}")
    return sorted({max(1, round(iterations * k / count)) for k in range(1, count + 1)})


def learn_offline(
    config: LearnConfig,
    data: str | Path,
    out: str | Path,
    iterations: int = 30,
    force: bool = False,
    select: str = "test",
    candidates: Sequence[int] | None = None,
    fqe_iterations: int = 60,
    fqe: NFQConfig | None = None,
) -> LearnSummary:
    """Fit the configured learner ``iterations`` times on the transitions at ``data``.

    ``select="test"`` tests the greedy policy after every iteration and keeps the first
    successful and the best one. ``select="fqe"`` tests none while learning: the policies after
    the ``candidates`` iterations (default :func:`candidate_iterations`) are ranked by Fitted Q
    Evaluation (settings ``fqe``, default :data:`~loopfit.learn.fqe.FQE_DEFAULTS`) over
    ``fqe_iterations`` iterations from the task's test starts, and the cheapest is stored as
    the best policy. ``summary.selection`` records the ranking (``[iteration, estimated path
    cost]`` pairs, cheapest first), the choice and its one test. Any learner's policy can be
    ranked: one on the task's discrete actions (NFQ, NFVI, NFPI, the tabular ones) or one with
    continuous inputs (NFQCA's actor, valued at its own input by FQE's state-action network).
    """
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations!r}")
    if select not in SELECTIONS:
        raise ValueError(f"select must be one of {', '.join(SELECTIONS)}, got {select!r}")
    chosen_from = _checked_candidates(candidates, iterations) if select == "fqe" else []
    if select == "fqe" and fqe_iterations < 1:
        raise ValueError(f"fqe_iterations must be >= 1, got {fqe_iterations!r}")
    run = RunDirectory(out)
    if run.exists() and not force:
        raise FileExistsError(f"output folder {run.path} already holds a run; pass --force")
    source = _data_file(Path(data))
    task = config.make_task()
    transitions = relabel(read_transitions(source), task)
    learner = make_learner(config.learner, task, config.settings, seed=config.seed)
    prepare_output(run.path, run.config.name, force=force)
    config.save(run.config)
    plant = task.plant
    TransitionStore(
        run.transitions, plant.state_names, [v.name for v in plant.input_variables]
    ).append(transitions)
    summary = LearnSummary(
        task=config.task, seed=config.seed, environment=environment_info(), data=str(source)
    )
    summary.episodes = transitions.n_episodes
    summary.cycles_total = len(transitions)
    test_starts = task.test_start_states()
    kept: dict[int, dict[str, Model]] = {}
    started = time.perf_counter()
    with open(run.metrics, "w", newline="") as metrics_file:
        writer = csv.DictWriter(metrics_file, fieldnames=OFFLINE_COLUMNS)
        writer.writeheader()
        for iteration in range(1, iterations + 1):
            mse = learner.iterate(transitions, 1)
            run.save_networks(learner, "latest")
            row: dict[str, Any] = {
                "iteration": iteration,
                "nfq_mse": mse,
                "collapsed_share": getattr(learner, "collapsed_share", float("nan")),
            }
            if select == "test":
                ev = evaluate(
                    task,
                    learner.controller(),
                    test_starts,
                    stop_on_failure=config.stop_eval_on_failure,
                )
                if record_policy(summary, ev, plant.dt_s, task.goal is not None):
                    run.save_networks(learner, "best")
                row.update(_evaluation_columns(ev))
            elif iteration in chosen_from:
                kept[iteration] = copy.deepcopy(learner.networks())
                candidate_run(run, iteration).save_models(kept[iteration], "latest")
            summary.wall_s = time.perf_counter() - started
            writer.writerow({**row, "wall_s": round(summary.wall_s, 3)})
            metrics_file.flush()
            run.write_summary(summary)
    if select == "fqe":
        _select_by_fqe(
            summary, task, transitions, type(learner), kept, run, fqe_iterations, fqe, config
        )
        summary.wall_s = time.perf_counter() - started
        run.write_summary(summary)
    return summary


def candidate_run(run: RunDirectory, iteration: int) -> RunDirectory:
    """Where ``select="fqe"`` stores the networks of candidate ``iteration`` (created): the
    folder ``candidates/iteration-NNNN`` of the run, with ``network.safetensors`` and the
    learner's other networks named as in a run directory."""
    folder = run.path / "candidates" / f"iteration-{iteration:04d}"
    folder.mkdir(parents=True, exist_ok=True)
    return RunDirectory(folder)


def _checked_candidates(candidates: Sequence[int] | None, iterations: int) -> list[int]:
    chosen = candidate_iterations(iterations) if candidates is None else sorted(set(candidates))
    bad = [k for k in chosen if not isinstance(k, int) or not 1 <= k <= iterations]
    if not chosen or bad:
        raise ValueError(
            f"candidate iterations must be integers in 1..{iterations} (the iterations run), "
            f"got {list(candidates or [])!r}"
        )
    return chosen


def _evaluation_columns(ev: Evaluation) -> dict[str, Any]:
    return {
        "eval_success": ev.success,
        "eval_failures": ev.failures,
        "eval_ended_in_goal": ev.ended_in_goal,
        "eval_mean_cycles_outside_goal": ev.mean_cycles_outside_goal,
        "eval_complete": ev.complete,
    }


def _select_by_fqe(
    summary: LearnSummary,
    task: Task,
    transitions: Transitions,
    learner_class: type[BatchLearner],
    kept: dict[int, dict[str, Model]],
    run: RunDirectory,
    fqe_iterations: int,
    fqe: NFQConfig | None,
    config: LearnConfig,
) -> None:
    """Rank the ``kept`` policies by FQE, store the cheapest as best, test it once."""

    started = time.perf_counter()
    policies = {
        str(k): learner_class.controller_from_networks(task, models) for k, models in kept.items()
    }
    ranking = rank_policies(task, transitions, policies, fqe_iterations, fqe, seed=config.seed)
    chosen = int(ranking[0][0])
    run.save_models(kept[chosen], "best")
    fqe_wall_s = time.perf_counter() - started
    ev = evaluate(
        task,
        policies[str(chosen)],
        task.test_start_states(),
        stop_on_failure=config.stop_eval_on_failure,
    )
    record = policy_record(summary, ev, task.plant.dt_s, task.goal is not None)
    summary.selection = {
        "by": "fqe",
        "fqe_iterations": fqe_iterations,
        "ranking": [[int(k), cost] for k, cost in ranking],  # cheapest first
        "chosen_iteration": chosen,
        "fqe_wall_s": round(fqe_wall_s, 3),
        "test": {
            **{k.removeprefix("eval_"): v for k, v in _evaluation_columns(ev).items()},
            # a test stopped at the first failure has no meaningful mean cost
            "cost": record.cost if ev.complete else None,
        },
    }
    if ev.success:  # the one tested policy: the first successful and the best alike
        summary.first_success = summary.best = record
