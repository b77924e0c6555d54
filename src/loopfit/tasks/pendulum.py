"""Pendulum tasks: Gymnasium Pendulum-v1's swing-up, and the same with its cost scaled for NFQ."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from loopfit.plants.pendulum import Pendulum, angle_normalize
from loopfit.tasks.base import Task
from loopfit.tasks.canvas import GOAL_LINE, INPUT, JOINT, POLE, View
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

MAX_TORQUE_N_M = 2.0
"""Gymnasium Pendulum-v1's torque limit."""
MAX_COST = float(np.pi**2 + 0.1 * 8.0**2 + 0.001 * MAX_TORQUE_N_M**2)
"""Largest Gymnasium cost, pi^2 + 0.1 * 8^2 + 0.001 * 2^2 = 16.2736044 (its docstring)."""
GAMMA = 0.99
"""Discount of both tasks (the quadrotor altitude thesis's DDPG on Pendulum, sect. 3.4)."""
_NAMES = ("theta", "theta_dot")


@dataclass(frozen=True)
class PendulumCost:
    """Gymnasium's cost, c = scale * (wrap(theta)^2 + 0.1 theta_dot^2 + 0.001 u^2).

    Evaluated on the state in which the action is taken and on the input clipped to
    +-``max_torque_n_m``, exactly as ``PendulumEnv.step`` computes ``-reward`` (the quadrotor
    altitude thesis, table 3.2). ``scale = 1 / MAX_COST`` maps it into [0, 1] for sigmoid-output Q
    networks.
    """

    scale: float = 1.0
    angle_weight: float = 1.0
    speed_weight: float = 0.1
    torque_weight: float = 0.001
    max_torque_n_m: float = MAX_TORQUE_N_M

    def __post_init__(self) -> None:
        for name in ("scale", "max_torque_n_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"PendulumCost.{name} must be a positive number, got {value!r}")
        for name in ("angle_weight", "speed_weight", "torque_weight"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"PendulumCost.{name} must be finite and >= 0, got {value!r}")

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        u = np.clip(
            np.asarray(action, dtype=np.float64)[:, 0], -self.max_torque_n_m, self.max_torque_n_m
        )
        cost = (
            self.angle_weight * angle_normalize(state[:, 0]) ** 2
            + self.speed_weight * state[:, 1] ** 2
            + self.torque_weight * u**2
        )
        return self.scale * cost


def observe_cos_sin(x: np.ndarray) -> np.ndarray:
    """Gymnasium's observation (cos theta, sin theta, theta_dot), shape (B, 3)."""
    x = np.asarray(x, dtype=np.float64)
    return np.stack([np.cos(x[:, 0]), np.sin(x[:, 0]), x[:, 1]], axis=1)


# -- picture -------------------------------------------------------------------------------
def draw_pendulum(f: Frame) -> None:
    """The rod at ``theta`` from upright (counter-clockwise positive), the upright target
    dashed and the torque as an arc."""
    c = f.canvas
    length = f.plant.params.length_m
    theta = f.value("theta")
    top, bottom = c.text_band, c.height - 6
    scale = min(c.width, bottom - top) / (2 * 1.12 * length)
    view = View(scale, (c.width / 2, (top + bottom) / 2))
    pivot = view(0, 0)
    c.dashed(pivot, view(0, 1.06 * length), GOAL_LINE, 1.5)  # the target: upright
    frac = f.input_fraction()
    if frac is not None and abs(frac) > 1e-9:
        r = 0.3 * length
        phis = np.pi / 2 + np.linspace(0.0, frac * np.radians(240.0), 40)  # ccw positive
        points = [view(r * math.cos(p), r * math.sin(p)) for p in phis]
        c.arrow(points, INPUT, 3.0, 9.0)
    width = float(np.clip(0.08 * length * scale, 4.0, 14.0))
    tip = view(-length * math.sin(theta), length * math.cos(theta))
    c.rod(pivot, tip, POLE, width)
    c.circle(pivot, 0.35 * width, JOINT)


PROFILE = TaskProfile(picture=draw_pendulum)


def _swingup(name: str, description: str, scale: float) -> Task:
    starts = Box.from_bounds(_NAMES, {"theta": np.pi, "theta_dot": 1.0})
    return Task(
        name=name,
        description=description,
        plant=Pendulum(update="gymnasium"),
        actions=np.array([[-MAX_TORQUE_N_M], [0.0], [MAX_TORQUE_N_M]]),
        train_starts=starts,
        test_starts=starts,
        working=Box.from_bounds(_NAMES, {}),
        goal=None,
        terminate_at_goal=False,
        train_cycles=200,
        test_cycles=200,
        cost=PendulumCost(scale=scale),
        gamma=GAMMA,
        observe=observe_cos_sin,
        input_bounds=Box((-MAX_TORQUE_N_M,), (MAX_TORQUE_N_M,)),
        profile=PROFILE,
    )


@register_task("pendulum-swingup")
def pendulum_swingup() -> Task:
    """Gymnasium Pendulum-v1 as a task: swing up and balance, cost = -reward.

    The plant steps with Gymnasium's exact semi-implicit update (``Pendulum(update=
    "gymnasium")``); the cost is Gymnasium's unscaled (0 to 16.27 per cycle); no failure (the
    working set is unbounded); 200-cycle episodes (Gymnasium's TimeLimit), truncated, never
    terminal; starts theta in [-pi, pi] rad, theta_dot in [-1, 1] rad/s, for training and test;
    observation (cos theta, sin theta, theta_dot). Discrete actions -2, 0, +2 N m (the extremes
    and zero; Gymnasium's action space is the continuous [-2, 2], the ``input_bounds``).
    gamma 0.99 as the quadrotor altitude thesis uses for DDPG on Pendulum; Gymnasium itself
    does not fix one. With gamma 1 and bootstrapping through truncation the values would grow
    without bound, since the cost is rarely exactly zero.
    """
    return _swingup(
        "pendulum-swingup",
        "Gymnasium Pendulum-v1: swing up and balance, cost = -reward, 200 cycles",
        1.0,
    )


@register_task("pendulum-swingup-nfq")
def pendulum_swingup_nfq() -> Task:
    """``pendulum-swingup`` with the cost scaled by (1 - gamma) / 16.2736 for NFQ.

    Each immediate cost then lies in [0, 0.01] (NFQ's c_trans scale) and every discounted
    return in [0, 1], below the failure target C- = 1 that a sigmoid-output Q network can
    represent (Riedmiller 2005). Returns are those of ``pendulum-swingup`` times
    (1 - 0.99) / 16.2736.
    """
    return _swingup(
        "pendulum-swingup-nfq",
        "Pendulum-v1 swing-up, cost scaled so that discounted returns lie in [0, 1] (NFQ)",
        (1.0 - GAMMA) / MAX_COST,
    )
