"""Lockstep trials: K runs of one learning protocol advanced together, one round at a time.

Every round, all unfinished trials collect their training episodes, store them, fit, are
tested and record (the steps of :class:`~loopfit.experiment.run.Trial`, the loop of
Riedmiller 2005, "Neural fitted Q iteration", ECML). Each trial keeps its own seed, data,
records and run directory, and ends as it would running alone with
:func:`~loopfit.experiment.run.learn`; a trial with fewer ``episodes`` drops out of the batch
when it is done.

The three places where the K trials' computation can be batched:

1. collection goes through :func:`collect_round_together`: the training episodes of all
   trials on one task run in one closed loop, each trial's a block of rows under its own
   controller, exploring and drawing noise with its own Generator;
2. fitting goes through :func:`fit_together`: NFQ's iterations are split into
   :meth:`~loopfit.learn.nfq.NFQ.patterns` and :meth:`~loopfit.learn.nfq.NFQ.fitted`, so that
   the networks of all NFQ trials are fitted in one call, and NFQCA's into its critics'
   patterns, their fits in one call, and its actors' fits (in one
   :func:`~loopfit.learn.nfqca.fit_actors` with the batched actor kernel); other learners
   iterate one by one;
   :func:`iterate_together` does the same for K learners iterating offline on fixed data;
3. evaluation goes through :func:`evaluate_together`, one call for all trials due a test.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.control.base import Controller, stack_controllers
from loopfit.data.transitions import Transitions
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.rounds import Collection, run_collection
from loopfit.experiment.run import EpisodeReport, Trial
from loopfit.experiment.rundir import LearnSummary
from loopfit.learn.base import BatchLearner
from loopfit.learn.fitting import FitResult, RpropFitter
from loopfit.learn.network import MLP
from loopfit.learn.nfq import NFQ
from loopfit.learn.nfqca import NFQCA, actor_fit_key
from loopfit.loop import Rollout, run_episodes, split_rollout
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
            collect_round_together(batch)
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


# -- collection ---------------------------------------------------------------------------
def collect_round_together(trials: Sequence[Trial]) -> None:
    """Every trial's training episodes of the round: the collections of one kind (prior,
    greedy, exploring: controllers of one class) of the trials on the same task (and training
    length) in one closed loop, each trial's episodes a block of rows
    with its own controller and Generator (:func:`collect_together`); an online learner's,
    which learns during its episodes, by itself."""
    plans = [trial.plan() for trial in trials]
    rollouts: list[list[Rollout | None]] = [[None] * len(plan) for plan in plans]
    groups: dict[Hashable, list[tuple[int, int]]] = {}
    for k, (trial, plan) in enumerate(zip(trials, plans, strict=True)):
        c = trial.config
        for j, collection in enumerate(plan):
            key = (
                (c.task, c.gamma, c.train_cycles, collection.kind)
                if collection.on_step is None
                else (k, j)
            )
            groups.setdefault(key, []).append((k, j))
    for members in groups.values():
        task = trials[members[0][0]].task
        collections = [plans[k][j] for k, j in members]
        for (k, j), rollout in zip(members, collect_together(task, collections), strict=True):
            rollouts[k][j] = rollout
    for trial, done in zip(trials, rollouts, strict=True):
        trial.collected(done)  # type: ignore[arg-type]


def collect_together(task: Task, collections: Sequence[Collection]) -> list[Rollout]:
    """The rollouts of ``collections`` on ``task``, in one closed loop when there are several:
    their controllers stacked over their blocks of starts (:func:`stack_controllers`), each
    block drawing the task's noise from its own collection's Generator; each rollout equals
    :func:`run_collection`'s of its collection alone."""
    if len(collections) == 1 or any(c.on_step is not None for c in collections):
        return [run_collection(task, c) for c in collections]
    sizes = [len(c.starts) for c in collections]
    rollout = run_episodes(
        task,
        stack_controllers([c.controller for c in collections], sizes),
        np.concatenate([c.starts for c in collections]),
        task.train_cycles,
        rng=[c.rng for c in collections],
        groups=sizes,
        progress="collection (lockstep)",
    )
    return split_rollout(rollout, sizes, [c.first_episode for c in collections])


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
        learners: list[NFQ | NFQCA] = [t.learner for t in now]  # type: ignore[misc]
        for trial, m in zip(now, _iterate_split(learners, [t.data for t in now]), strict=True):
            mse[id(trial)] = m
    for trial in together:
        trial.fitted(mse[id(trial)])


def iterate_together(
    learners: Sequence[BatchLearner], datasets: Sequence[Transitions]
) -> list[float]:
    """One iteration of every learner on its data (``learners[k]`` on ``datasets[k]``);
    returns each one's fit MSE. Each ends as its own ``iterate(data, 1)`` leaves it (to the
    bit, except NFQCA actors of the batched kernel: to float32 rounding): the NFQ and NFQCA
    learners (:func:`_splits_iterations`) with their networks fitted together
    (:func:`_iterate_split`), any other by its own ``iterate``."""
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
    nfqs: list[NFQ | NFQCA] = [learners[k] for k in split]  # type: ignore[misc]
    for k, m in zip(split, _iterate_split(nfqs, [datasets[k] for k in split]), strict=True):
        mse[k] = m
    return mse


def _iterate_split(learners: Sequence[NFQ | NFQCA], datasets: Sequence[Transitions]) -> list[float]:
    """One iteration of every NFQ and NFQCA learner on its data, the NFQ learners' networks
    fitted together (:func:`_iterate_nfq`), the NFQCA learners' critics and actors
    (:func:`_iterate_nfqca`); returns each one's MSE."""
    mse = [float("nan")] * len(learners)
    for kind, iterate in ((NFQ, _iterate_nfq), (NFQCA, _iterate_nfqca)):
        members = [k for k, learner in enumerate(learners) if isinstance(learner, kind)]
        chosen = [learners[k] for k in members]
        for k, m in zip(members, iterate(chosen, [datasets[k] for k in members]), strict=True):
            mse[k] = m
    return mse


def _iterate_nfq(learners: Sequence[NFQ], datasets: Sequence[Transitions]) -> list[float]:
    """One NFQ iteration of every learner on its data, as :meth:`NFQ.patterns`, the fits of
    all the jobs (:func:`fit_jobs`), then :meth:`NFQ.fitted`; returns each one's MSE."""
    jobs = [learner.patterns(data) for learner, data in zip(learners, datasets, strict=True)]
    return [
        learner.fitted(job, results)
        for learner, job, results in zip(learners, jobs, fit_jobs(learners, jobs), strict=True)
    ]


@dataclass(frozen=True)
class _CriticJob:
    """An NFQCA critic's fit, in the form :func:`fit_jobs` takes."""

    nets: list[MLP]
    inputs: np.ndarray
    targets: np.ndarray


def _iterate_nfqca(learners: Sequence[NFQCA], datasets: Sequence[Transitions]) -> list[float]:
    """One NFQCA iteration of every learner on its data: :meth:`NFQCA.critic_patterns`, the
    critics' fits (:func:`fit_jobs`), the actors' fits (:meth:`NFQCA.fit_actors_of`, those
    that can run as one computation together), then :meth:`NFQCA.actor_fitted`; returns each
    one's critic MSE."""
    jobs = []
    for learner, data in zip(learners, datasets, strict=True):
        patterns = learner.critic_patterns(data)
        jobs.append(_CriticJob([learner.critic], patterns.inputs, patterns.targets))
    mse = [results[0].final_mse for results in fit_jobs(learners, jobs)]
    groups: dict[Hashable, list[int]] = {}
    for k, learner in enumerate(learners):
        groups.setdefault(actor_fit_key(learner), []).append(k)
    for members in groups.values():
        chosen = [learners[k] for k in members]
        observations = [learners[k].actor_observations(datasets[k]) for k in members]
        for learner, result in zip(chosen, NFQCA.fit_actors_of(chosen, observations), strict=True):
            learner.actor_fitted([result])
    return mse


def _splits_iterations(learner: object) -> bool:
    """Whether ``learner`` iterates as NFQ or NFQCA does, in the steps the lockstep runner
    takes apart (a subclass with its own ``iterate`` does not)."""
    if isinstance(learner, NFQ):
        return type(learner).iterate is NFQ.iterate
    return isinstance(learner, NFQCA) and type(learner).iterate is NFQCA.iterate


def fit_jobs(learners: Sequence[Any], jobs: Sequence[Any]) -> list[list[FitResult]]:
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
