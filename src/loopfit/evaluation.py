"""Evaluating a controller on a task's fixed, seeded test set of start states, batched.

A policy *succeeds* (NFQ 2005) when no test episode fails and every test episode ends inside the
goal set (for a task without a goal: when no test episode fails). Its *cost* in the NFQ 2005
tables is read as the mean number of cycles outside the goal per test episode (SPECS.md 3.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopfit.control.base import Controller
from loopfit.loop import EpisodeStats, run_episodes
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class Evaluation:
    """Summary of one controller on one test set.

    ``complete`` is False when the evaluation stopped at the first failure (the policy cannot
    succeed then); the other figures describe the cycles run until that point.
    """

    success: bool
    n_episodes: int
    failures: int
    ended_in_goal: int
    mean_cycles_outside_goal: float
    mean_cost: float
    complete: bool

    @classmethod
    def from_stats(cls, task: Task, stats: EpisodeStats, complete: bool) -> Evaluation:
        failures = int(stats.failed.sum())
        in_goal = int(stats.ended_in_goal.sum())
        success = complete and failures == 0 and (task.goal is None or in_goal == len(stats))
        return cls(
            success=bool(success),
            n_episodes=len(stats),
            failures=failures,
            ended_in_goal=in_goal,
            mean_cycles_outside_goal=float(stats.cycles_outside_goal.mean()),
            mean_cost=float(stats.total_cost.mean()),
            complete=complete,
        )


def evaluate(
    task: Task,
    controller: Controller,
    starts: np.ndarray | None = None,
    cycles: int | None = None,
    stop_on_failure: bool = False,
) -> Evaluation:
    """Run ``controller`` from every test start (default: the task's test set) at once."""
    starts = task.test_start_states() if starts is None else starts
    cycles = task.test_cycles if cycles is None else cycles
    rollout = run_episodes(
        task,
        controller,
        starts,
        cycles,
        record_transitions=False,
        stop_on_failure=stop_on_failure,
        progress="evaluation",
    )
    complete = not (stop_on_failure and rollout.stats.failed.any())
    return Evaluation.from_stats(task, rollout.stats, complete)
