"""Pole tasks: the LP03 / NFQ 2005 pole-balancing (avoidance) benchmark."""

from __future__ import annotations

import numpy as np

from loopfit.plants.pole import Pole
from loopfit.tasks.base import Task
from loopfit.tasks.cartpole import draw_cart_and_poles
from loopfit.tasks.costs import AvoidanceCost
from loopfit.tasks.noise import UniformNoise
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

FORCE_N = 50.0
"""Magnitude of the non-zero actions (LP03 sect. 5.1)."""
NOISE_N = 10.0
"""Half-width of the uniform input noise added every cycle (LP03 sect. 5.1)."""
START_PERTURBATION = 0.2
"""Half-width of the start box around upright, in rad and rad/s (LP03's MATLAB code)."""
_NAMES = ("theta", "theta_dot")


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


# -- picture -------------------------------------------------------------------------------
def draw_pole(f: Frame) -> None:
    """The pole on a cart fixed at the centre (the plant has no cart position); positive
    ``theta`` leans the way a positive force pushes."""
    # LP03's length_m is hinge to centre of mass: the rod is twice as long
    draw_cart_and_poles(
        f,
        0.0,
        [(2.0 * f.plant.params.length_m, f.value("theta"))],
        track=(None, None),
        goal=(None, None),
        angle_limits=f.working("theta"),
    )


PROFILE = TaskProfile(picture=draw_pole)


@register_task("pole-balance")
def pole_balance() -> Task:
    """Keep the LP03 pole within 90 deg of upright under +-10 N input noise (avoidance).

    Lagoudakis & Parr (2003, sect. 5.1) and Riedmiller (2005, sect. 3.1, Table 1; the lecture slides
    of Riedmiller, Neural RL for Control, "Pole (avoidance)"): failure when abs(theta) > pi/2
    (terminal, cost C- = 1), zero cost otherwise, gamma 0.95, actions -50, 0, +50 N with U[-10, 10]
    N added to the applied force every cycle. The slide names two actions (+-50 N); LP03 and
    Riedmiller 2005 use three, as here.

    Starts: theta and theta_dot drawn uniformly from [-0.2, 0.2] rad and rad/s, for training and
    test alike. LP03 says only "a randomly perturbed state very close to the equilibrium (0, 0)";
    0.2 is the perturbation of LP03's published MATLAB code (``pendulum_initialize_state.m``).
    NFQ 2005 trains on random-action episodes from upright (about 6 cycles before failure) and
    tests 1000 episodes of at most 3000 cycles (300 s); training episodes here are capped at 3000
    cycles as well, so a random episode ends by failure.
    """
    return Task(
        name="pole-balance",
        description="LP03/NFQ 2005 pole: keep abs(theta) <= 90 deg under +-10 N noise (avoidance)",
        plant=Pole(),
        actions=np.array([[-FORCE_N], [0.0], [FORCE_N]]),
        train_starts=_box(theta=START_PERTURBATION, theta_dot=START_PERTURBATION),
        test_starts=_box(theta=START_PERTURBATION, theta_dot=START_PERTURBATION),
        working=_box(theta=np.pi / 2),
        goal=None,
        terminate_at_goal=False,
        train_cycles=3000,
        test_cycles=3000,
        cost=AvoidanceCost(),
        gamma=0.95,
        input_bounds=Box((-FORCE_N,), (FORCE_N,)),
        input_noise=UniformNoise(NOISE_N),
        profile=PROFILE,
    )
