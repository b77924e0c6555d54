"""Collecting a dataset without learning: the first half of offline learning (seed 002).

Seed 002's DC motor controller was learned from 50 episodes of 150 cycles of purely random
control signals, collected before any learning and fitted offline afterwards (sect. 5.4).
:func:`collect` does the collecting: ``episodes`` training episodes of a task under a fixed
controller (uniformly random actions by default, or a designed or learned one, optionally
epsilon-greedy), stored as ``transitions.parquet`` for ``loopfit learn TASK --data DIR``.
The episodes are appended in chunks, atomically, so an interrupted collection keeps the
chunks it finished; ``collection.json`` says what was collected, how and how much.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from loopfit.control.base import DiscreteController, RandomController, on_action_set
from loopfit.data.store import TransitionStore
from loopfit.experiment.run import _atomic_write_text, environment_info
from loopfit.learn.base import epsilon_greedy
from loopfit.loop import run_episodes
from loopfit.tasks.base import Task

CHUNK_EPISODES = 10
"""Episodes run (batched) and appended to the store at a time."""


@dataclass
class Collection:
    """What :func:`collect` wrote (``collection.json``)."""

    task: str
    controller: str
    episodes: int
    seed: int
    epsilon: float
    cycles_per_episode: int
    cycles: int = 0
    interaction_time_s: float = 0.0
    failures: int = 0
    wall_s: float = 0.0
    date: str = field(default_factory=lambda: time.strftime("%Y-%m-%d"))
    environment: dict[str, str] = field(default_factory=environment_info)


def collection_controller(
    task: Task, spec: str, rng: np.random.Generator, epsilon: float = 0.0
) -> DiscreteController:
    """The controller that collects: ``random`` (uniform over the task's actions) or any spec
    of :func:`loopfit.compare.resolve_controller` (``pid``, ``lqr``, ``run:DIR[:which]``, ...)
    mapped onto the task's action set, epsilon-greedy with ``epsilon`` > 0."""
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], got {epsilon!r}")
    if spec == "random":
        return RandomController(task.actions, rng)
    from loopfit.compare import SPECS_HELP, resolve_controller

    try:
        _, designed = resolve_controller(task, spec)
    except ValueError as e:
        if str(e).startswith("unknown controller"):
            raise ValueError(f"unknown controller {spec!r}; valid: random, {SPECS_HELP}") from e
        raise
    return epsilon_greedy(on_action_set(designed, task.actions), epsilon, rng)


def collect(
    task: Task,
    out: str | Path,
    episodes: int = 50,
    controller: str = "random",
    seed: int = 0,
    epsilon: float = 0.0,
    cycles: int | None = None,
    force: bool = False,
) -> Collection:
    """Run ``episodes`` training episodes of ``task`` under ``controller``; store them at ``out``.

    Start states are the task's training starts, drawn with ``seed``, as are the random
    actions; episodes last ``cycles`` (default: the task's training length) unless they end
    in failure or at a terminal goal. ``out`` gets ``transitions.parquet`` and
    ``collection.json``.
    """
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    length = task.train_cycles if cycles is None else cycles
    if not isinstance(length, int) or length < 1:
        raise ValueError(f"cycles must be an integer >= 1, got {cycles!r}")
    folder = Path(out)
    if folder.exists() and any(folder.iterdir()):
        if not force:
            raise FileExistsError(f"output folder {folder} is not empty; pass --force")
        shutil.rmtree(folder)
    rng = np.random.default_rng(seed)
    policy = collection_controller(task, controller, rng, epsilon)
    folder.mkdir(parents=True, exist_ok=True)
    plant = task.plant
    store = TransitionStore(
        folder / "transitions.parquet",
        plant.state_names,
        [v.name for v in plant.input_variables],
    )
    record = Collection(task.name, controller, 0, seed, epsilon, length)
    starts = task.sample_train_starts(rng, episodes)
    started = time.perf_counter()
    for first in range(0, episodes, CHUNK_EPISODES):
        chunk = starts[first : first + CHUNK_EPISODES]
        rollout = run_episodes(task, policy, chunk, length, first_episode_id=first, rng=rng)
        store.append(rollout.transitions)
        record.episodes += len(chunk)
        record.cycles += len(rollout.transitions)
        record.failures += int(np.sum(rollout.stats.failed))
        record.interaction_time_s = record.cycles * plant.dt_s
        record.wall_s = time.perf_counter() - started
        _atomic_write_text(folder / "collection.json", json.dumps(asdict(record), indent=2))
    return record
