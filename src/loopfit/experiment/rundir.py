"""The run directory: what a learning run writes, and reading it back.

``runs/<name>/`` holds (written as the run goes, so an interruption loses nothing):

* ``config.yaml``          the :class:`~loopfit.experiment.config.LearnConfig`
* ``transitions.parquet``  every transition, rewritten atomically after each round
* ``metrics.csv``          one row per episode (:data:`METRICS_COLUMNS`, flushed as written)
* ``network.safetensors``  the latest network (with input scaling and topology); a learner
  with several networks stores the others as ``network-<name>.safetensors``
* ``best.safetensors``     the best successful policy's network(s), once there is one
* ``summary.json``         :class:`LearnSummary`: the first successful and the best policy in
  the bookkeeping of Riedmiller 2005 ("Neural fitted Q iteration", ECML, Table 3), seed,
  versions, wall time
* ``learner-state.json``   what the learner needs beside its networks to go on as an
  uninterrupted run (:meth:`~loopfit.learn.base.BatchLearner.learner_state`)
* ``plots/``               learning curve and test trajectories (see :mod:`loopfit.report`)

Every file is replaced atomically (written beside, then renamed over), so a reader never sees
half of one. A learning round ends all or nothing (:meth:`RunDirectory.commit_round`): its
networks, summary, metrics rows and learner state are written into ``.journal/pending``, which
is renamed to ``.journal/round-<episodes>`` (the commit) and then copied over the files above.
A run killed at any moment is recovered from its last commit (:meth:`RunDirectory.recover`):
the copy is redone, and the transitions and metrics rows of the round it did not commit are
dropped, so the resumed run goes on as an uninterrupted one.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from loopfit import __version__
from loopfit.control.base import Controller
from loopfit.control.held_input import on_task
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.folders import prepare_output
from loopfit.experiment.tensorboard import TensorBoardLog
from loopfit.learn.base import BatchLearner
from loopfit.learn.models import Model, load_model
from loopfit.learn.registry import learner_class
from loopfit.loop import EpisodeStats
from loopfit.metrics import Evaluation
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
    """A policy in the bookkeeping of Riedmiller 2005, Table 3: after how many episodes,
    cycles and seconds of interaction, at what cost.

    ``cost`` is the mean number of test cycles outside the goal for a task with a goal (the
    paper's figure), and the mean summed immediate cost of the test episodes for a task without
    one (the pendulum swing-up, where every cycle lies outside the non-existent goal).
    """

    episode: int
    cycles: int
    interaction_time_s: float
    cost: float


@dataclass
class LearnSummary:
    """What a run reports (``summary.json``): the first successful and the best policy, and
    totals."""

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


def environment_info() -> dict[str, str]:
    """The versions and machine a result was made with (recorded in summaries)."""
    return {
        "loopfit": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "node": platform.node(),
    }


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file renamed over it."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _save_network(net: Model, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    net.save(tmp)
    os.replace(tmp, path)


class RunDirectory:
    """Paths of one run directory, and reading and writing its files (module doc)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    config = property(lambda self: self.path / "config.yaml")
    transitions = property(lambda self: self.path / "transitions.parquet")
    metrics = property(lambda self: self.path / "metrics.csv")
    network = property(lambda self: self.path / "network.safetensors")
    best_network = property(lambda self: self.path / "best.safetensors")
    summary = property(lambda self: self.path / "summary.json")
    learner_state = property(lambda self: self.path / "learner-state.json")
    plots = property(lambda self: self.path / "plots")
    journal = property(lambda self: self.path / ".journal")

    def exists(self) -> bool:
        return self.path.exists() and any(self.path.iterdir())

    def prepare(self, force: bool = False, resume: bool = False) -> None:
        """Make the folder ready for a run: refuse one holding a run unless ``force`` (which
        deletes it, and only a run's folder) or ``resume`` (which needs its ``config.yaml``)
        (:func:`~loopfit.experiment.folders.prepare_output`). The caller has refused
        ``force`` with ``resume`` (:class:`~loopfit.experiment.run.Trial`, before it recovers
        the run)."""
        if resume and not self.config.exists():
            raise FileNotFoundError(f"cannot resume: {self.config} does not exist")
        prepare_output(self.path, self.config.name, force=force, keep=resume)

    def load_summary(self) -> LearnSummary:
        return LearnSummary.from_dict(json.loads(self.summary.read_text()))

    def write_summary(self, summary: LearnSummary) -> None:
        atomic_write_text(self.summary, json.dumps(summary.to_dict(), indent=2))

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

    # -- the rounds' commits ---------------------------------------------------------------
    def commit_round(self, commit: RoundCommit) -> None:
        """End a learning round all or nothing: write ``commit`` into ``.journal/pending``,
        rename it to ``.journal/round-<episodes>`` (the commit point) and apply it."""
        pending = self.journal / "pending"
        if pending.exists():
            shutil.rmtree(pending)
        pending.mkdir(parents=True)
        for which, models in (("latest", commit.latest), ("best", commit.best or {})):
            for index, (name, net) in enumerate(models.items()):
                net.save(pending / self.network_file(name, index, which).name)
        (pending / "summary.json").write_text(json.dumps(commit.summary.to_dict(), indent=2))
        (pending / "learner-state.json").write_text(json.dumps(commit.learner_state))
        rows = {"first_episode": commit.first_episode, "columns": list(commit.columns)}
        (pending / "rows.json").write_text(json.dumps({**rows, "rows": commit.rows}))
        done = self.journal / f"round-{commit.summary.episodes:06d}"
        if done.exists():
            shutil.rmtree(done)
        os.replace(pending, done)
        self._apply(done)

    def recover(self) -> int | None:
        """Bring an interrupted run back to its last committed round: redo that commit's copy,
        drop the transitions and metrics rows after it; the committed episode count (``None``
        for a run without commits, written before this journal existed)."""
        rounds = sorted(self.journal.glob("round-*")) if self.journal.exists() else []
        if not rounds:
            return None
        self._apply(rounds[-1])
        pending = self.journal / "pending"
        if pending.exists():
            shutil.rmtree(pending)
        return self.load_summary().episodes

    def _apply(self, done: Path) -> None:
        """Copy a committed round over the run's files and drop the older commits."""
        for source in done.glob("*.safetensors"):
            _copy_atomically(source, self.path / source.name)
        for name in ("summary.json", "learner-state.json"):
            _copy_atomically(done / name, self.path / name)
        record = json.loads((done / "rows.json").read_text())
        self._write_metrics(record["first_episode"], record["columns"], record["rows"])
        for older in self.journal.glob("round-*"):
            if older != done:
                shutil.rmtree(older)

    def _write_metrics(self, first: int, columns: list[str], rows: list[dict]) -> None:
        """metrics.csv: its rows before episode ``first``, then ``rows`` (atomically)."""
        kept: list[dict] = []
        if self.metrics.exists():
            with open(self.metrics, newline="") as f:
                kept = [r for r in csv.DictReader(f) if _episode_number(r) < first]
        tmp = self.metrics.with_name(self.metrics.name + ".tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore", restval="")
            writer.writeheader()
            writer.writerows(kept + rows)
        os.replace(tmp, self.metrics)

    def load_learner_state(self) -> dict[str, Any] | None:
        """The stored :meth:`~loopfit.learn.base.BatchLearner.learner_state`, if any."""
        if not self.learner_state.exists():
            return None
        return json.loads(self.learner_state.read_text())

    def load_learner_class(self) -> tuple[LearnConfig, Task, type[BatchLearner]]:
        config = LearnConfig.load(self.config)
        return config, config.make_task(), learner_class(config.learner)

    def load_networks(self, learner: BatchLearner, which: str) -> dict[str, Model]:
        """The stored models of ``learner``'s kind for the latest or best policy."""
        return {
            name: load_model(self.network_file(name, index, which))
            for index, name in enumerate(learner.networks())
        }

    def load_controller(self, which: str = "best", task: Task | None = None) -> Controller:
        """The greedy controller of the best (falling back to the latest) or latest networks,
        for the run's own task, or for ``task`` (a policy learned on its integrating-input form
        holding the input itself, :func:`loopfit.control.held_input.on_task`)."""
        if which not in ("best", "latest"):
            raise ValueError(f"which must be 'best' or 'latest', got {which!r}")
        config, learned_on, cls = self.load_learner_class()
        controller = self._load_controller(which, config, learned_on, cls)
        return controller if task is None else on_task(controller, learned_on, task)

    def _load_controller(
        self, which: str, config: LearnConfig, task: Task, cls: type[BatchLearner]
    ) -> Controller:
        names = list(cls(task, config.settings, seed=config.seed).networks())
        if which == "best" and not self.best_network.exists():
            which = "latest"
        paths = {name: self.network_file(name, i, which) for i, name in enumerate(names)}
        missing = [p.name for p in paths.values() if not p.exists()]
        if missing:
            raise FileNotFoundError(
                f"{self.path} holds no network yet ({', '.join(missing)} missing)"
            )
        return cls.controller_from_networks(task, {n: load_model(p) for n, p in paths.items()})


@dataclass
class RoundCommit:
    """What a learning round leaves (:meth:`RunDirectory.commit_round`): the latest networks,
    the best ones when the round found a better policy, the summary after it, its metrics
    rows (episodes ``first_episode`` on, in ``columns``) and the learner's state."""

    latest: dict[str, Model]
    best: dict[str, Model] | None
    summary: LearnSummary
    first_episode: int
    columns: tuple[str, ...]
    rows: list[dict[str, Any]]
    learner_state: dict[str, Any]


def _episode_number(row: dict[str, Any]) -> float:
    """A metrics row's episode, +inf for a row that is not whole (cut by a kill)."""
    try:
        return int(row["episode"])
    except (KeyError, TypeError, ValueError):
        return float("inf")


def _copy_atomically(source: Path, target: Path) -> None:
    tmp = target.with_name(target.name + ".tmp")
    shutil.copyfile(source, tmp)
    os.replace(tmp, target)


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


def record_policy(
    summary: LearnSummary, evaluation: Evaluation, dt_s: float, has_goal: bool
) -> bool:
    """Enter a policy, just tested, in ``summary``: a success becomes the first successful
    policy if there is none yet, and the best if it costs less than the best so far. Whether it
    became the best (its networks are then to be stored as the best)."""
    if not evaluation.success:
        return False
    record = policy_record(summary, evaluation, dt_s, has_goal)
    if summary.first_success is None:
        summary.first_success = record
    if summary.best is None or record.cost < summary.best.cost:
        summary.best = record
        return True
    return False


class MetricsLog:
    """The rows of ``metrics.csv`` of a learning run, one per episode, in the file's columns,
    with an optional TensorBoard mirror
    (:class:`~loopfit.experiment.tensorboard.TensorBoardLog`); a context manager.

    A new file gets :data:`METRICS_COLUMNS`; a resumed one keeps its own columns
    (:func:`metrics_columns`). The rows reach the file with the round's commit
    (:meth:`RunDirectory.commit_round`).
    """

    def __init__(self, path: Path, resume: bool, tensorboard: str | Path | None = None) -> None:
        self.columns = metrics_columns(path, resume)
        self.board = None if tensorboard is None else TensorBoardLog(tensorboard)

    def __enter__(self) -> MetricsLog:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.board is not None:
            self.board.close()

    def round_rows(
        self,
        summary: LearnSummary,
        stats: EpisodeStats,
        last_episode: int,
        mse: float,
        evaluation: Evaluation | None,
        dt_s: float,
        collapsed: float,
    ) -> list[dict[str, Any]]:
        """The rows of one round's episodes (``stats``, ending with episode number
        ``last_episode``, 1-based); the fit's ``mse``, ``collapsed`` share and the
        ``evaluation`` go on the round's last row, after which the round's learning ran."""
        n = len(stats)
        rows = [
            metrics_row(
                summary,
                stats,
                i,
                last_episode - n + i + 1,
                mse if i == n - 1 else float("nan"),
                evaluation if i == n - 1 else None,
                dt_s,
                collapsed if i == n - 1 else float("nan"),
            )
            for i in range(n)
        ]
        return [{c: row.get(c, "") for c in self.columns} for row in rows]

    def mirror(self, rows: list[dict[str, Any]]) -> None:
        """Write committed rows to the TensorBoard log, if there is one."""
        if self.board is not None:
            for row in rows:
                self.board.write(row)


def metrics_row(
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
