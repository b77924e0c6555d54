"""The outer loop of one learning run and its run directory.

``runs/<name>/`` holds (written as the run goes, so an interruption loses nothing):

* ``config.yaml``          the :class:`LearnConfig`
* ``transitions.parquet``  every transition, rewritten atomically after each episode
* ``metrics.csv``          one row per episode (flushed as written)
* ``network.safetensors``  the latest Q network (with input scaling and topology)
* ``best.safetensors``     the best successful policy's network, once there is one
* ``summary.json``         the NFQ 2005 Table 3 bookkeeping, seeds, versions, wall time
* ``plots/``               learning curve and test trajectories (see :mod:`loopfit.report`)
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import os
import platform
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from loopfit import __version__
from loopfit.control.base import ClippedController, Controller, on_action_set
from loopfit.data.relabel import relabel
from loopfit.data.store import TransitionStore, read_transitions
from loopfit.data.transitions import Transitions
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.tensorboard import TensorBoardLog
from loopfit.learn.base import BatchLearner
from loopfit.learn.models import Model, load_model
from loopfit.learn.registry import learner_class, make_learner
from loopfit.loop import EpisodeStats, Rollout, run_episodes
from loopfit.metrics import Evaluation, evaluate
from loopfit.tasks.base import Task

METRICS_COLUMNS = (
    "episode",
    "cycles_total",
    "interaction_time_s",
    "episode_cycles",
    "episode_cost",
    "episode_failed",
    "nfq_mse",
    "collapsed_share",
    "eval_success",
    "eval_failures",
    "eval_ended_in_goal",
    "eval_mean_cycles_outside_goal",
    "eval_complete",
    "wall_s",
)
"""Columns of ``metrics.csv``. ``collapsed_share`` (NFQ and NFQCA; empty for the others) is
the learner's :func:`loopfit.learn.base.collapsed_share` after the episode's fits. A resumed run
keeps the columns its file was started with (:func:`metrics_columns`)."""


def metrics_columns(path: Path, resume: bool) -> tuple[str, ...]:
    """The columns to write to the metrics file at ``path``: :data:`METRICS_COLUMNS` for a new
    file, the existing header when ``resume`` appends to a file written by an older version
    (one without ``collapsed_share``, say), so that every row matches its header."""
    if not (resume and path.exists()):
        return METRICS_COLUMNS
    with open(path, newline="") as f:
        header = next(csv.reader(f), None)
    return tuple(header) if header else METRICS_COLUMNS


@dataclass
class PolicyRecord:
    """A policy of NFQ 2005 Table 3: after how many episodes, cycles, seconds, at what cost.

    ``cost`` is the mean number of test cycles outside the goal for a task with a goal (NFQ
    2005's figure), and the mean summed immediate cost of the test episodes for a task without
    one (the pendulum swing-up, where every cycle lies outside the non-existent goal).
    """

    episode: int
    cycles: int
    interaction_time_s: float
    cost: float


@dataclass
class LearnSummary:
    """What a run reports: the first successful and the best policy, and totals."""

    task: str
    seed: int
    episodes: int = 0
    cycles_total: int = 0
    first_success: PolicyRecord | None = None
    best: PolicyRecord | None = None
    wall_s: float = 0.0
    environment: dict[str, str] = field(default_factory=dict)
    data: str | None = None  # the stored transitions an offline run learned from
    # how an offline run chose its policy without testing each (``learn_offline(select="fqe")``)
    selection: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LearnSummary:
        data = dict(data)
        for key in ("first_success", "best"):
            if data.get(key) is not None:
                data[key] = PolicyRecord(**data[key])
        return cls(**data)


@dataclass(frozen=True)
class EpisodeReport:
    """Passed to the progress callback after every episode."""

    episode: int
    episodes: int
    episode_cost: float
    evaluation: Evaluation | None
    summary: LearnSummary


class RunDirectory:
    """Paths of one run directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    config = property(lambda self: self.path / "config.yaml")
    transitions = property(lambda self: self.path / "transitions.parquet")
    metrics = property(lambda self: self.path / "metrics.csv")
    network = property(lambda self: self.path / "network.safetensors")
    best_network = property(lambda self: self.path / "best.safetensors")
    summary = property(lambda self: self.path / "summary.json")
    plots = property(lambda self: self.path / "plots")

    def exists(self) -> bool:
        return self.path.exists() and any(self.path.iterdir())

    def load_summary(self) -> LearnSummary:
        return LearnSummary.from_dict(json.loads(self.summary.read_text()))

    def network_file(self, name: str, index: int, which: str) -> Path:
        """Where network ``name`` (the learner's ``index``-th) of the latest/best policy lives."""
        stem = "network" if which == "latest" else "best"
        return self.path / (f"{stem}.safetensors" if index == 0 else f"{stem}-{name}.safetensors")

    def save_networks(self, learner: BatchLearner, which: str) -> None:
        self.save_models(learner.networks(), which)

    def save_models(self, models: dict[str, Model], which: str) -> None:
        """Store ``models`` (a learner's :meth:`networks`, main one first) as latest or best."""
        for index, (name, net) in enumerate(models.items()):
            _save_network(net, self.network_file(name, index, which))

    def load_learner_class(self) -> tuple[LearnConfig, Task, type[BatchLearner]]:
        config = LearnConfig.load(self.config)
        return config, config.make_task(), learner_class(config.learner)

    def load_networks(self, learner: BatchLearner, which: str) -> dict[str, Model]:
        """The stored models of ``learner``'s kind for the latest or best policy."""
        return {
            name: load_model(self.network_file(name, index, which))
            for index, name in enumerate(learner.networks())
        }

    def load_controller(self, which: str = "best") -> Controller:
        """The greedy controller of the best (falling back to the latest) or latest networks."""
        if which not in ("best", "latest"):
            raise ValueError(f"which must be 'best' or 'latest', got {which!r}")
        config, task, cls = self.load_learner_class()
        names = list(cls(task, config.learner_settings(), seed=config.seed).networks())
        if which == "best" and not self.best_network.exists():
            which = "latest"
        paths = {name: self.network_file(name, i, which) for i, name in enumerate(names)}
        missing = [p.name for p in paths.values() if not p.exists()]
        if missing:
            raise FileNotFoundError(
                f"{self.path} holds no network yet ({', '.join(missing)} missing)"
            )
        return cls.controller_from_networks(task, {n: load_model(p) for n, p in paths.items()})


def environment_info() -> dict[str, str]:
    return {
        "loopfit": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "node": platform.node(),
    }


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _save_network(net: Model, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    net.save(tmp)
    os.replace(tmp, path)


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
    ``resume`` (continue from its stored transitions and network; the config is read from it).
    ``task`` is the configured task when the caller has built it already (the command line
    does, to check the name); the config's ``gamma``, where set, replaces its discount.
    ``tensorboard`` is a folder for TensorBoard scalars of every metrics row (the optional
    ``tensorboard`` extra; :class:`loopfit.experiment.tensorboard.TensorBoardLog`).
    """
    run = RunDirectory(out)
    if force and resume:
        raise ValueError("choose either force (start afresh) or resume (continue), not both")
    if run.exists() and not (force or resume):
        raise FileExistsError(
            f"output folder {run.path} already holds a run; pass --force to overwrite it "
            "or --resume to continue it"
        )
    if resume and not run.config.exists():
        raise FileNotFoundError(f"cannot resume: {run.config} does not exist")
    if force and run.path.exists():
        shutil.rmtree(run.path)
    run.path.mkdir(parents=True, exist_ok=True)
    if resume:
        stored = LearnConfig.load(run.config)
        config = LearnConfig.from_dict({**stored.to_dict(), "episodes": config.episodes})
    config.save(run.config)

    task = config.make_task(task)
    learner = make_learner(config.learner, task, config.learner_settings(), seed=config.seed)
    plant = task.plant
    store = TransitionStore(
        run.transitions, plant.state_names, [v.name for v in plant.input_variables]
    )
    summary = LearnSummary(task=config.task, seed=config.seed, environment=environment_info())
    start_episode = 0
    if resume and run.transitions.exists():
        store.data = read_transitions(run.transitions)
        start_episode = int(store.data.episode.max()) + 1 if len(store.data) else 0
        if run.network.exists():
            learner.load_networks(run.load_networks(learner, "latest"))
        if run.summary.exists():
            summary = run.load_summary()
            summary.environment = environment_info()
        summary.episodes = start_episode
        summary.cycles_total = len(store.data)
    elif config.initial_data is not None:
        reused = _initial_transitions(config.initial_data, task)
        store.append(reused)
        start_episode = int(reused.episode.max()) + 1 if len(reused) else 0
        summary.episodes, summary.cycles_total = start_episode, len(reused)
    prior = _prior_controller(config, task, learner.continuous_actions)
    new_metrics = not run.metrics.exists() or not resume
    columns = metrics_columns(run.metrics, resume)
    test_starts = task.test_start_states()
    started = time.perf_counter() - summary.wall_s

    board = None
    if tensorboard is not None:
        board = TensorBoardLog(tensorboard)
    with (
        open(run.metrics, "w" if new_metrics else "a", newline="") as metrics_file,
        contextlib.closing(board) if board is not None else contextlib.nullcontext(),
    ):
        writer = csv.DictWriter(metrics_file, fieldnames=columns, extrasaction="ignore", restval="")
        if new_metrics:
            writer.writeheader()
        episode = start_episode
        while episode < config.episodes:
            n_round = min(config.episodes_per_round, config.episodes - episode)
            rollouts = _collect_round(config, task, learner, prior, episode, n_round)
            data = store.append(Transitions.concat(r.transitions for r in rollouts))
            mse = learner.iterate(data, config.iterations_per_episode)
            run.save_networks(learner, "latest")

            episode += n_round
            summary.episodes = episode
            summary.cycles_total = len(data)
            evaluation = None
            if episode % config.evaluate_every < n_round or episode == config.episodes:
                evaluation = evaluate(
                    task,
                    learner.controller(),
                    test_starts,
                    stop_on_failure=config.stop_eval_on_failure,
                )
                _update_records(summary, evaluation, plant.dt_s, learner, run)
            summary.wall_s = time.perf_counter() - started
            stats = _join_stats([r.stats for r in rollouts])
            for i in range(n_round):
                last = i == n_round - 1
                row = _metrics_row(
                    summary,
                    stats,
                    i,
                    episode - n_round + i + 1,
                    mse if last else float("nan"),
                    evaluation if last else None,
                    plant.dt_s,
                    getattr(learner, "collapsed_share", float("nan")) if last else float("nan"),
                )
                writer.writerow(row)
                if board is not None:
                    board.write(row)
            metrics_file.flush()
            _atomic_write_text(run.summary, json.dumps(summary.to_dict(), indent=2))
            if callback is not None:
                callback(
                    EpisodeReport(
                        episode,
                        config.episodes,
                        float(stats.total_cost[-1]),
                        evaluation,
                        summary,
                    )
                )
    _atomic_write_text(run.summary, json.dumps(summary.to_dict(), indent=2))
    return summary


def _collect_round(
    config: LearnConfig,
    task: Task,
    learner: BatchLearner,
    prior: Controller | None,
    first_episode: int,
    n: int,
) -> list[Rollout]:
    """The episodes ``first_episode .. first_episode + n - 1`` of one collection round.

    Each episode's start draws from its own Generator seeded by (seed, episode id); a batch of
    episodes run together draws its exploration and noise from its first episode's (with one
    episode per round this is NFQ 2005's protocol, reproduced exactly). An episode before
    ``prior_episodes`` runs the prior controller; of the others, the first
    ``greedy_per_round`` of the round run greedily (the learner's ``collecting_controller``)
    and the rest with exploration ``epsilon``;
    an online learner runs every episode with its exploring controller and learns from every
    cycle of it (prior episodes included). Episodes with the same controller run batched in
    one closed loop.
    """
    groups: dict[str, list[int]] = {}
    for i in range(n):
        episode = first_episode + i
        if prior is not None and episode < config.prior_episodes:
            kind = "prior"
        elif learner.online:
            kind = "explore"  # an online learner explores by its own schedule and learns
        elif i < config.greedy_per_round or config.epsilon == 0:
            kind = "greedy"
        else:
            kind = "explore"
        groups.setdefault(kind, []).append(episode)
    rollouts = []
    for kind, episodes in groups.items():
        rngs = [np.random.default_rng([config.seed, e]) for e in episodes]
        starts = np.concatenate(
            [_train_start(config, task, rng, e) for rng, e in zip(rngs, episodes, strict=True)]
        )
        rng = rngs[0]
        if kind == "prior":
            controller: Controller = prior  # type: ignore[assignment]
        elif kind == "greedy":
            controller = learner.collecting_controller(rng)
        else:
            controller = learner.exploring_controller(config.epsilon, rng)
        on_step = learner.observe if learner.online else None  # type: ignore[attr-defined]
        rollouts.append(
            run_episodes(
                task,
                controller,
                starts,
                task.train_cycles,
                first_episode_id=episodes[0],
                rng=rng,
                on_step=on_step,
                progress=f"collection ({kind})",
            )
        )
    return rollouts


def _train_start(
    config: LearnConfig, task: Task, rng: np.random.Generator, episode: int
) -> np.ndarray:
    """One training start; within a growing start set while ``episode < growing_starts``."""
    start = task.sample_train_starts(rng, 1)
    if episode >= config.growing_starts:
        return start
    fraction = config.growing_starts_from + (1.0 - config.growing_starts_from) * (
        episode / config.growing_starts
    )
    box = task.train_starts
    low, high = np.asarray(box.low, dtype=float), np.asarray(box.high, dtype=float)
    centre = np.where(np.isfinite(low) & np.isfinite(high), (low + high) / 2, start[0])
    if task.goal is not None:
        g_low, g_high = np.asarray(task.goal.low, float), np.asarray(task.goal.high, float)
        bounded = np.isfinite(g_low) & np.isfinite(g_high)
        goal_centre = np.where(
            bounded, (np.where(bounded, g_low, 0) + np.where(bounded, g_high, 0)) / 2, 0.0
        )
        inside = bounded & (goal_centre >= low) & (goal_centre <= high)
        centre = np.where(inside, goal_centre, centre)
    return centre + fraction * (start - centre)


def _join_stats(parts: list[EpisodeStats]) -> EpisodeStats:
    """The episode statistics of several batches, in episode order of the round."""
    if len(parts) == 1:
        return parts[0]
    return EpisodeStats(
        **{
            f.name: np.concatenate([getattr(p, f.name) for p in parts])
            for f in dataclasses.fields(EpisodeStats)
        }
    )


def _initial_transitions(path: str, task: Task) -> Transitions:
    """Stored transitions relabelled for ``task``, their episodes renumbered 0, 1, ..."""

    source = Path(path)
    source = source / "transitions.parquet" if source.is_dir() else source
    if not source.exists():
        raise FileNotFoundError(f"no stored transitions at {source}")
    data = relabel(read_transitions(source), task)
    _, renumbered = np.unique(data.episode, return_inverse=True)
    return dataclasses.replace(data, episode=renumbered.astype(np.int64))


def _prior_controller(config: LearnConfig, task: Task, continuous: bool) -> Controller | None:
    """The ``--prior`` controller: as designed for a continuous-action learner (its inputs
    clipped to the task's input bounds), else mapped onto the task's action set."""
    if config.prior is None:
        return None

    from loopfit.experiment.compare import resolve_controller

    _, controller = resolve_controller(task, config.prior)
    if continuous and task.input_bounds is not None:
        return ClippedController(controller, task.input_bounds.low, task.input_bounds.high)
    return on_action_set(controller, task.actions)


def policy_record(
    summary: LearnSummary, evaluation: Evaluation, dt_s: float, has_goal: bool
) -> PolicyRecord:
    """The record of a policy tested now: the run's totals so far and its cost (the mean cycles
    outside the goal for a task with one, else the mean path cost)."""
    return PolicyRecord(
        summary.episodes,
        summary.cycles_total,
        summary.cycles_total * dt_s,
        evaluation.mean_cycles_outside_goal if has_goal else evaluation.mean_cost,
    )


def _update_records(
    summary: LearnSummary,
    evaluation: Evaluation,
    dt_s: float,
    learner: BatchLearner,
    run: RunDirectory,
) -> None:
    if not evaluation.success:
        return
    record = policy_record(summary, evaluation, dt_s, learner.task.goal is not None)
    if summary.first_success is None:
        summary.first_success = record
    if summary.best is None or record.cost < summary.best.cost:
        summary.best = record
        run.save_networks(learner, "best")


def _metrics_row(
    summary: LearnSummary,
    stats: EpisodeStats,
    i: int,
    episode: int,
    mse: float,
    evaluation: Evaluation | None,
    dt_s: float,
    collapsed: float = float("nan"),
) -> dict[str, Any]:
    """The metrics row of episode number ``episode`` (1-based), row ``i`` of ``stats``."""
    row: dict[str, Any] = {
        "episode": episode,
        "cycles_total": summary.cycles_total,
        "interaction_time_s": round(summary.cycles_total * dt_s, 6),
        "episode_cycles": int(stats.length[i]),
        "episode_cost": float(stats.total_cost[i]),
        "episode_failed": bool(stats.failed[i]),
        "nfq_mse": mse,
        "collapsed_share": collapsed,
        "wall_s": round(summary.wall_s, 3),
    }
    if evaluation is not None:
        row.update(
            eval_success=evaluation.success,
            eval_failures=evaluation.failures,
            eval_ended_in_goal=evaluation.ended_in_goal,
            eval_mean_cycles_outside_goal=evaluation.mean_cycles_outside_goal,
            eval_complete=evaluation.complete,
        )
    return row
