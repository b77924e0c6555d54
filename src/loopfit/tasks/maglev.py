"""Magnetic levitation task: the NFQCA set-point regulator for the ball of Riedmiller, Neural RL
for Control (lecture slides)."""

from __future__ import annotations

import numpy as np

from loopfit.plants.maglev import Maglev
from loopfit.tasks.base import Task
from loopfit.tasks.costs import Tanh2Cost
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

_NAMES = ("d", "d_dot", "I", "e")
VOLTAGE_MAX_V = 24.0
GOAL_TOLERANCE_M = 0.0005

PROFILE = TaskProfile(
    designed=("maglev-scheduled-lqr",),
    map_variables=("e", "d_dot"),
    # the levitated ball's mass: the load the magnet holds against gravity
    main_parameter="ball_mass_kg",
    # d over the working set (1 to 14 mm); d_dot +-0.5 m/s, the free-fall speed across that
    # gap; I from 0 to the 2.2 A that 24 V drives through 11 Ohm; e = d_d - d moves with d
    observation_ranges=(0.013, 1.0, 2.2, 0.013),
)
"""The set-point-scheduled LQR (its set-point moves the operating point), the value map, the
main parameter and the observation ranges."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


@register_task("maglev-regulator")
def maglev_regulator() -> Task:
    """Bring the ball to the set-point d_d = d + e and hold it there (NoTG).

    The lecture slides ("Magnetic Floating: learning task setup"): state (d, d_dot, I, e),
    voltage input, tanh^2 cost on e with mu = 0.002 m and C = 0.01, NFQCA training in at most
    400 episodes of N = 160 cycles at dt = 0.004 s, so train_cycles = 160. The slides give no
    start states, voltage range or goal tolerance; our choices: starts d in [6, 8] mm at rest
    with I in [0.9, 1.1] A (I_eq(7 mm) = 1.0 A) and e in [-2, 2] mm (set-points from 4 to
    10 mm), the same box for the test set; test episodes of 1000 cycles (4 s); goal
    abs(e) <= 0.5 mm; coil voltage 0 to 24 V (input_bounds; 24 V drives at most 2.2 A, below the
    rig's 3 A), with seven discrete levels 0, 4, ..., 24 V for discrete-action learners.
    Failure: the ball touches the coil (d < 1 mm) or falls onto the post (d > 14 mm).
    gamma = 0.98: the slides note that the tanh^2 cost "might require slight discounting, since
    c = 0 only if y = y^d". Hint states: the equilibria (e = 0, I = I_eq(d)) at set-points 4 to
    10 mm.
    """
    plant = Maglev()
    gaps = np.linspace(0.004, 0.010, 7)
    hints = np.stack(
        [gaps, np.zeros_like(gaps), plant.params.equilibrium_current_a(gaps), np.zeros_like(gaps)],
        axis=1,
    )
    starts = _box(d=(0.006, 0.008), d_dot=0.0, I=(0.9, 1.1), e=0.002)
    return Task(
        name="maglev-regulator",
        description="lecture-slides maglev: bring the ball to the set-point d_d and hold it (NoTG)",
        plant=plant,
        actions=np.linspace(0.0, VOLTAGE_MAX_V, 7)[:, None],
        train_starts=starts,
        test_starts=starts,
        working=_box(d=(0.001, 0.014)),
        goal=_box(e=GOAL_TOLERANCE_M),
        terminate_at_goal=False,
        train_cycles=160,
        test_cycles=1000,
        cost=Tanh2Cost(index=3, mu=0.002, scale=0.01),
        gamma=0.98,
        n_test_starts=200,
        hint_states=hints,
        input_bounds=Box((0.0,), (VOLTAGE_MAX_V,)),
        profile=PROFILE,
    )
