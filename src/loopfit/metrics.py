"""Control quality of a batch of closed-loop runs (CLS^2's GeneralStatistics is the model).

Two levels:

* :func:`batch_statistics` over all episodes of a rollout: failure rate, the shares of episodes
  that touch the goal and that end in it, cycles outside the goal, mean and total cost, and the
  mean, min and max error of one chosen state variable after a given start cycle;
* :func:`response_metrics` per trajectory: rise time, settling time, overshoot and steady-state
  error of one variable moving to its target (python-control's ``step_info`` on the trajectory
  normalised to a unit step), control effort (integral of u^2 dt) and the input's total
  variation sum |u_t - u_{t-1}| (the quadrotor altitude thesis judges input smoothness by it).

And the evaluation of a controller on a task's fixed, seeded test set of start states
(:func:`evaluate`, :class:`Evaluation`), batched; of K controllers in one closed loop
(:func:`evaluate_many`). A policy *succeeds* (NFQ 2005) when no test
episode fails and every test episode ends inside the goal set (for a task without a goal: when
no test episode fails). Its *cost* in the NFQ 2005 tables is read as the mean number of cycles
outside the goal per test episode.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import control
import numpy as np

from loopfit.control.base import Controller, stack_controllers
from loopfit.loop import EpisodeStats, Rollout, Trajectories, run_episodes
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class BatchStatistics:
    """Statistics of a batch of episodes; shares are in [0, 1], errors in the variable's unit."""

    episodes: int
    failure_rate: float
    touched_goal: float
    ended_in_goal: float
    mean_cycles_outside_goal: float
    mean_cost: float
    total_cost: float
    error_mean: float
    error_min: float
    error_max: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class ResponseMetrics:
    """Step-response figures of one trajectory (NaN where undefined, e.g. a zero step)."""

    rise_time_s: float
    settling_time_s: float
    overshoot_percent: float
    steady_state_error: float
    control_effort: float
    input_total_variation: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def _target(task: Task, index: int, target: float | None) -> float:
    if target is not None:
        return float(target)
    if task.goal is not None and np.isfinite(task.goal.low[index] + task.goal.high[index]):
        return 0.5 * (task.goal.low[index] + task.goal.high[index])
    return 0.0


def batch_statistics(
    task: Task,
    rollout: Rollout,
    variable: str | None = None,
    target: float | None = None,
    after_cycle: int = 0,
) -> BatchStatistics:
    """Statistics of ``rollout``; the error of ``variable`` needs its trajectories.

    The error is ``state - target`` over cycles ``t >= after_cycle`` of every episode (states
    after an episode ended are not counted); ``target`` defaults to the goal's centre in that
    variable (0 for a task without a goal).
    """
    stats = rollout.stats
    error = np.array([np.nan])
    if variable is not None:
        if rollout.trajectories is None:
            raise ValueError("the error of a variable needs record_trajectories=True")
        index = task.plant.state_index(variable)
        values = rollout.trajectories.states[:, after_cycle:, index]
        error = values[np.isfinite(values)] - _target(task, index, target)
        if error.size == 0:
            error = np.array([np.nan])
    return BatchStatistics(
        episodes=len(stats),
        failure_rate=float(stats.failed.mean()),
        touched_goal=float(stats.touched_goal.mean()),
        ended_in_goal=float(stats.ended_in_goal.mean()),
        mean_cycles_outside_goal=float(stats.cycles_outside_goal.mean()),
        mean_cost=float(stats.total_cost.mean()),
        total_cost=float(stats.total_cost.sum()),
        error_mean=float(np.mean(error)),
        error_min=float(np.min(error)),
        error_max=float(np.max(error)),
    )


def response_metrics(
    time_s: np.ndarray,
    y: np.ndarray,
    target: float,
    u: np.ndarray,
    settling_threshold: float = 0.02,
    steady_state_window: int = 10,
    input_before: float | np.ndarray | None = None,
) -> ResponseMetrics:
    """Step-response figures of ``y(t)`` moving from ``y[0]`` to ``target`` under input ``u``.

    ``y`` is normalised to s = (y - y[0]) / (target - y[0]) and handed to
    ``control.step_info`` with final value 1, so rise time (10-90 %), settling time (within
    ``settling_threshold`` of the step) and overshoot [%] are relative to the commanded step,
    not to wherever the response ended. The steady-state error is target - mean of the last
    ``steady_state_window`` samples. ``u`` (T,) or (T, m) holds the inputs of the T cycles.
    The total variation is sum abs(u_k - u_(k-1)) over the cycles; with ``input_before`` (the
    input that held the start state, a hover pwm say) the first change, from it to u_0, counts
    too, so that a controller that jumps in its first cycle is not credited with a free step.
    """
    t = np.asarray(time_s, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if t.shape != y.shape or t.ndim != 1 or len(t) < 2:
        raise ValueError(f"time_s and y must be equal 1-D series, got {t.shape} and {y.shape}")
    u = np.asarray(u, dtype=np.float64).reshape(len(u), -1)
    dt = float(t[1] - t[0])
    steady = float(target - np.mean(y[-steady_state_window:]))
    effort = float(np.sum(u**2) * dt)
    variation = total_variation(u, input_before)
    step = target - y[0]
    if abs(step) < 1e-12:
        return ResponseMetrics(np.nan, np.nan, np.nan, steady, effort, variation)
    normalised = (y - y[0]) / step
    if not np.all(np.isfinite(normalised)) or normalised.max() < 0.9:
        # never got 90 % of the way (step_info assumes it does): no rise or settling time
        overshoot = max(0.0, float(np.nanmax(normalised)) - 1.0) * 100.0
        return ResponseMetrics(np.nan, np.nan, overshoot, steady, effort, variation)
    info = control.step_info(
        normalised,
        timepts=t - t[0],
        final_output=1.0,
        SettlingTimeThreshold=settling_threshold,
    )
    return ResponseMetrics(
        rise_time_s=float(info["RiseTime"]),
        settling_time_s=float(info["SettlingTime"]),
        overshoot_percent=float(info["Overshoot"]),
        steady_state_error=steady,
        control_effort=effort,
        input_total_variation=variation,
    )


def total_variation(u: np.ndarray, input_before: float | np.ndarray | None = None) -> float:
    """sum abs(u_k - u_(k-1)) over the cycles of ``u`` (T,) or (T, m); with ``input_before``
    the change from it to u_0 counts too (see :func:`response_metrics`)."""
    u = np.asarray(u, dtype=np.float64).reshape(len(u), -1)
    variation = float(np.sum(np.abs(np.diff(u, axis=0))))
    if input_before is not None:
        variation += float(np.sum(np.abs(u[0] - np.asarray(input_before, dtype=np.float64))))
    return variation


def smaller(a: float, b: float) -> bool:
    """``a < b`` and not a tie: figures equal up to floating-point rounding are ties (a rise
    time of 0.58 s is not better than one of 0.5800000000000001 s, both 58 cycles of 10 ms)."""
    return bool(a < b and not np.isclose(a, b, rtol=1e-9, atol=1e-12))


def applied_inputs(
    task: Task, trajectories: Trajectories, input_variable: str | None = None
) -> np.ndarray:
    """The inputs (n, T, m) the plant received: the actions, or, with ``input_variable``, that
    state variable after each cycle (n, T, 1), where the actions are increments of a held input
    (``pwm_held`` of :func:`loopfit.tasks.integrating.with_integrating_input`)."""
    if input_variable is None:
        return trajectories.actions
    return trajectories.states[:, 1:, task.plant.state_index(input_variable), None]


def trajectory_metrics(
    task: Task,
    trajectories: Trajectories,
    variable: str,
    target: float | None = None,
    input_variable: str | None = None,
    input_before: float | np.ndarray | None = None,
) -> list[ResponseMetrics]:
    """:func:`response_metrics` of ``variable`` for every episode of ``trajectories``.

    The input figures (effort, total variation) are of the actions, or, with
    ``input_variable``, of that state variable after each cycle: the input the plant received
    where the actions are increments of a held input (``pwm_held`` of
    :func:`loopfit.tasks.integrating.with_integrating_input`). ``input_before`` is the input
    that held every start state (see :func:`response_metrics`).
    """
    index = task.plant.state_index(variable)
    goal = _target(task, index, target)
    inputs = applied_inputs(task, trajectories, input_variable)
    out = []
    for k, length in enumerate(trajectories.lengths):
        y = trajectories.states[k, : length + 1, index]
        u = inputs[k, :length]
        out.append(
            response_metrics(
                trajectories.time_s[: length + 1], y, goal, u, input_before=input_before
            )
        )
    return out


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


def evaluate_many(
    task: Task,
    controllers: Sequence[Controller],
    starts: np.ndarray | None = None,
    cycles: int | None = None,
    stop_on_failure: bool = False,
) -> list[Evaluation]:
    """:func:`evaluate` of each of K controllers, all in one closed loop of K x B episodes.

    Each controller drives its own copy of the B test starts (a block of rows of one batch,
    :func:`loopfit.control.base.stack_controllers`; one plant step per cycle for all); with
    ``stop_on_failure`` each block stops at its own first failure, and each block draws the
    task's noise from its own Generator seeded as :func:`evaluate` seeds it. So controller k
    gets exactly the :class:`Evaluation` it gets alone, at a fraction of the time (K greedy-Q
    networks of one topology run as one batched forward). Stateful controllers must be
    distinct objects.
    """
    starts = task.test_start_states() if starts is None else np.asarray(starts)
    cycles = task.test_cycles if cycles is None else cycles
    controllers = list(controllers)
    if not controllers:
        return []
    B, K = len(starts), len(controllers)
    sizes = [B] * K
    rollout = run_episodes(
        task,
        stack_controllers(controllers, sizes),
        np.tile(starts, (K, 1)),
        cycles,
        record_transitions=False,
        stop_on_failure=stop_on_failure,
        groups=sizes,
        progress="evaluation",
    )
    out = []
    for k in range(K):
        stats = rollout.stats[k * B : (k + 1) * B]
        complete = not (stop_on_failure and stats.failed.any())
        out.append(Evaluation.from_stats(task, stats, complete))
    return out
