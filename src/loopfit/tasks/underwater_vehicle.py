"""Underwater vehicle task: reach and hold 4 m/s (Hafner & Riedmiller 2011; ReLe)."""

from __future__ import annotations

import dataclasses

import numpy as np

from loopfit.plants.underwater_vehicle import UnderwaterVehicle
from loopfit.tasks.base import Task
from loopfit.tasks.costs import MinimumTimeCost, SumCost, Tanh2Cost
from loopfit.tasks.profile import PIDChannel, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

SET_POINT_M_S = 4.0
TOLERANCE_M_S = 0.3
THRUST_MAX_N = 30.0
HOLDING_THRUST_N = UnderwaterVehicle().holding_thrust(SET_POINT_M_S)
"""The thrust that holds the set-point, 16.82 N (:meth:`UnderwaterVehicle.holding_thrust`)."""

SPEED_PID = PIDPreset(
    # A PID on the speed v (observation column 0, set-point 4 m/s, derivative on the
    # measurement), the holding thrust as feed-forward bias (as the quadrotor's hover pwm), the
    # integral of the error clamped at +-1 m (anti-windup) and the output at the +-30 N thrust
    # range. Genes are scaled to N per m/s (and per m, per m/s^2).
    PIDStructure(
        (PIDChannel(0, setpoint=SET_POINT_M_S, windup=1.0),),
        bias=HOLDING_THRUST_N,
        u_min=-THRUST_MAX_N,
        u_max=THRUST_MAX_N,
        scale=(10.0, 10.0, 1.0),
    ),
    # loopfit bench pid-tuning --tasks underwater-vehicle (seed 0, 2026-12-19). The GA's kp is
    # slightly negative (the fitness hardly depends on it: the integral and the drag do the
    # work); linearised at 4 m/s the loop is stable, poles -1.53 +- 1.09j 1/s (the drag's
    # slope 3.35 1/s outweighs kp's -0.29 1/s)
    gains=((-0.543481, 6.637917, -0.080495),),
)
"""The GA-tuned PID of ``underwater-vehicle``."""


@register_task("underwater-vehicle")
def underwater_vehicle() -> Task:
    """Reach v = 4 +- 0.3 m/s and hold it (NoTG, minimum time).

    Hafner & Riedmiller (2011), as implemented in ReLe (``UWVSettings``): thrust in [-30, 30] N
    (input_bounds), five discrete actions -30, -15, 0, 15, 30 N (ReLe's ``actionList``), starts
    v uniform in [-5, 5] m/s, cost 0 within the tolerance and C = 0.01 outside, horizon 800
    cycles of 0.03 s, gamma 0.99 (ReLe's default). No failure: the working set is unbounded.
    """
    starts = Box((-5.0,), (5.0,))
    return Task(
        name="underwater-vehicle",
        description="Hafner & Riedmiller 2011 underwater vehicle: reach and hold 4 +- 0.3 m/s",
        plant=UnderwaterVehicle(),
        actions=np.linspace(-THRUST_MAX_N, THRUST_MAX_N, 5)[:, None],
        train_starts=starts,
        test_starts=starts,
        working=Box((-np.inf,), (np.inf,)),
        goal=Box((SET_POINT_M_S - TOLERANCE_M_S,), (SET_POINT_M_S + TOLERANCE_M_S,)),
        terminate_at_goal=False,
        train_cycles=800,
        test_cycles=800,
        cost=MinimumTimeCost(0.01),
        gamma=0.99,
        n_test_starts=200,
        hint_states=np.array([[SET_POINT_M_S]]),
        input_bounds=Box((-THRUST_MAX_N,), (THRUST_MAX_N,)),
        profile=TaskProfile(
            pid=SPEED_PID,
            # the vehicle's effective mass (its base; the model adds 1.5 sin(abs(v)) kg)
            main_parameter="mass_base_kg",
            observation_ranges=(10.0,),  # v over the starts, ReLe's velocityRange [-5, 5] m/s
        ),
    )


@register_task("underwater-vehicle-tanh2")
def underwater_vehicle_tanh2() -> Task:
    """``underwater-vehicle`` with a tanh^2 term on the speed error beside the minimum-time cost.

    c = 0.01 outside the goal + 0.01 tanh^2(abs(v - 4) w), w set so that the term reaches 95 %
    of 0.01 at the 0.3 m/s tolerance (Riedmiller, Neural RL for Control (lecture slides)): inside
    the goal, where the minimum-time cost is flat, it still pulls v to the set-point. Judged on
    ``underwater-vehicle`` (the same plant, starts, goal and test set).
    """
    task = underwater_vehicle()
    cost = SumCost(
        (task.cost, Tanh2Cost(index=0, mu=TOLERANCE_M_S, scale=0.01, target=SET_POINT_M_S))
    )
    return dataclasses.replace(
        task,
        name="underwater-vehicle-tanh2",
        description=f"{task.description}, minimum-time + tanh^2 cost on v",
        cost=cost,
        judged_on="underwater-vehicle",
    )
