"""The outer loop of one learning run: collect, store, fit, evaluate, record.

Iterative collection after Riedmiller 2005 ("Neural fitted Q iteration", ECML): a round of
training episodes (:mod:`loopfit.experiment.rounds`) is appended to the transitions, the
learner runs ``iterations_per_episode`` iterations on all of them, the greedy policy is tested
on the task's test set, and everything is written to the run directory as it goes
(:mod:`loopfit.experiment.rundir`), so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from loopfit.data.store import TransitionStore, read_transitions
from loopfit.data.transitions import Transitions
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.rounds import (
    collect_round,
    initial_transitions,
    join_stats,
    prior_controller,
)
from loopfit.experiment.rundir import (
    LearnSummary,
    MetricsLog,
    RunDirectory,
    environment_info,
    record_policy,
)
from loopfit.learn.base import BatchLearner
from loopfit.learn.registry import make_learner
from loopfit.metrics import Evaluation, evaluate
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class EpisodeReport:
    """Passed to the progress callback after every round."""

    episode: int
    episodes: int
    episode_cost: float
    evaluation: Evaluation | None
    summary: LearnSummary


def learn(
    config: LearnConfig,
    out: str | Path,
    *,
    force: bool = False,
    resume: bool = False,
    callback: Callable[[EpisodeReport], None] | None = None,
    task: Task | None = None,
    tensorboard: str | Path | None = None,
) -> LearnSummary:
    """Learn a controller with iterative collection, writing ``out`` as it goes.

    ``out`` must not hold an earlier run unless ``force`` (start afresh, deleting it) or
    ``resume`` (continue from its stored transitions and network; the config is read from it,
    only ``episodes`` is taken from ``config``). ``task`` is the configured task when the
    caller has built it already (the command line does, to check the name); the config's
    ``gamma``, where set, replaces its discount. ``tensorboard`` is a folder for TensorBoard
    scalars of every metrics row (the optional ``tensorboard`` extra).
    """
    run = RunDirectory(out)
    run.prepare(force=force, resume=resume)
    if resume:
        config = dataclasses.replace(LearnConfig.load(run.config), episodes=config.episodes)
    config.save(run.config)

    task = config.make_task(task)
    learner = make_learner(config.learner, task, config.settings, seed=config.seed)
    store, summary = _start(config, run, task, learner, resume)
    prior = prior_controller(config, task, learner.continuous_actions)
    test_starts = task.test_start_states()
    dt_s = task.plant.dt_s
    started = time.perf_counter() - summary.wall_s
    episode = summary.episodes
    with MetricsLog(run.metrics, resume, tensorboard) as metrics:
        while episode < config.episodes:
            n = min(config.episodes_per_round, config.episodes - episode)
            rollouts = collect_round(config, task, learner, prior, episode, n)
            data = store.append(Transitions.concat(r.transitions for r in rollouts))
            mse = learner.iterate(data, config.iterations_per_episode)
            run.save_networks(learner, "latest")
            episode += n
            summary.episodes, summary.cycles_total = episode, len(data)

            evaluation = None
            if episode % config.evaluate_every < n or episode == config.episodes:
                evaluation = evaluate(
                    task,
                    learner.controller(),
                    test_starts,
                    stop_on_failure=config.stop_eval_on_failure,
                )
                record_policy(summary, evaluation, dt_s, learner, run)
            summary.wall_s = time.perf_counter() - started
            stats = join_stats([r.stats for r in rollouts])
            collapsed = getattr(learner, "collapsed_share", float("nan"))
            metrics.write_round(summary, stats, episode, mse, evaluation, dt_s, collapsed)
            run.write_summary(summary)
            if callback is not None:
                cost = float(stats.total_cost[-1])
                callback(EpisodeReport(episode, config.episodes, cost, evaluation, summary))
    run.write_summary(summary)
    return summary


def _start(
    config: LearnConfig, run: RunDirectory, task: Task, learner: BatchLearner, resume: bool
) -> tuple[TransitionStore, LearnSummary]:
    """The transition store and summary the run starts from: empty, the stored ones of a
    resumed run (its latest networks loaded into ``learner``), or the ``initial_data``. The
    summary's ``episodes`` is the number of the first episode to collect."""
    plant = task.plant
    store = TransitionStore(
        run.transitions, plant.state_names, [v.name for v in plant.input_variables]
    )
    summary = LearnSummary(task=config.task, seed=config.seed, environment=environment_info())
    if resume and run.transitions.exists():
        store.data = read_transitions(run.transitions)
        start_episode = int(store.data.episode.max()) + 1 if len(store.data) else 0
        if run.network.exists():
            learner.load_networks(run.load_networks(learner, "latest"))
        if run.summary.exists():
            summary = run.load_summary()
            summary.environment = environment_info()
        summary.episodes, summary.cycles_total = start_episode, len(store.data)
    elif config.initial_data is not None:
        reused = initial_transitions(config.initial_data, task)
        store.append(reused)
        start_episode = int(reused.episode.max()) + 1 if len(reused) else 0
        summary.episodes, summary.cycles_total = start_episode, len(reused)
    return store, summary
