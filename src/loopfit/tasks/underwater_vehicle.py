"""Underwater vehicle task: reach and hold 4 m/s (Hafner & Riedmiller 2011; ReLe)."""

from __future__ import annotations

import numpy as np

from loopfit.plants.underwater_vehicle import UnderwaterVehicle
from loopfit.tasks.base import Task
from loopfit.tasks.costs import MinimumTimeCost
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

SET_POINT_M_S = 4.0
TOLERANCE_M_S = 0.3
THRUST_MAX_N = 30.0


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
            # the vehicle's effective mass (its base; the model adds 1.5 sin(abs(v)) kg)
            main_parameter="mass_base_kg",
            observation_ranges=(10.0,),  # v over the starts, ReLe's velocityRange [-5, 5] m/s
        ),
    )
