"""Bus suspension task: settle the body-wheel displacement after a road step."""

from __future__ import annotations

import numpy as np

from loopfit.plants.bus_suspension import BusSuspension
from loopfit.tasks.base import Task
from loopfit.tasks.costs import MinimumTimeCost
from loopfit.tasks.profile import LQRWeights, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

_NAMES = ("x1", "x2", "y1", "x4", "w")
FORCE_MAX_N = 10000.0
TOLERANCE_M = 0.005
ROAD_STEP_M = 0.1

LQR_WEIGHTS = LQRWeights(
    # The road height w is exogenous: no force moves it, so (A, B) is not stabilisable and the
    # LQR regulates z = (x1 - w, x2, y1, x4) instead, coordinates that evolve without w (the
    # tutorial's equations see W only through X1 - W); after a road step the bus rests at
    # z = 0, body and wheel lifted by w. Bryson's rule, Q_ii = 1 / z_i,max^2 and
    # R = 1 / u_max^2: the body within the road step's 0.1 m of the road, the body-wheel gap y1
    # within the goal's 5 mm, the actuator's 10 kN; velocities and x4 unweighted. Saturated at
    # +-10 kN.
    np.diag([1.0 / ROAD_STEP_M**2, 0.0, 1.0 / TOLERANCE_M**2, 0.0]),
    np.array([[1.0 / FORCE_MAX_N**2]]),
    coordinates=np.array(
        [
            [1.0, 0.0, 0.0, 0.0, -1.0],
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
        ]
    ),
)
"""The LQR of ``bus-suspension``."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


@register_task("bus-suspension")
def bus_suspension() -> Task:
    """After a road step, bring Y1 = X1 - X2 within 5 mm and keep it there (NoTG).

    Control Tutorials "Suspension": a 10 cm road step W; the body-wheel displacement should
    overshoot by less than 5% (5 mm) and settle within 5 s. The road is the plant's exogenous
    state ``w`` (zero derivative): each episode starts at rest, (0, 0, 0, 0, w0), which is the
    tutorial's step of height w0 at t = 0; w0 is drawn from [-0.1, 0.1] m. Our choices:
    actuator force limited to +-10 kN (the tutorial puts no limit), discrete forces -10, -2.5,
    0, 2.5, 10 kN; goal abs(Y1) <= 5 mm; failure beyond the suspension travel abs(Y1) > 0.25 m;
    500-cycle episodes (5 s, the tutorial's settling time), 1000-cycle tests; gamma 1.
    """
    starts = _box(x1=0.0, x2=0.0, y1=0.0, x4=0.0, w=ROAD_STEP_M)
    return Task(
        name="bus-suspension",
        description="bus suspension: body-wheel gap within 5 mm after a road step",
        plant=BusSuspension(),
        actions=np.array([-FORCE_MAX_N, -2500.0, 0.0, 2500.0, FORCE_MAX_N])[:, None],
        train_starts=starts,
        test_starts=starts,
        working=_box(y1=0.25),
        goal=_box(y1=TOLERANCE_M),
        terminate_at_goal=False,
        train_cycles=500,
        test_cycles=1000,
        cost=MinimumTimeCost(0.01),
        gamma=1.0,
        n_test_starts=100,
        hint_states=np.zeros((1, 5)),
        input_bounds=Box((-FORCE_MAX_N,), (FORCE_MAX_N,)),
        profile=TaskProfile(
            designed=("lqr",),
            lqr=LQR_WEIGHTS,
            # the quarter bus's body mass M1: the load the suspension carries (passengers)
            main_parameter="body_mass_kg",
            # y1 over the working set (+-0.25 m), w over the road steps (+-0.1 m); x1 +-0.3 m,
            # x2 +-1 m/s, x4 +-3 m/s: the largest of random forces from the starts (0.24 m,
            # 0.93 m/s, 2.0 m/s) rounded up
            observation_ranges=(0.6, 2.0, 0.5, 6.0, 2 * ROAD_STEP_M),
        ),
    )
