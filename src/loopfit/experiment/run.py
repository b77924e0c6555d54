"""The outer loop of one learning run: collect, store, fit, evaluate, record.

Iterative collection after Riedmiller 2005 ("Neural fitted Q iteration", ECML): a round of
training episodes (:mod:`loopfit.experiment.rounds`) is appended to the transitions, the
learner runs ``iterations_per_episode`` iterations on all of them, the greedy policy is tested
on the task's test set, and everything is written to the run directory as it goes
(:mod:`loopfit.experiment.rundir`), so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from loopfit.control.base import Controller
from loopfit.data.store import TransitionStore, read_transitions
from loopfit.data.transitions import Transitions
from loopfit.experiment.config import LearnConfig, resumed_config
from loopfit.experiment.rounds import (
    Collection,
    initial_transitions,
    join_stats,
    plan_round,
    prior_controller,
    run_collection,
)
from loopfit.experiment.rundir import (
    LearnSummary,
    MetricsLog,
    RoundCommit,
    RunDirectory,
    environment_info,
    record_policy,
)
from loopfit.learn.base import BatchLearner
from loopfit.learn.registry import make_learner
from loopfit.loop import EpisodeStats, Rollout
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
    scalars of every metrics row (the optional ``tensorboard`` extra). The rounds are the
    steps of one :class:`Trial` (several in lockstep: :func:`loopfit.experiment.lockstep`).
    """
    with Trial(config, out, force=force, resume=resume, task=task, tensorboard=tensorboard) as t:
        while not t.done:
            t.collect()
            t.fit()
            report = t.record(t.evaluate())
            if callback is not None:
                callback(report)
    return t.finish()


class Trial:
    """One learning run between its rounds: its run directory, learner, transition store,
    summary and metrics log, and the steps of a round (:meth:`collect`, :meth:`fit`,
    :meth:`evaluate`, :meth:`record`); a context manager (closing the metrics log).

    Opening one prepares ``out`` as :func:`learn` says (``force``, ``resume``). A round's
    steps run in that order; :meth:`fit` is :meth:`fitted` of the learner's own iterations,
    and :meth:`evaluate` tests :meth:`controller` when :meth:`evaluation_due`, so a driver of
    several trials can do those two steps for all of them together.
    """

    def __init__(
        self,
        config: LearnConfig,
        out: str | Path,
        *,
        force: bool = False,
        resume: bool = False,
        task: Task | None = None,
        tensorboard: str | Path | None = None,
    ) -> None:
        if force and resume:
            raise ValueError("choose either force (start afresh) or resume (continue), not both")
        self.run = RunDirectory(out)
        done = None
        if resume and self.run.config.exists():
            done = self.run.recover()
            config = resumed_config(LearnConfig.load(self.run.config), config, done or 0)
        # everything that can refuse the settings runs before anything is written
        self.config = config
        self.task = config.make_task(task)
        self.learner = make_learner(config.learner, self.task, config.settings, seed=config.seed)
        self.prior = prior_controller(config, self.task, self.learner.continuous_actions)
        self.run.prepare(force=force, resume=resume)
        config.save(self.run.config)
        self.store, self.summary = _start(config, self.run, self.task, self.learner, resume)
        self.test_starts = self.task.test_start_states()
        self.episode = self.summary.episodes
        self._started = time.perf_counter() - self.summary.wall_s
        self.metrics = MetricsLog(self.run.metrics, resume, tensorboard)
        self.rollouts: list[Rollout] = []
        self.n = 0  # the episodes of the current round
        self.data = self.store.data
        self.mse = float("nan")
        if done is None:  # a new run (or one from before commits): its starting point
            self._commit([], best=False)

    def __enter__(self) -> Trial:
        return self

    def __exit__(self, *exc: object) -> None:
        self.metrics.__exit__(*exc)

    @property
    def done(self) -> bool:
        """Whether all ``episodes`` are collected."""
        return self.episode >= self.config.episodes

    @property
    def round_size(self) -> int:
        """The episodes of the next (or current) round."""
        return min(self.config.episodes_per_round, self.config.episodes - self.episode)

    def collect(self) -> None:
        """Collect the round's training episodes and append them to the stored transitions."""
        task = self.task
        self.collected([run_collection(task, c) for c in self.plan()])

    def plan(self) -> list[Collection]:
        """The round's collections (:func:`~loopfit.experiment.rounds.plan_round`), to be run
        and handed to :meth:`collected`, in order."""
        self.n = n = self.round_size
        return plan_round(self.config, self.task, self.learner, self.prior, self.episode, n)

    def collected(self, rollouts: list[Rollout]) -> None:
        """Store the rollouts of :meth:`plan`'s collections (the round's training episodes)."""
        self.rollouts = rollouts
        self.data = self.store.append(Transitions.concat(r.transitions for r in rollouts))

    def fit(self) -> None:
        """Run the learner's ``iterations_per_episode`` iterations on all transitions."""
        self.fitted(self.learner.iterate(self.data, self.config.iterations_per_episode))

    def fitted(self, mse: float) -> None:
        """Close the round's learning (its last fit's ``mse``): store the latest networks and
        count the round's episodes."""
        self.mse = mse
        self.episode += self.n
        self.summary.episodes, self.summary.cycles_total = self.episode, len(self.data)

    def evaluation_due(self) -> bool:
        """Whether the policy is tested after this round (every ``evaluate_every`` episodes
        and after the last)."""
        config = self.config
        return self.episode % config.evaluate_every < self.n or self.episode == config.episodes

    def controller(self) -> Controller:
        """The greedy policy to test."""
        return self.learner.controller()

    def evaluate(self) -> Evaluation | None:
        """The test of the policy on the task's test set when due, else ``None``."""
        if not self.evaluation_due():
            return None
        stop = self.config.stop_eval_on_failure
        return evaluate(self.task, self.controller(), self.test_starts, stop_on_failure=stop)

    def record(self, evaluation: Evaluation | None) -> EpisodeReport:
        """Enter the round in the summary, the metrics and the run directory; the report for
        a progress callback."""
        summary, dt_s = self.summary, self.task.plant.dt_s
        has_goal = self.task.goal is not None
        best = evaluation is not None and record_policy(summary, evaluation, dt_s, has_goal)
        summary.wall_s = time.perf_counter() - self._started
        stats = self._stats()
        collapsed = getattr(self.learner, "collapsed_share", float("nan"))
        rows = self.metrics.round_rows(
            summary, stats, self.episode, self.mse, evaluation, dt_s, collapsed
        )
        self._commit(rows, best)
        self.metrics.mirror(rows)
        cost = float(stats.total_cost[-1])
        return EpisodeReport(self.episode, self.config.episodes, cost, evaluation, summary)

    def _commit(self, rows: list[dict], best: bool) -> None:
        """End the round all or nothing (:meth:`RunDirectory.commit_round`)."""
        networks = self.learner.networks()
        self.run.commit_round(
            RoundCommit(
                latest=networks,
                best=networks if best else None,
                summary=self.summary,
                first_episode=self.episode - len(rows) + 1,
                columns=self.metrics.columns,
                rows=rows,
                learner_state=self.learner.learner_state(),
            )
        )

    def finish(self) -> LearnSummary:
        """The final summary (committed with the last round)."""
        return self.summary

    def _stats(self) -> EpisodeStats:
        return join_stats([r.stats for r in self.rollouts])


def _start(
    config: LearnConfig, run: RunDirectory, task: Task, learner: BatchLearner, resume: bool
) -> tuple[TransitionStore, LearnSummary]:
    """The transition store and summary the run starts from: empty, the committed ones of a
    resumed run (its latest networks and learner state loaded into ``learner``; a run killed
    before its first commit starts afresh), or the ``initial_data``. The summary's
    ``episodes`` is the number of the first episode to collect."""
    plant = task.plant
    store = TransitionStore(
        run.transitions, plant.state_names, [v.name for v in plant.input_variables]
    )
    summary = LearnSummary(task=config.task, seed=config.seed, environment=environment_info())
    if resume and run.summary.exists() and not run.transitions.exists():
        done = run.load_summary().episodes
        if done > 0:
            raise FileNotFoundError(
                f"cannot resume {run.path}: {run.transitions.name} is missing, but the run "
                f"has done {done} episodes; restore the file, or start afresh with --force"
            )
    if resume and run.transitions.exists() and run.summary.exists():
        data = read_transitions(run.transitions)
        summary = run.load_summary()
        summary.environment = environment_info()
        committed = data.episode < summary.episodes  # a round it did not commit is dropped
        store.data = data if committed.all() else data.select(committed)
        if not committed.all():
            store.flush()
        start_episode = int(store.data.episode.max()) + 1 if len(store.data) else 0
        if run.network.exists():
            learner.load_networks(run.load_networks(learner, "latest"))
        state = run.load_learner_state()
        if state is not None:
            learner.load_learner_state(state)
        summary.episodes, summary.cycles_total = start_episode, len(store.data)
    elif config.initial_data is not None:
        reused = initial_transitions(config.initial_data, task)
        store.append(reused)
        start_episode = int(reused.episode.max()) + 1 if len(reused) else 0
        summary.episodes, summary.cycles_total = start_episode, len(reused)
    return store, summary
