"""The designed controllers each task is compared against, as its profile lists them.

A task's profile (:mod:`loopfit.tasks.profile`) names the kinds of its designed controllers;
the kinds are registered beside their classes (:mod:`loopfit.control.designed`): ``lqr``
(:func:`~loopfit.control.lqr.task_lqr`), ``nfq2005-linear``, ``cstr-linearising`` and
``maglev-scheduled-lqr`` (:mod:`loopfit.control.analytic`). The profile's PID preset comes last.
"""

from __future__ import annotations

from loopfit.control.base import Controller
from loopfit.control.designed import designed_controller, designed_kind
from loopfit.control.lqr import task_lqr_design as lqr_design
from loopfit.control.presets import pid_preset
from loopfit.tasks.base import Task

__all__ = ["PID_LABEL", "baseline_controllers", "lqr_baseline", "lqr_design"]

PID_LABEL = "PID (GA-tuned)"


def lqr_baseline(task: Task) -> tuple[str, Controller] | None:
    """The task's LQR (label, controller), saturated to its action range, or None.

    The first kind of the profile registered as an LQR: ``lqr`` from the profile's weights, or
    the maglev's set-point-scheduled LQR.
    """
    for kind in task.profile.designed:
        if designed_kind(kind).lqr:
            return designed_controller(task, kind)
    return None


def baseline_controllers(task: Task) -> dict[str, Controller]:
    """Designed controllers for ``task``, saturated to the range of its action set.

    State-feedback designs are offered only to tasks that observe the plant state itself; a
    task that observes something else gets only its PID preset, which acts on observations.
    """
    baselines: dict[str, Controller] = {}
    if task.observe is None:
        baselines.update(designed_controller(task, kind) for kind in task.profile.designed)
    if task.profile.pid is not None:
        baselines[PID_LABEL] = pid_preset(task)
    return baselines
