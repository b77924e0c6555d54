"""Cart-pole swing-up: from hanging down, swing the pole up and balance it (NoTG).

The task of Deisenroth & Rasmussen (2011) "PILCO: a model-based and data-efficient approach
to policy search" (ICML), sect. 4, and of the swing-up experiments in Lange, Hafner &
Riedmiller (2025) "NFQ2.0: the CartPole benchmark revisited" (arXiv 2511.12644), here on the
loopfit :class:`~loopfit.plants.cartpole.CartPole` plant with its defaults (Barto/Sutton/Florian
frictionless cart-pole, m_c 1.0 kg, m_p 0.1 kg, half-length 0.5 m, dt 0.02 s, RK4). NFQ 2005
has no swing-up task.

Angles
    The plant's theta is not wrapped (a pole that turns over twice has theta near 4 pi), and
    upright means theta = 0 modulo 2 pi. The controller therefore observes
    (x, x_dot, cos theta, sin theta, theta_dot) (:func:`observe_cos_sin`, the observation of
    PILCO and of Gymnasium Pendulum-v1), and the cost depends on theta only through
    cos theta and sin theta.

Cost
    :class:`PoleTipCost`, PILCO's saturating cost
    c(s) = scale * (1 - exp(-d^2 / (2 sigma^2))), where d is the distance of the pole tip
    (x + L sin theta, L cos theta) from its upright position over the track centre (0, L),
    L = 1.0 m the full pole length:
    d^2 = (x + L sin theta)^2 + L^2 (cos theta - 1)^2. It is 0 upright over x = 0, about
    ``scale`` when hanging (d = 2 L), and periodic in theta. PILCO uses sigma = 0.25 m for its 0.6 m
    pole; we take sigma = 0.5 m (half the pole length, about PILCO's ratio 0.42). ``scale`` is 0.01,
    the NFQ family's c_trans (PILCO: 1, and no failure; why 0.01: docs/design-notes.md). Like
    MinimumTimeCost, the cost belongs to the state in which the action is taken, c(s, u) = c(s).

Goal
    Upright over the track's middle: abs(x) <= 0.5 m and theta within 0.2 rad of 0 modulo
    2 pi (a :class:`~loopfit.tasks.regions.Box` with theta as an angle dimension, wrapped
    before comparing). The goal does not enter the cost; it grades the test: a policy is
    successful when no test episode fails and every one ends in the goal, and its "cycles
    outside the goal" is the time it takes to swing up and settle. ``hint_states`` is the
    upright state over the centre (0, 0, 0, 0), where the cost is exactly zero.

Start, end
    Starts hanging: x, x_dot, theta_dot uniform in [-0.1, 0.1], theta uniform in
    [pi - 0.1, pi + 0.1] (PILCO draws from a Gaussian with std 0.1 around hanging down).
    Failure (terminal, C- = 1): abs(x) > 2.4 m, the cart-pole tasks' track (PILCO's simulated
    track is unbounded).
    Actions {-10, 0, +10} N (0 helps the pole rest upright); 250-cycle (5 s) training and
    500-cycle (10 s) test episodes (PILCO's episodes last 2.5 s; ours leave time to balance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopfit.plants.cartpole import CartPole
from loopfit.tasks.base import Task
from loopfit.tasks.cartpole import PROFILE
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

FORCE_N = 10.0
TRACK_HALF_M = 2.4
GOAL_X_M = 0.5
GOAL_THETA_RAD = 0.2
_NAMES = ("x", "x_dot", "theta", "theta_dot")


def observe_cos_sin(x: np.ndarray) -> np.ndarray:
    """Cart-pole states (B, 4) -> observations (x, x_dot, cos theta, sin theta, theta_dot)."""
    theta = x[:, 2]
    return np.stack([x[:, 0], x[:, 1], np.cos(theta), np.sin(theta), x[:, 3]], axis=1)


@dataclass(frozen=True)
class PoleTipCost:
    """PILCO's saturating cost on the pole tip's distance from upright, times ``scale``.

    c(s) = scale * (1 - exp(-d^2 / (2 width_m^2))),
    d^2 = (x + L sin theta)^2 + L^2 (cos theta - 1)^2 with L = ``pole_length_m``, the distance
    between the tip and its upright position over x = 0 (Deisenroth & Rasmussen 2011). The
    state columns of x and theta are ``x_index`` and ``theta_index``. Costs lie in
    [0, ``scale``), are zero only upright over x = 0 and are 2 pi-periodic in theta.
    """

    pole_length_m: float = 1.0
    width_m: float = 0.5
    scale: float = 0.01
    x_index: int = 0
    theta_index: int = 2

    def __post_init__(self) -> None:
        for name in ("pole_length_m", "width_m", "scale"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"PoleTipCost.{name} must be a positive number, got {value!r}")

    def saturation(self, state: np.ndarray) -> np.ndarray:
        """1 - exp(-d^2 / (2 sigma^2)) in [0, 1) for a batch of states (B, n)."""
        state = np.asarray(state, dtype=np.float64)
        x, theta = state[:, self.x_index], state[:, self.theta_index]
        L = self.pole_length_m
        d2 = (x + L * np.sin(theta)) ** 2 + (L * (np.cos(theta) - 1.0)) ** 2
        return -np.expm1(-d2 / (2.0 * self.width_m**2))

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        return self.scale * self.saturation(state)


@register_task("cartpole-swingup")
def cartpole_swingup() -> Task:
    """Swing the pole up from hanging down and balance it over the track centre (NoTG).

    PILCO saturating pole-tip cost (sigma 0.5 m, scale 0.01) on the CartPole plant; observation
    (x, x_dot, cos theta, sin theta, theta_dot); actions {-10, 0, +10} N; failure abs(x) > 2.4 m;
    starts hanging with small noise; 250/500-cycle episodes; gamma 0.98; goal upright within
    0.2 rad over abs(x) <= 0.5 m, for grading only (module docstring).
    """
    plant = CartPole()
    starts = Box(
        (-0.1, -0.1, np.pi - 0.1, -0.1),
        (0.1, 0.1, np.pi + 0.1, 0.1),
    )
    return Task(
        name="cartpole-swingup",
        description="swing the cart-pole's pole up from hanging down and balance it (NoTG)",
        plant=plant,
        actions=np.array([[-FORCE_N], [0.0], [FORCE_N]]),
        train_starts=starts,
        test_starts=starts,
        working=Box.from_bounds(_NAMES, {"x": TRACK_HALF_M}),
        goal=Box.from_bounds(_NAMES, {"x": GOAL_X_M, "theta": GOAL_THETA_RAD}, angles=["theta"]),
        terminate_at_goal=False,
        train_cycles=250,
        test_cycles=500,
        cost=PoleTipCost(pole_length_m=2.0 * plant.params.half_length_m),
        gamma=0.98,
        observe=observe_cos_sin,
        hint_states=np.zeros((1, 4)),
        input_bounds=Box((-FORCE_N,), (FORCE_N,)),
        profile=PROFILE.without_designs(),  # the state feedbacks do not see cos/sin theta
    )
