"""Controllers side by side on one task: same test starts, same seed, same statistics.

Controllers are named by a spec string (:mod:`loopfit.experiment.controllers`), so learned and
designed ones take part alike:

* ``lqr``: the task's LQR (its profile's weights, or the maglev's scheduled LQR), saturated;
* ``linear``: the linear cart-pole controller of Riedmiller 2005 (tasks whose profile lists it);
* ``analytic``: the task's analytical nonlinear controller (the CSTR's);
* ``pid``: the task's recorded PID preset (``loopfit.control.presets``), ``pid:FILE.json`` a
  PID saved by :func:`loopfit.control.presets.save_pid`;
* ``run:DIR`` (or ``run:DIR:latest``): the greedy policy of a ``loopfit learn`` run directory.

:func:`resolve_controller` builds the controller of a spec.

Continuous controllers apply their (saturated) input as is; ``discrete=True`` maps them onto
the task's action set with :class:`~loopfit.control.base.NearestAction` first.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from loopfit.control.base import Controller, on_action_set
from loopfit.control.baselines import baseline_controllers, lqr_baseline
from loopfit.control.designed import designed_controller
from loopfit.control.presets import load_pid, pid_preset
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.controllers import SPECS_HELP, ControllerSpec
from loopfit.experiment.rundir import RunDirectory
from loopfit.loop import Trajectories, run_episodes
from loopfit.metrics import BatchStatistics, ResponseMetrics, batch_statistics, trajectory_metrics
from loopfit.tasks.base import Task


def resolve_controller(task: Task, spec: str | ControllerSpec) -> tuple[str, Controller]:
    """A (label, controller) for a spec string or a parsed :class:`ControllerSpec` (module
    doc); ``random`` and ``uniform`` are for collection alone
    (:func:`loopfit.experiment.collect.collection_controller`)."""
    parsed = ControllerSpec.parse(spec) if isinstance(spec, str) else spec
    kind, arg = parsed.kind, parsed.path
    if kind == "lqr" and not arg:
        lqr = lqr_baseline(task)
        if lqr is None:
            raise ValueError(f"task {task.name!r} has no LQR in its profile")
        return lqr
    if kind == "linear" and not arg:
        return designed_controller(task, "nfq2005-linear")
    if kind == "analytic" and not arg:
        analytic = baseline_controllers(task).get("analytical nonlinear")
        if analytic is None:
            raise ValueError(f"no analytical controller for task {task.name!r}")
        return "analytical nonlinear", analytic
    if kind == "pid":
        if arg:
            return f"PID ({Path(arg).stem})", load_pid(arg, task.plant.dt_s)
        return "PID (GA-tuned)", pid_preset(task)
    if kind == "run" and arg:
        run = RunDirectory(arg)
        if not run.config.exists():
            raise ValueError(f"{arg} is not a run directory (no config.yaml)")
        learner = LearnConfig.load(run.config).learner.upper()
        return f"{learner} ({Path(arg).name})", run.load_controller(parsed.which, task)
    raise ValueError(f"unknown controller {str(parsed)!r}; valid: {SPECS_HELP}")


@dataclass(frozen=True)
class ComparisonRow:
    """One controller's statistics and its median step-response figures over the test starts."""

    label: str
    statistics: BatchStatistics
    response: dict[str, float]
    trajectories: Trajectories


def compare(
    task: Task,
    controllers: dict[str, Controller],
    starts: np.ndarray | None = None,
    cycles: int | None = None,
    variable: str | None = None,
    target: float | None = None,
    after_cycle: int = 0,
    discrete: bool = False,
) -> list[ComparisonRow]:
    """Run every controller from the same starts and collect the statistics of each."""
    starts = task.test_start_states() if starts is None else starts
    cycles = task.test_cycles if cycles is None else cycles
    rows = []
    for label, controller in controllers.items():
        if discrete:
            controller = on_action_set(controller, task.actions)
        rollout = run_episodes(
            task,
            controller,
            starts,
            cycles,
            record_transitions=False,
            record_trajectories=True,
            rng=np.random.default_rng(task.test_seed),
        )
        assert rollout.trajectories is not None
        stats = batch_statistics(task, rollout, variable, target, after_cycle)
        response: dict[str, float] = {}
        if variable is not None:
            metrics = trajectory_metrics(task, rollout.trajectories, variable, target)
            response = _median_response(metrics)
        rows.append(ComparisonRow(label, stats, response, rollout.trajectories))
    return rows


def _median_response(metrics: list[ResponseMetrics]) -> dict[str, float]:
    keys = metrics[0].as_dict().keys() if metrics else ()
    out = {}
    for key in keys:
        values = np.array([m.as_dict()[key] for m in metrics], dtype=np.float64)
        out[key] = float(np.nanmedian(values)) if np.isfinite(values).any() else float("nan")
    return out
