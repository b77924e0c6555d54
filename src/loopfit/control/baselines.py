"""The designed controllers each task is compared against, by plant."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from loopfit.control.analytic import CstrLinearisingController, MaglevScheduledLQR
from loopfit.control.base import Controller
from loopfit.control.linear import nfq2005_cartpole_controller
from loopfit.control.lqr import LQRDesign, design_lqr
from loopfit.control.presets import PID_GAINS, pid_preset
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class LQRSetup:
    """How a plant's LQR is designed: weights, operating point and linearisation.

    ``Q`` (n, n) weights the state error, ``R`` (m, m) the input; the operating point is the
    origin, or the task's first hint state with ``at_hint_state`` (the set-point of a NoTG task
    whose hint state is its steady state); ``linearisation`` as in
    :func:`~loopfit.control.lqr.design_lqr`.
    """

    Q: np.ndarray
    R: np.ndarray
    at_hint_state: bool = False
    linearisation: Literal["flow", "step"] = "flow"


# LQR setups per plant. Cart-pole: weights chosen on the regulator's test set
# (docs/benchmarks.md): heavier weights act faster but saturate the +-10 N input and start to
# fail from the wider test starts. CSTR: seed 000's "linear, analytically derived" controller,
# here an LQR on the one-cycle map at the unstable steady state (the increment is a jump, so the
# flow Jacobian has no input column); the weight on h damps the integrating mode; (x1, x2, h)
# weights (0, 1, 1) and R = 10 were the best of a 6 x 3 scan on the test starts (31.9 cycles
# outside the goal; without the h weight most starts end in a limit cycle). Double cart-pole:
# the weights with which tests/tasks/test_double_cartpole_tasks.py shows that the start sets are
# solvable with the five voltage levels.
LQR_SETUPS: dict[str, LQRSetup] = {
    "cartpole": LQRSetup(np.diag([10.0, 1.0, 10.0, 1.0]), np.array([[0.1]])),
    "double_cartpole": LQRSetup(np.diag([100.0, 10.0, 100.0, 1.0, 100.0, 1.0]), np.array([[1.0]])),
    "cstr": LQRSetup(
        np.diag([0.0, 1.0, 1.0]), np.array([[10.0]]), at_hint_state=True, linearisation="step"
    ),
}


def lqr_design(task: Task) -> LQRDesign:
    """Discrete LQR for the task's plant with its :data:`LQR_SETUPS` entry."""
    try:
        setup = LQR_SETUPS[task.plant.name]
    except KeyError:
        raise KeyError(
            f"no LQR setup for plant {task.plant.name!r}; known: {', '.join(LQR_SETUPS)}"
        ) from None
    x0 = None
    if setup.at_hint_state:
        if task.hint_states is None:
            raise ValueError(f"task {task.name!r} has no hint state to linearise the LQR at")
        x0 = np.asarray(task.hint_states[0], dtype=np.float64)
    return design_lqr(
        task.plant, setup.Q, setup.R, x0=x0, discrete=True, linearisation=setup.linearisation
    )


def lqr_baseline(task: Task) -> tuple[str, Controller] | None:
    """The task's LQR (label, controller), saturated to its action range, or None.

    The maglev's is :class:`MaglevScheduledLQR` (its set-point moves the operating point); the
    other plants get :func:`lqr_design` with their :data:`LQR_SETUPS` entry.
    """
    u_min, u_max = task.actions.min(axis=0), task.actions.max(axis=0)
    if task.plant.name == "maglev":
        scheduled = MaglevScheduledLQR(
            task.plant.params, task.plant.dt_s, u_min=float(u_min[0]), u_max=float(u_max[0])
        )
        return "LQR (set-point scheduled)", scheduled
    if task.plant.name in LQR_SETUPS:
        return "LQR", lqr_design(task).controller(u_min, u_max)
    return None


def baseline_controllers(task: Task) -> dict[str, Controller]:
    """Designed controllers for ``task``, saturated to the range of its action set.

    State-feedback designs are offered only to tasks that observe the plant state itself.
    """
    u_max = task.actions.max(axis=0)
    baselines: dict[str, Controller] = {}
    if task.observe is not None:
        # the designed controllers act on the plant state; a task that observes something
        # else (the swing-up's cos/sin angle) gets only the presets recorded for it by name
        return {"PID (GA-tuned)": pid_preset(task)} if task.name in PID_GAINS else {}
    if task.plant.name == "cartpole":
        baselines["linear (NFQ 2005)"] = nfq2005_cartpole_controller(float(u_max[0]))
    lqr = lqr_baseline(task)
    if lqr is not None:
        baselines[lqr[0]] = lqr[1]
    if task.plant.name == "cstr" and task.goal is not None:
        x2_d = float(task.goal.centre()[task.plant.state_index("x2")])
        baselines["analytical nonlinear"] = CstrLinearisingController(task.plant.params, x2_d)
    if task.name in PID_GAINS:
        baselines["PID (GA-tuned)"] = pid_preset(task)
    return baselines
