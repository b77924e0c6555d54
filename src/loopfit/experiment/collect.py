"""Collecting a dataset without learning: the first half of offline learning.

The DC motor controller of Riedmiller et al. 2009 was learned from 50 episodes of 150 cycles of
purely random control signals, collected before any learning and fitted offline afterwards
(sect. 5.4). :func:`collect` does the collecting: ``episodes`` training episodes of a task under
a fixed controller (uniformly random actions by default, or a designed or learned one, optionally
epsilon-greedy), stored as ``transitions.parquet`` for ``loopfit learn TASK --data DIR``. The
episodes are appended in chunks, atomically, so an interrupted collection keeps the chunks it
finished; ``collection.json`` says what was collected, how and how much.

Randomness follows the learning run's convention: episode k's start state is drawn from
``default_rng([seed, k])``, and a chunk's random actions and noise from its first episode's
Generator. A chunk is therefore a function of the seed and its episode ids alone, and
``resume=True`` continues an interrupted collection with exactly the data an uninterrupted one
would have stored.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from loopfit.control.base import (
    Controller,
    RandomController,
    UniformRandomController,
    on_action_set,
)
from loopfit.data.store import TransitionStore, read_transitions
from loopfit.data.transitions import Transitions
from loopfit.experiment.compare import resolve_controller
from loopfit.experiment.controllers import ControllerSpec
from loopfit.experiment.folders import prepare_output
from loopfit.experiment.rundir import atomic_write_text, environment_info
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
    planned: int = 0
    """Episodes asked for; ``episodes`` counts those stored."""
    cycles: int = 0
    interaction_time_s: float = 0.0
    failures: int = 0
    wall_s: float = 0.0
    date: str = field(default_factory=lambda: time.strftime("%Y-%m-%d"))
    environment: dict[str, str] = field(default_factory=environment_info)


def collection_controller(
    task: Task, spec: str, epsilon: float = 0.0
) -> Callable[[np.random.Generator], Controller]:
    """The controller that collects, for a chunk's Generator: ``random`` (uniform over the
    task's actions), ``uniform`` (uniform over the task's input bounds, continuous: data for
    NFQCA and DDPG) or any other spec of :mod:`loopfit.experiment.controllers` (``pid``,
    ``lqr``, ``run:DIR[:which]``, ...) mapped onto the task's action set, epsilon-greedy with
    ``epsilon`` > 0. The spec is resolved (and a run's networks loaded) once, here."""
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], got {epsilon!r}")
    parsed = ControllerSpec.parse(spec, collection=True)
    if parsed.kind == "random":
        return lambda rng: RandomController(task.actions, rng)
    if parsed.kind == "uniform":
        bounds = task.input_bounds
        assert bounds is not None  # a Task always has them (the action set's range by default)
        low, high = np.array(bounds.low), np.array(bounds.high)
        return lambda rng: UniformRandomController(low, high, rng)
    _, designed = resolve_controller(task, parsed)
    on_actions = on_action_set(designed, task.actions)  # reset by every rollout
    return lambda rng: epsilon_greedy(on_actions, epsilon, rng)


_SETTINGS = ("task", "controller", "seed", "epsilon", "cycles_per_episode")
"""Fields of ``collection.json`` a resumed collection must repeat."""


def collect(
    task: Task,
    out: str | Path,
    episodes: int | None = None,
    controller: str = "random",
    seed: int = 0,
    epsilon: float = 0.0,
    cycles: int | None = None,
    force: bool = False,
    resume: bool = False,
) -> Collection:
    """Run ``episodes`` training episodes of ``task`` under ``controller``; store them at ``out``.

    Start states are the task's training starts; episodes last ``cycles`` (default: the task's
    training length) unless they end in failure or at a terminal goal. ``out`` gets
    ``transitions.parquet`` and ``collection.json``. ``episodes`` defaults to 50.

    ``resume`` continues the collection at ``out`` (same task, controller, seed, epsilon and
    cycles, else a ValueError names the difference) up to ``episodes``, by default the count it
    was started with. Episodes stored beyond what ``collection.json`` counts (an interruption
    between the two writes) are dropped and collected again.
    """
    if episodes is not None and (not isinstance(episodes, int) or episodes < 1):
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    length = task.train_cycles if cycles is None else cycles
    if not isinstance(length, int) or length < 1:
        raise ValueError(f"cycles must be an integer >= 1, got {cycles!r}")
    if force and resume:
        raise ValueError("choose one of force (start afresh) and resume (continue)")
    folder = Path(out)
    policy_for = collection_controller(task, controller, epsilon)
    record = Collection(task.name, controller, 0, seed, epsilon, length, episodes or 50)
    plant = task.plant
    names = (plant.state_names, [v.name for v in plant.input_variables])
    if resume:
        record, stored = _resumed(folder, record, episodes)
        store = TransitionStore(folder / "transitions.parquet", *names, initial=stored)
        if stored is not None:
            store.flush()  # without the episodes the record does not count
    else:
        prepare_output(folder, "collection.json", force=force)
        store = TransitionStore(folder / "transitions.parquet", *names)
    started = time.perf_counter() - record.wall_s
    while record.episodes < record.planned:
        first = record.episodes
        ids = range(first, min(first + CHUNK_EPISODES, record.planned))
        rngs = [np.random.default_rng([seed, k]) for k in ids]
        chunk = np.concatenate([task.sample_train_starts(rng, 1) for rng in rngs])
        rollout = run_episodes(
            task, policy_for(rngs[0]), chunk, length, first_episode_id=first, rng=rngs[0]
        )
        store.append(rollout.transitions)
        record.episodes += len(chunk)
        record.cycles += len(rollout.transitions)
        record.failures += int(np.sum(rollout.stats.failed))
        record.interaction_time_s = record.cycles * plant.dt_s
        record.wall_s = time.perf_counter() - started
        atomic_write_text(folder / "collection.json", json.dumps(asdict(record), indent=2))
    return record


def _resumed(
    folder: Path, asked: Collection, episodes: int | None
) -> tuple[Collection, Transitions | None]:
    """The stored record (checked against ``asked``, extended to ``episodes``) and the
    transitions of the episodes it counts (``None`` before the first chunk was stored)."""
    path = folder / "collection.json"
    if not path.exists():
        raise FileNotFoundError(f"nothing to resume: {path} does not exist")
    stored = json.loads(path.read_text())
    for name in _SETTINGS:
        if stored.get(name) != getattr(asked, name):
            raise ValueError(
                f"{folder} was collected with {name} {stored.get(name)!r}, not "
                f"{getattr(asked, name)!r}; resume with the same settings"
            )
    record = Collection(**{**stored, "planned": stored.get("planned") or stored["episodes"]})
    if episodes is not None:
        if episodes < record.episodes:
            raise ValueError(
                f"{folder} already holds {record.episodes} episodes; episodes must be at least "
                f"that, got {episodes}"
            )
        record.planned = episodes
    data = folder / "transitions.parquet"
    kept = read_transitions(data) if data.exists() else None
    held = 0 if kept is None else kept.n_episodes
    if held < record.episodes:
        raise ValueError(
            f"{data} holds {held} episodes, {path.name} counts {record.episodes}: the data is "
            "incomplete; collect afresh with --force"
        )
    if kept is not None:
        kept = kept.select(kept.episode < record.episodes)
    return record, kept
