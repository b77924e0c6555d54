"""Mobile robot positioning task: the reach-and-keep-a-position example of Riedmiller, Neural RL
for Control (lecture slides)."""

from __future__ import annotations

import numpy as np

from loopfit.plants.mobile_robot import MobileRobot
from loopfit.tasks.base import Task
from loopfit.tasks.costs import MinimumTimeCost
from loopfit.tasks.profile import PIDChannel, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

_NAMES = ("p", "v", "e")
SPEEDS_M_S = (-1.0, -0.2, 0.0, 0.2, 1.0)

POSITION_PID = PIDPreset(
    # A PID on the position error: the observation is (e, v) with e = p_d - p, so the PID acts
    # on column 0 with set-point 0 (its error is -e, hence negative gains; the derivative on
    # the measurement, -de/dt, is the speed v) and commands the speed, limited to the task's
    # input range +-1 m/s (the span of its action set, which continuous learners get too).
    # The robot integrates its speed, so no integral is needed for a zero offset:
    # the integral of the error is clamped at +-0.1 m s (anti-windup) and the GA may use it.
    PIDStructure(
        (PIDChannel(0, setpoint=0.0, windup=0.1),),
        u_min=min(SPEEDS_M_S),
        u_max=max(SPEEDS_M_S),
        scale=(-2.0, -1.0, -0.2),
    ),
    # loopfit bench pid-tuning --tasks mobile-robot-positioning (seed 0, 2026-12-19); the GA's
    # ki is tiny and of the other sign (through the clamp at most 0.005 m/s)
    gains=((-4.266273, 0.053480, -0.109168),),
)
"""The GA-tuned PID of ``mobile-robot-positioning``."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


def _observe(x: np.ndarray) -> np.ndarray:
    """The controller sees the position error and the speed, (e, v)."""
    return x[:, [2, 1]]


@register_task("mobile-robot-positioning")
def mobile_robot_positioning() -> Task:
    """Drive to the target p_d = p + e, stop there and stay (NoTG, minimum time).

    The lecture slides: reach and keep a position fast without overshoot; state position error and
    speed; drive back and forth at a few speeds. Our choices: commanded speeds -1, -0.2, 0,
    0.2, 1 m/s (fast and slow both ways and stop); goal abs(e) <= 2 cm and abs(v) <= 0.05 m/s
    (at rest on the target; an overshoot leaves the goal and costs time); starts at rest with
    p in [-1, 1] m and e in [-2, 2] m; the robot fails when it leaves the field abs(p) > 5 m;
    100-cycle training episodes (3.3 s), 300-cycle tests; gamma 1. Observation (e, v).
    """
    starts = _box(p=1.0, v=0.0, e=2.0)
    return Task(
        name="mobile-robot-positioning",
        description="lecture-slides mobile robot: reach a position fast, stop and stay (NoTG)",
        plant=MobileRobot(),
        actions=np.array(SPEEDS_M_S)[:, None],
        train_starts=starts,
        test_starts=starts,
        working=_box(p=5.0),
        goal=_box(v=0.05, e=0.02),
        terminate_at_goal=False,
        train_cycles=100,
        test_cycles=300,
        cost=MinimumTimeCost(0.01),
        gamma=1.0,
        n_test_starts=200,
        observe=_observe,
        hint_states=np.array([[0.0, 0.0, 0.0]]),
        profile=TaskProfile(
            pid=POSITION_PID,
            map_variables=("e", "v"),
            # the speed loop's time constant, the plant's only parameter (the robot's mass over
            # its drive's gain)
            main_parameter="speed_time_constant_s",
            # e over the targets (within +-2 m of the start), v over the commanded speeds +-1 m/s
            observation_ranges=(4.0, 2.0),
        ),
    )
