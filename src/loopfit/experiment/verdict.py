"""In words: how a learned controller compares with the best designed one on a test set.

A control engineer asks three things of a learned regulator before anything else: does it fail
where the designed one does not, does it reach and hold the goal sooner, and how hard does it
work its actuator. :func:`verdict` answers them from the rows of one comparison
(:func:`loopfit.experiment.compare.compare`: every controller from the same starts): failures,
mean cycles outside the goal (for a task without a goal, the mean cost) and the mean input
total variation per episode (:func:`loopfit.metrics.total_variation`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from loopfit.control.baselines import baseline_controllers
from loopfit.experiment.compare import ComparisonRow, compare
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.rundir import RunDirectory
from loopfit.loop import Trajectories
from loopfit.metrics import smaller, total_variation
from loopfit.tasks import judging_task


@dataclass(frozen=True)
class Standing:
    """The three figures of one controller on a test set."""

    label: str
    episodes: int
    failures: int
    cycles_outside_goal: float  # mean per episode; the mean cost for a task without a goal
    input_total_variation: float  # mean per episode, in the input's unit

    @classmethod
    def of(cls, row: ComparisonRow) -> Standing:
        s = row.statistics
        return cls(
            row.label,
            s.episodes,
            round(s.failure_rate * s.episodes),
            s.mean_cycles_outside_goal if np.isfinite(s.mean_cycles_outside_goal) else s.mean_cost,
            mean_total_variation(row.trajectories),
        )


def mean_total_variation(trajectories: Trajectories) -> float:
    """The input's total variation per episode, averaged over the episodes (each up to its
    own end)."""
    variation = [
        total_variation(trajectories.actions[k, :length]) if length else 0.0
        for k, length in enumerate(trajectories.lengths)
    ]
    return float(np.mean(variation)) if variation else float("nan")


def best_designed(designed: Sequence[Standing]) -> Standing | None:
    """The designed controller with the fewest failures, then the fewest cycles outside the
    goal; ``None`` for none."""
    if not designed:
        return None
    return min(designed, key=lambda s: (s.failures, s.cycles_outside_goal))


def verdict(learned: Standing, designed: Standing, goal: bool = True) -> str:
    """One sentence: ``learned`` against ``designed``, better or worse and by how much: on
    failures first (an episode that fails ends early, so its cycles outside the goal do not
    compare), then on cycles outside the goal (or the mean cost without a ``goal``), and on
    input movement."""
    figure = "cycles outside the goal" if goal else "mean cost"
    a, b = learned.cycles_outside_goal, designed.cycles_outside_goal
    lf, df, n = learned.failures, designed.failures, learned.episodes
    if lf > df:
        quality = f"worse: it fails from {lf} of the {n} starts ({designed.label}: {df})"
    else:
        fewer = f" and fails from fewer starts ({lf} against {df})" if lf < df else ""
        if smaller(a, b):
            quality = f"better on {figure} ({a:.1f} against {b:.1f}, {_share(b - a, b)} fewer)"
        elif smaller(b, a):
            quality = f"worse on {figure} ({a:.1f} against {b:.1f}, {_times(a, b)} as many)"
        else:
            quality = f"equal on {figure} ({a:.1f})"
        quality += fewer or f", with as many failures ({lf})"
    tv_a, tv_b = learned.input_total_variation, designed.input_total_variation
    movement = (
        f"it moves its input {_times(tv_a, tv_b)} as much "
        f"(total variation {tv_a:,.1f} against {tv_b:,.1f} per episode)"
    )
    return f"{learned.label} against {designed.label}: {quality}; {movement}."


def _share(part: float, whole: float) -> str:
    return f"{100 * part / whole:.0f} %" if whole > 0 else f"{part:.1f}"


def _times(a: float, b: float) -> str:
    if b <= 0 or not np.isfinite(b):
        return "infinitely" if a > 0 else "equally"
    ratio = a / b
    return f"{ratio:.2g}x" if ratio < 10 else f"{ratio:,.0f}x"


def verdict_of(rows: Sequence[ComparisonRow], learned_label: str, goal: bool = True) -> str | None:
    """:func:`verdict` of the row ``learned_label`` against the best designed row of one
    comparison (every other row); ``None`` without either."""
    learned = [Standing.of(r) for r in rows if r.label == learned_label]
    designed = best_designed([Standing.of(r) for r in rows if r.label != learned_label])
    if not learned or designed is None:
        return None
    return verdict(learned[0], designed, goal)


def versus_designed(run_dir: str | Path, starts: int = 100, cycles: int = 1000) -> str | None:
    """:func:`verdict_of` for a run's best policy (the latest without a successful one) and the
    designed controllers of the task that judges it (``task.judged_on``, else the run's task),
    on its first ``starts`` test starts for at most ``cycles`` cycles (what the run report's
    table shows); ``None`` without networks or designed controllers."""
    run = RunDirectory(run_dir)
    config = LearnConfig.load(run.config)
    task = config.make_task()
    judge = judging_task(task)
    designed = baseline_controllers(judge)
    if not designed:
        return None
    which = "best" if run.best_network.exists() else "latest"
    try:
        learned = run.load_controller(which, judge)
    except FileNotFoundError:
        return None
    label = f"{config.learner.upper()} ({which})"
    rows = compare(
        judge,
        {label: learned, **designed},
        judge.test_start_states()[:starts],
        min(judge.test_cycles, cycles),
    )
    return verdict_of(rows, label, judge.goal is not None)
