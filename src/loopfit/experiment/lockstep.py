"""Lockstep trials: K runs of one learning protocol advanced together, one round at a time.

Every round, all unfinished trials collect their training episodes, store them, fit, are
tested and record (the steps of :class:`~loopfit.experiment.run.Trial`, the loop of
Riedmiller 2005, "Neural fitted Q iteration", ECML). Each trial keeps its own seed, data,
records and run directory, and ends as it would running alone with
:func:`~loopfit.experiment.run.learn`; a trial with fewer ``episodes`` drops out of the batch
when it is done.

The three places where the K trials' computation can be batched:

1. collection runs per trial: one batched closed loop for all K trials would need a controller
   per block of rows (each trial's own policy and exploration Generator);
2. fitting goes through :func:`fit_together`: NFQ's iterations are split into
   :meth:`~loopfit.learn.nfq.NFQ.patterns` and :meth:`~loopfit.learn.nfq.NFQ.fitted`, so that
   the networks of all NFQ trials are fitted in one call (other learners iterate one by one);
   :func:`iterate_together` does the same for K learners iterating offline on fixed data;
3. evaluation goes through :func:`evaluate_together`, one call for all trials due a test.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Hashable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.control.base import Controller
from loopfit.data.transitions import Transitions
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.run import EpisodeReport, Trial
from loopfit.experiment.rundir import LearnSummary
from loopfit.learn.base import BatchLearner
from loopfit.learn.fitting import FitResult, RpropFitter
from loopfit.learn.network import MLP
from loopfit.learn.nfq import NFQ, FitJob
from loopfit.metrics import Evaluation, evaluate_many
from loopfit.tasks.base import Task


def learn_many(
    configs: Sequence[LearnConfig],
    outs: Sequence[str | Path],
    *,
    force: bool | Sequence[bool] = False,
    resume: bool | Sequence[bool] = False,
    callback: Callable[[int, EpisodeReport], None] | None = None,
) -> list[LearnSummary]:
    """Learn with every config of ``configs`` in lockstep, trial k writing ``outs[k]``.

    ``force`` and ``resume`` (one for all, or one per trial) prepare each run directory as in
    :func:`~loopfit.experiment.run.learn`. ``callback(k, report)`` follows every round of
    trial k. Returns the trials' summaries, in order.
    """
    if len(configs) != len(outs):
        raise ValueError(
            f"learn_many needs one output folder per config, got {len(configs)} "
            f"configs and {len(outs)} folders"
        )
    forces = _per_trial(force, len(configs), "force")
    resumes = _per_trial(resume, len(configs), "resume")
    with contextlib.ExitStack() as stack:
        trials = [
            stack.enter_context(Trial(config, out, force=f, resume=r))
            for config, out, f, r in zip(configs, outs, forces, resumes, strict=True)
        ]
        active = [k for k, trial in enumerate(trials) if not trial.done]
        while active:
            batch = [trials[k] for k in active]
            for trial in batch:
                trial.collect()
            fit_round(batch)
            for k, trial, evaluation in zip(active, batch, evaluate_round(batch), strict=True):
                report = trial.record(evaluation)
                if callback is not None:
                    callback(k, report)
            active = [k for k in active if not trials[k].done]
    return [trial.finish() for trial in trials]


def _per_trial(value: bool | Sequence[bool], n: int, name: str) -> list[bool]:
    """``value`` for each of ``n`` trials: one flag for all, or one per trial."""
    if isinstance(value, bool):
        return [value] * n
    flags = [bool(v) for v in value]
    if len(flags) != n:
        raise ValueError(f"learn_many needs one {name} flag per config, got {len(flags)} for {n}")
    return flags


# -- fitting ------------------------------------------------------------------------------
def fit_round(trials: Sequence[Trial]) -> None:
    """The round's learning of every trial: the NFQ trials' iterations with their networks
    fitted together (:func:`iterate_together`), the others' by their own ``iterate``."""
    together = [t for t in trials if _splits_iterations(t.learner)]
    for trial in trials:
        if trial not in together:
            trial.fit()
    mse = {id(t): float("nan") for t in together}
    iterations = max((t.config.iterations_per_episode for t in together), default=0)
    for i in range(iterations):
        now = [t for t in together if i < t.config.iterations_per_episode]
        learners: list[NFQ] = [t.learner for t in now]  # type: ignore[misc]
        for trial, m in zip(now, _iterate_split(learners, [t.data for t in now]), strict=True):
            mse[id(trial)] = m
    for trial in together:
        trial.fitted(mse[id(trial)])


def iterate_together(
    learners: Sequence[BatchLearner], datasets: Sequence[Transitions]
) -> list[float]:
    """One iteration of every learner on its data (``learners[k]`` on ``datasets[k]``);
    returns each one's fit MSE. Each ends exactly as its own ``iterate(data, 1)`` leaves it:
    the NFQ learners (:func:`_splits_iterations`) with their networks fitted together
    (:func:`fit_jobs`), any other by its own ``iterate``."""
    if len(learners) != len(datasets):
        raise ValueError(
            f"iterate_together needs one dataset per learner, got {len(learners)} learners "
            f"and {len(datasets)} datasets"
        )
    mse = [float("nan")] * len(learners)
    split: list[int] = []
    for k, (learner, data) in enumerate(zip(learners, datasets, strict=True)):
        if _splits_iterations(learner):
            split.append(k)
        else:
            mse[k] = learner.iterate(data, 1)
    nfqs: list[NFQ] = [learners[k] for k in split]  # type: ignore[misc]
    for k, m in zip(split, _iterate_split(nfqs, [datasets[k] for k in split]), strict=True):
        mse[k] = m
    return mse


def _iterate_split(learners: Sequence[NFQ], datasets: Sequence[Transitions]) -> list[float]:
    """One NFQ iteration of every learner on its data, as :meth:`NFQ.patterns`, the fits of
    all the jobs (:func:`fit_jobs`), then :meth:`NFQ.fitted`; returns each one's MSE."""
    jobs = [learner.patterns(data) for learner, data in zip(learners, datasets, strict=True)]
    return [
        learner.fitted(job, results)
        for learner, job, results in zip(learners, jobs, fit_jobs(learners, jobs), strict=True)
    ]


def _splits_iterations(learner: object) -> bool:
    """Whether ``learner`` iterates as NFQ does, by :meth:`NFQ.patterns` and
    :meth:`NFQ.fitted` (a subclass with its own ``iterate`` does not)."""
    return isinstance(learner, NFQ) and type(learner).iterate is NFQ.iterate


def fit_jobs(learners: Sequence[NFQ], jobs: Sequence[FitJob]) -> list[list[FitResult]]:
    """The fits of every job's networks (job k of ``learners[k]``), those of interchangeable
    fitters (:func:`fitter_key`) in one :func:`fit_together` call, each job's in its order."""
    groups: dict[Hashable, list[int]] = {}
    for k, learner in enumerate(learners):
        groups.setdefault(fitter_key(learner.fitter), []).append(k)
    results: list[list[FitResult]] = [[] for _ in jobs]
    for members in groups.values():
        nets = [net for k in members for net in jobs[k].nets]
        inputs = [jobs[k].inputs for k in members for _ in jobs[k].nets]
        targets = [jobs[k].targets for k in members for _ in jobs[k].nets]
        fits = iter(fit_together(learners[members[0]].fitter, nets, inputs, targets))
        for k in members:
            results[k] = [next(fits) for _ in jobs[k].nets]
    return results


def fitter_key(fitter: Any) -> Hashable:
    """Fitters with equal keys fit alike and may fit each other's networks: Rprop's with equal
    settings (it keeps no state between fits); any other only its own (Adam's shuffling
    Generator runs on from fit to fit, so it batches one trial's networks only)."""
    if type(fitter) is RpropFitter:
        return ("rprop", fitter.config)
    return ("own", id(fitter))


def fit_together(
    fitter: Any,
    nets: Sequence[MLP],
    inputs: Sequence[np.ndarray],
    targets: Sequence[np.ndarray],
) -> list[FitResult]:
    """Fit ``nets[k]`` to ``(inputs[k], targets[k])`` in place, for every k.

    A fitter whose ``fit`` is its ``fit_many`` of one network (Rprop with
    ``kernel="compiled"``) fits all of them in one batched call, each ending as its own
    ``fit`` would; any other fitter's ``fit`` runs on them one by one, in order, so a lockstep
    trial always equals the same trial run alone.
    """
    if getattr(getattr(fitter, "config", None), "kernel", "torch") == "compiled":
        return list(fitter.fit_many(list(nets), list(inputs), list(targets)))
    return [fitter.fit(n, x, y) for n, x, y in zip(nets, inputs, targets, strict=True)]


# -- evaluation ---------------------------------------------------------------------------
def evaluate_round(trials: Sequence[Trial]) -> list[Evaluation | None]:
    """Every trial's test of the round (``None`` where none is due), the trials with the same
    test (task, its overrides, stopping at a failure) in one :func:`evaluate_together`."""
    groups: dict[Hashable, list[int]] = {}
    for k, trial in enumerate(trials):
        if trial.evaluation_due():
            c = trial.config
            key = (c.task, c.gamma, c.train_cycles, c.stop_eval_on_failure)
            groups.setdefault(key, []).append(k)
    evaluations: list[Evaluation | None] = [None] * len(trials)
    for members in groups.values():
        first = trials[members[0]]
        controllers = [trials[k].controller() for k in members]
        stop = first.config.stop_eval_on_failure
        tested = evaluate_together(first.task, controllers, first.test_starts, stop)
        for k, evaluation in zip(members, tested, strict=True):
            evaluations[k] = evaluation
    return evaluations


def evaluate_together(
    task: Task, controllers: Sequence[Controller], starts: np.ndarray, stop_on_failure: bool
) -> list[Evaluation]:
    """The test of every controller on ``task`` from ``starts``, in one closed loop
    (:func:`loopfit.metrics.evaluate_many`; each result equals its own ``evaluate``)."""
    return evaluate_many(task, controllers, starts, stop_on_failure=stop_on_failure)


# -- a summary over seeds -----------------------------------------------------------------
def seeds_summary(summaries: Sequence[LearnSummary]) -> dict[str, Any]:
    """Per trial its seed, first successful episode and best cost (``None`` without a
    success), and the median, min and max of both over the trials that succeeded."""
    per_seed = [
        {
            "seed": s.seed,
            "episodes": s.episodes,
            "first_success_episode": None if s.first_success is None else s.first_success.episode,
            "best_cost": None if s.best is None else s.best.cost,
            "best_episode": None if s.best is None else s.best.episode,
        }
        for s in summaries
    ]
    over = {
        key: _spread([row[key] for row in per_seed if row[key] is not None])
        for key in ("first_success_episode", "best_cost")
    }
    successes = sum(row["first_success_episode"] is not None for row in per_seed)
    return {"trials": len(per_seed), "successes": successes, "seeds": per_seed, "over_seeds": over}


def _spread(values: list[float]) -> dict[str, float | None]:
    """Median, min and max of ``values`` (``None`` each for none)."""
    if not values:
        return {"median": None, "min": None, "max": None}
    return {
        "median": float(np.median(values)),
        "min": float(min(values)),
        "max": float(max(values)),
    }
