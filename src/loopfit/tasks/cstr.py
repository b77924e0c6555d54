"""CSTR task: temperature regulation by heating/cooling increments, after Riedmiller, Neural RL
for Control (lecture slides)."""

from __future__ import annotations

import numpy as np

from loopfit.plants.cstr import Cstr
from loopfit.tasks.base import Task
from loopfit.tasks.costs import MinimumTimeCost
from loopfit.tasks.profile import LQRWeights, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

_NAMES = ("x1", "x2", "h")
HEATING_STEP = 0.05
TOLERANCE = 0.05

PROFILE = TaskProfile(
    # the "linear, analytically derived" controller of the lecture slides, here an LQR on the
    # one-cycle map at the unstable steady state (the increment is a jump, so the flow Jacobian
    # has no input column), weights (x1, x2, h) (0, 1, 1), R = 10 (docs/design-notes.md); then
    # the slides' analytical nonlinear controller (:mod:`loopfit.control.analytic`).
    designed=("lqr", "cstr-linearising"),
    lqr=LQRWeights(
        np.diag([0.0, 1.0, 1.0]), np.array([[10.0]]), at_hint_state=True, linearisation="step"
    ),
    # the heat-transfer coefficient beta is the gain through which the heating/cooling h acts
    # on the temperature (x2_dot = ... - beta (x2 - h))
    main_parameter="heat_transfer",
    # x1 = c_A / c_Af in [0, 1]; x2 from the feed temperature 0 to the runaway limit 8; h within
    # the heating limit +-2
    observation_ranges=(1.0, 8.0, 4.0),
)
"""Designed controllers of the CSTR task."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


@register_task("cstr-temperature")
def cstr_temperature() -> Task:
    """Hold the reactor temperature x2 at the unstable middle steady state (NoTG).

    The lecture slides: actions change the heating/cooling by -0.05, 0, +0.05; the controller sees
    concentration x1 and temperature x2 (here also the heating variable h, a plant state the
    actions integrate, so the state stays Markov); set-point regulation with c = 0 if
    abs(x2 - x2_d) < delta, else 1, which we scale to c_trans = 0.01 (the minimum-time
    convention for sigmoid-output Q networks, Riedmiller 2005; the policy is the same).
    Our choices where the slides are silent: x2_d = 2.7517, the unstable middle steady state at
    h = 0 (x1 = 0.5528), the classic hard case; delta = 0.05; starts x1 in [0.5, 0.6], x2 in
    [2.55, 2.95], h in [-0.1, 0.1]; 200-cycle training episodes (20 residence times), 500-cycle
    tests; failure on thermal runaway x2 > 8 (the upper steady state is at 4.7); gamma 1.
    Hint state: the steady state itself.
    """
    plant = Cstr()
    x1_d, x2_d = plant.params.steady_states(0.0)[1]
    starts = _box(x1=(0.5, 0.6), x2=(2.55, 2.95), h=0.1)
    return Task(
        name="cstr-temperature",
        description="lecture-slides CSTR: hold the temperature at the unstable steady state (NoTG)",
        plant=plant,
        actions=np.array([[-HEATING_STEP], [0.0], [HEATING_STEP]]),
        train_starts=starts,
        test_starts=starts,
        working=_box(x2=(-np.inf, 8.0)),
        goal=_box(x2=(x2_d - TOLERANCE, x2_d + TOLERANCE)),
        terminate_at_goal=False,
        train_cycles=200,
        test_cycles=500,
        cost=MinimumTimeCost(0.01),
        gamma=1.0,
        n_test_starts=200,
        hint_states=np.array([[x1_d, x2_d, 0.0]]),
        profile=PROFILE,
    )
