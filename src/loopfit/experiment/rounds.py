"""The collection rounds of a learning run: which controller collects each training episode,
from which start.

Each round collects ``episodes_per_round`` training episodes before the learner runs again
(batch sampling; one per round is the iterative collection of Riedmiller 2005, "Neural fitted Q
iteration", ECML). An episode before ``prior_episodes`` runs the prior controller (a designed
one, :func:`prior_controller`); of the others, the first ``greedy_per_round`` of a round run
greedily and the rest explore with ``epsilon``; an online learner explores by its own schedule
and learns from every cycle. Starts come from the task's training box, from a box growing to it
over the first ``growing_starts`` episodes (:func:`train_start`). A run can begin from stored
transitions of another task, relabelled for this one (:func:`initial_transitions`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np

from loopfit.control.base import ClippedController, Controller, on_action_set
from loopfit.data.relabel import relabel
from loopfit.data.store import read_transitions
from loopfit.data.transitions import Transitions
from loopfit.experiment.compare import resolve_controller
from loopfit.experiment.config import LearnConfig
from loopfit.learn.base import BatchLearner
from loopfit.loop import EpisodeStats, Rollout, Step, run_episodes
from loopfit.tasks.base import Task


@dataclasses.dataclass
class Collection:
    """One batch of a round's training episodes that run together in one closed loop:
    ``episodes`` (consecutive ids from ``first_episode``) from ``starts`` under
    ``controller``, the task's noise drawn from ``rng``, ``on_step`` an online learner's."""

    kind: str  # "prior", "greedy" or "explore"
    controller: Controller
    starts: np.ndarray
    first_episode: int
    rng: np.random.Generator
    on_step: Callable[[Step], None] | None


def plan_round(
    config: LearnConfig,
    task: Task,
    learner: BatchLearner,
    prior: Controller | None,
    first_episode: int,
    n: int,
) -> list[Collection]:
    """The collections of the episodes ``first_episode .. first_episode + n - 1``.

    Each episode's start draws from its own Generator seeded by (seed, episode id); a batch of
    episodes run together draws its exploration and noise from its first episode's (with one
    episode per round this is Riedmiller 2005's protocol, reproduced exactly). Episodes with
    the same controller (module doc) form one collection.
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
    collections = []
    for kind, episodes in groups.items():
        rngs = [np.random.default_rng([config.seed, e]) for e in episodes]
        starts = np.concatenate(
            [train_start(config, task, rng, e) for rng, e in zip(rngs, episodes, strict=True)]
        )
        rng = rngs[0]
        if kind == "prior":
            controller: Controller = prior  # type: ignore[assignment]
        elif kind == "greedy":
            controller = learner.collecting_controller(rng)
        else:
            controller = learner.exploring_controller(config.epsilon, rng)
        on_step = learner.observe if learner.online else None  # type: ignore[attr-defined]
        collections.append(Collection(kind, controller, starts, episodes[0], rng, on_step))
    return collections


def run_collection(task: Task, collection: Collection) -> Rollout:
    """The closed loop of one collection, its transitions recorded."""
    return run_episodes(
        task,
        collection.controller,
        collection.starts,
        task.train_cycles,
        first_episode_id=collection.first_episode,
        rng=collection.rng,
        on_step=collection.on_step,
        progress=f"collection ({collection.kind})",
    )


def train_start(
    config: LearnConfig, task: Task, rng: np.random.Generator, episode: int
) -> np.ndarray:
    """One training start; within a growing start set while ``episode < growing_starts``.

    Over the first ``growing_starts`` episodes the training start box grows linearly from the
    fraction ``growing_starts_from`` of its size around the goal centre (the box centre when
    the goal lies outside it) to the full box.
    """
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


def join_stats(parts: list[EpisodeStats]) -> EpisodeStats:
    """The episode statistics of several batches, in episode order of the round."""
    if len(parts) == 1:
        return parts[0]
    return EpisodeStats(
        **{
            f.name: np.concatenate([getattr(p, f.name) for p in parts])
            for f in dataclasses.fields(EpisodeStats)
        }
    )


def initial_transitions(path: str, task: Task) -> Transitions:
    """Stored transitions (a .parquet or a run folder) relabelled for ``task``, their episodes
    renumbered 0, 1, ..."""
    source = Path(path)
    source = source / "transitions.parquet" if source.is_dir() else source
    if not source.exists():
        raise FileNotFoundError(f"no stored transitions at {source}")
    data = relabel(read_transitions(source), task)
    _, renumbered = np.unique(data.episode, return_inverse=True)
    return dataclasses.replace(data, episode=renumbered.astype(np.int64))


def prior_controller(config: LearnConfig, task: Task, continuous: bool) -> Controller | None:
    """The ``prior`` controller (a spec of :mod:`loopfit.experiment.controllers`): as designed
    for a continuous-action learner (its inputs clipped to the task's input bounds), else mapped
    onto the task's action set; ``None`` without one."""
    if config.prior is None:
        return None
    try:
        _, controller = resolve_controller(task, config.prior)
    except ValueError as e:
        raise ValueError(f"prior {config.prior!r}: {e}") from None
    if continuous and task.input_bounds is not None:
        return ClippedController(controller, task.input_bounds.low, task.input_bounds.high)
    return on_action_set(controller, task.actions)
