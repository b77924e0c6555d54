"""Quadrotor altitude tasks: set-point regulation of the hector quadrotor's altitude, after the
quadrotor altitude thesis ("A reinforcement learning study for quadrotor altitude control")."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from loopfit.plants.quadrotor import PWM_MAX, Quadrotor
from loopfit.tasks.base import Task
from loopfit.tasks.canvas import (
    CART,
    GOAL,
    GOAL_LINE,
    GROUND,
    GROUND_LINE,
    INPUT,
    JOINT,
    LIMIT,
    MUTED,
    ROTOR,
    TEXT,
    View,
)
from loopfit.tasks.costs import AbsoluteInputCost, QuadraticCost, SumCost, Tanh2Cost
from loopfit.tasks.integrating import with_integrating_input
from loopfit.tasks.markov import with_history
from loopfit.tasks.picture import Frame
from loopfit.tasks.profile import PIDChannel, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

_NAMES = ("z_err", "z_dot", "omega", "z_d")
HOVER_PWM = 121.0
"""The pwm near which the quadrotor hovers (the quadrotor altitude thesis): v_g, the PID's
feed-forward; the model's exact hover level is ``Quadrotor().hover()[1]`` = 121.11."""
SET_POINT_M = 3.0
"""Altitude set-point z_d in m (the quadrotor altitude thesis, sect. 4.3.1: "set to 3 in all
cases")."""
PWM_OFFSETS = (-40.0, -10.0, -3.0, -1.0, 0.0, 1.0, 3.0, 10.0, 40.0)
"""Discrete action set: pwm 121 (the thesis's hover level) plus these offsets, in pwm.

Near hover one pwm step changes z_ddot by about 0.1 m/s^2: +-1 and +-3 hold the altitude,
+-10 (about 1 m/s^2) and +-40 (about 4 m/s^2) move it.
"""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


@dataclass(frozen=True)
class AltitudeCost:
    """The quadrotor altitude thesis's rewards R1 to R4 (eqs. 4.11-4.14) as costs c = R_max - R.

    With z_err = z - z_d, v the pwm applied, v_g = ``hover_pwm``, v_max = ``pwm_max`` and
    dv = v - v_prev (the previous pwm, state column ``prev_pwm_index``; R3 and R4 only):

    - R1 = K_z exp(-abs(z_err)), as c1 = K_z (1 - exp(-abs(z_err)))
    - R2 = R1 - K_v ((v - v_g) / v_max)^2, as c2 = c1 + K_v ((v - v_g) / v_max)^2
    - R3 = R2 - K_dv (dv / v_max)^2, as c3 = c2 + K_dv (dv / v_max)^2
    - R4 = K_zdot exp(-abs(z_dot)) - K_dv (dv / v_max)^2 while the quadrotor moves towards
      z_d (sign(z_dot) != sign(z_err)) or slower than epsilon = 0.02 m/s, else
      -K_dv (dv / v_max)^2; as c4 = K_zdot (1 - exp(-abs(z_dot)) [towards]) + K_dv (...)^2.
      (The thesis prints the condition as sgn(z_dot) != sgn(z_dot); the text around it says
      "velocity in the direction of the desired altitude", which is what we implement.)

    Constants (all from the thesis): K_z = 1e-2, K_v = K_dv = 1e-3, K_zdot = 1e-2 ("as
    before"). Every cost lies in [0, 0.012), so sums over an episode fit sigmoid Q outputs.
    Over a fixed-length episode minimising the summed cost is maximising the summed reward;
    where an episode ends early by failure the two differ: the thesis's agent loses the rewards
    it would still have collected, here failure carries the terminal cost C- = 1. The cost
    belongs to the state in which the action is taken (the convention of Riedmiller, Neural RL
    for Control (lecture slides)).
    """

    k_z: float = 1e-2
    z_err_index: int = 0
    reward: int = 1
    k_v: float = 1e-3
    k_dv: float = 1e-3
    k_zdot: float = 1e-2
    hover_pwm: float = HOVER_PWM
    pwm_max: float = PWM_MAX
    approach_tolerance_m_s: float = 0.02
    z_dot_index: int = 1
    prev_pwm_index: int | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.k_z) and 0 < self.k_z <= 1):
            raise ValueError(f"AltitudeCost.k_z must lie in (0, 1], got {self.k_z!r}")
        if self.reward not in (1, 2, 3, 4):
            raise ValueError(
                f"AltitudeCost.reward must be 1, 2, 3 or 4 (R1..R4), got {self.reward!r}"
            )
        if self.reward >= 3 and self.prev_pwm_index is None:
            raise ValueError(
                f"R{self.reward} penalises the input change: give prev_pwm_index, the state "
                "column of the previous pwm (the lookback task's pwm_prev1)"
            )
        for name in ("k_v", "k_dv", "k_zdot", "approach_tolerance_m_s"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"AltitudeCost.{name} must be >= 0, got {getattr(self, name)!r}")

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        z_err = state[:, self.z_err_index]
        if self.reward == 4:
            z_dot = state[:, self.z_dot_index]
            towards = (np.sign(z_dot) != np.sign(z_err)) | (
                np.abs(z_dot) < self.approach_tolerance_m_s
            )
            cost = self.k_zdot * (1.0 - np.exp(-np.abs(z_dot)) * towards)
        else:
            cost = self.k_z * (1.0 - np.exp(-np.abs(z_err)))
        if self.reward == 1:
            return cost
        pwm = np.asarray(action, dtype=np.float64).reshape(len(state), -1)[:, 0]
        if self.reward in (2, 3):
            cost = cost + self.k_v * ((pwm - self.hover_pwm) / self.pwm_max) ** 2
        if self.reward >= 3:
            change = pwm - state[:, self.prev_pwm_index]
            cost = cost + self.k_dv * (change / self.pwm_max) ** 2
        return cost


@dataclass(frozen=True)
class AltitudeObservation:
    """The quadrotor altitude thesis's observation less the previous input: (z_err, z_dot, z_ddot).

    z_ddot is the plant's vertical acceleration at the state (it depends on rotor speed and
    climb rate only, not on the input about to be applied).
    """

    plant: Quadrotor

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.column_stack([x[:, 0], x[:, 1], self.plant.acceleration(x)])


# -- picture -------------------------------------------------------------------------------
def draw_quadrotor(f: Frame) -> None:
    """The altitude z = z_err + z_d over the ground with an altitude scale, the set-point line
    and goal band, the working set's altitude limits and a pwm gauge; the airframe enlarged."""
    c = f.canvas
    z_d = f.value("z_d")
    z = f.value("z_err") + z_d
    w_lo, w_hi = f.working("z_err")
    g_lo, g_hi = f.goal("z_err")
    z_top = z_d + (w_hi if w_hi is not None else 2.0) + 0.6
    z_bot = min(0.0, z_d + (w_lo if w_lo is not None else -2.0)) - 0.3
    top, bottom = c.text_band, c.height - 4
    scale = (bottom - top) / (z_top - z_bot)
    axis_x = 34.0
    view = View(scale, ((axis_x + c.width) / 2, bottom + z_bot * scale))

    ground = view(0, 0)[1]
    c.rectangle(0, ground, c.width, c.height + 2, GROUND)
    c.line([(0, ground), (c.width, ground)], GROUND_LINE, 2)
    left, right = axis_x + 6, c.width - 30
    if g_lo is not None or g_hi is not None:
        b0 = view(0, z_d + (g_lo if g_lo is not None else -0.05))[1]
        b1 = view(0, z_d + (g_hi if g_hi is not None else 0.05))[1]
        c.rectangle(left, min(b0, b1 - 2), right, max(b1, b0 + 2), GOAL)
    c.dashed((left, view(0, z_d)[1]), (right, view(0, z_d)[1]), GOAL_LINE, 1.5)
    label_y = min(view(0, z_d)[1], view(0, z_d + (g_hi if g_hi is not None else 0.0))[1]) - 4
    c.text(right - 2, label_y, f"z_d = {z_d:g} m", GOAL_LINE, "rb")
    for b in (w_lo, w_hi):
        if b is not None:
            y = view(0, z_d + b)[1]
            c.dashed((left, y), (right, y), LIMIT, 1.5)

    # altitude scale [m]
    c.line([(axis_x, view(0, z_bot)[1]), (axis_x, view(0, z_top)[1])], MUTED, 1)
    step = 1.0 if z_top - z_bot <= 12 else float(10 ** math.floor(math.log10(z_top - z_bot)))
    for k in range(math.ceil(z_bot / step), math.floor(z_top / step) + 1):
        y = view(0, k * step)[1]
        c.line([(axis_x - 4, y), (axis_x, y)], MUTED, 1)
        c.text(axis_x - 6, y, f"{k * step:g} m", MUTED, "rm")

    # the airframe, enlarged: arms, body, rotor discs
    cx, cy = view(0, z)
    arm = float(np.clip(3.0 * f.plant.params.arm_length_m * scale, 30.0, 0.18 * c.width))
    c.line([(cx - arm, cy), (cx + arm, cy)], JOINT, 4)
    for side in (-1.0, 1.0):
        mast = (cx + side * arm, cy - 0.16 * arm)
        c.line([(cx + side * arm, cy), mast], JOINT, 3)
        c.ellipse(mast, 0.42 * arm, 0.07 * arm, ROTOR, JOINT)
    c.rectangle(cx - 0.28 * arm, cy - 0.12 * arm, cx + 0.28 * arm, cy + 0.16 * arm, CART)
    c.text(cx + arm + 0.45 * arm, cy, f"z = {z:.2f} m", TEXT, "lm")

    # the pwm as a gauge at the right edge
    bounds = f.task.input_bounds
    assert bounds is not None
    g_top, g_bot = top + 4, bottom - 8
    gx0, gx1 = c.width - 20, c.width - 10
    c.rectangle(gx0, g_top, gx1, g_bot, None, MUTED)
    if f.u is not None and bounds.high[0] > bounds.low[0]:
        frac = float(np.clip((f.u - bounds.low[0]) / (bounds.high[0] - bounds.low[0]), 0, 1))
        c.rectangle(gx0, g_bot - frac * (g_bot - g_top), gx1, g_bot, INPUT)


ALTITUDE_PID = PIDPreset(
    # the quadrotor altitude thesis, sect. 4.3.2: one PID on the altitude error, integrator clamped
    # at 0.5, the hover input as feed-forward, an 8-bit pwm output. Observation column 0 is
    # z_err = z - z_d, so the set-point of the error is 0. Genes are scaled to pwm per metre (and
    # per m s, m/s).
    PIDStructure(
        (PIDChannel(0, setpoint=0.0, windup=0.5),),
        bias=HOVER_PWM,
        u_min=0.0,
        u_max=PWM_MAX,
        quantum=1.0,
        scale=(50.0, 50.0, 50.0),
    ),
    # loopfit bench pid-tuning (seed 0, 2026-12-14)
    gains=((114.943415, -1.317802, 43.447511),),
)
"""The GA-tuned PID of ``quadrotor-altitude``. Behind the integrating input of the delta tasks
(:func:`~loopfit.tasks.integrating.with_integrating_input`) the same gains drive the step from
the held pwm to the PID's pwm, at most the largest increment per cycle."""


@register_task("quadrotor-altitude")
def quadrotor_altitude() -> Task:
    """Hold the hector quadrotor at z_d = 3 m from up to 2 m away (NoTG).

    Source: the quadrotor altitude thesis, sect. 4.3.1 and table 4.1. Training starts z in [1, 5] m
    (z_err in [-2, 2]), z_dot in [-2, 2] m/s; episodes of 500 cycles (5 s at 100 Hz); the episode
    ends (failure here) when abs(z_err) > 2 m. Test: the thesis's three evaluation cases z_err(0) in
    {-1, 0, +1} m at rest, 500 cycles. The rotors start at hover speed (the thesis's Gazebo reset
    starts them at rest with zero voltage and reports z_ddot = 0; at hover speed the reported
    z_ddot = 0 is the physical one). Cost: the thesis's R1 with K_z = 1e-2 as a cost
    (:class:`AltitudeCost`). gamma 0.99999 as the thesis's DDPG. Goal (for statistics; the cost does
    not use it): abs(z_err) <= 0.05 m. Actions: pwm 121 + {0, +-1, +-3, +-10, +-40} (the thesis's
    agent chooses any integer pwm in [0, 255]; ``input_bounds`` is that range for continuous
    controllers). The thesis's observation also holds the previous input u; add it with a history
    wrapper.
    """
    plant = Quadrotor()
    omega_hover, _ = plant.hover()
    actions = np.clip(HOVER_PWM + np.array(PWM_OFFSETS), 0.0, PWM_MAX)[:, None]
    tests = np.array([[z, 0.0, omega_hover, SET_POINT_M] for z in (-1.0, 0.0, 1.0)])
    return Task(
        name="quadrotor-altitude",
        description="quadrotor altitude thesis: hold z_d = 3 m, one pwm for all four motors (NoTG)",
        plant=plant,
        actions=actions,
        train_starts=_box(
            z_err=2.0, z_dot=2.0, omega=(omega_hover, omega_hover), z_d=(SET_POINT_M, SET_POINT_M)
        ),
        test_starts=_box(
            z_err=1.0, z_dot=0.0, omega=(omega_hover, omega_hover), z_d=(SET_POINT_M, SET_POINT_M)
        ),
        working=_box(z_err=2.0),
        goal=_box(z_err=0.05),
        terminate_at_goal=False,
        train_cycles=500,
        test_cycles=500,
        cost=AltitudeCost(1e-2),
        gamma=0.99999,
        n_test_starts=3,
        observe=AltitudeObservation(plant),
        hint_states=tests[1:2].copy(),
        input_bounds=Box((0.0,), (PWM_MAX,)),
        fixed_test_starts=tests,
        profile=TaskProfile(
            pid=ALTITUDE_PID,
            picture=draw_quadrotor,
            # the airframe's mass, the payload the thrust lifts (hover moves from pwm 121 to 149
            # at +30 %, to 89 at -30 %)
            main_parameter="mass_kg",
            # z_err over the working set (+-2 m), z_dot over the training starts (+-2 m/s),
            # z_ddot from -g (no thrust) to the 16 m/s^2 of full pwm
            observation_ranges=(4.0, 4.0, 26.0),
        ),
    )


@register_task("quadrotor-altitude-lookback")
def quadrotor_altitude_lookback() -> Task:
    """``quadrotor-altitude`` observing the thesis's full state (z_err, z_dot, z_ddot, u_{t-1}).

    The quadrotor altitude thesis (sect. 4.2) gives the controller the previous pwm input beside the
    altitude error, velocity and acceleration; :func:`loopfit.tasks.markov.with_history` keeps that
    input in the state (a fifth variable ``pwm_prev1``, 0 at the start) so the stored transitions
    stay Markov.
    """
    task = with_history(quadrotor_altitude(), lags=0, input_lags=1)
    return dataclasses.replace(
        task,
        name="quadrotor-altitude-lookback",
        description="quadrotor altitude observing (z_err, z_dot, z_ddot, previous pwm) (thesis)",
    )


def _with_reward(task: Task, reward: int, prev_pwm_index: int | None = None) -> Task:
    return dataclasses.replace(
        task,
        name=f"quadrotor-altitude-r{reward}",
        description=f"quadrotor altitude with the thesis's reward R{reward} as a cost",
        cost=AltitudeCost(reward=reward, prev_pwm_index=prev_pwm_index),
        profile=dataclasses.replace(task.profile, pid=None),  # gains recorded for R1's task
    )


@register_task("quadrotor-altitude-r2")
def quadrotor_altitude_r2() -> Task:
    """``quadrotor-altitude`` with the thesis's R2 (eq. 4.12): R1 minus a penalty on the pwm's
    distance from hover. Observation (z_err, z_dot, z_ddot), as the thesis's R2 agent."""
    return _with_reward(quadrotor_altitude(), 2)


@register_task("quadrotor-altitude-r3")
def quadrotor_altitude_r3() -> Task:
    """``quadrotor-altitude-lookback`` with the thesis's R3 (eq. 4.13): R2 minus a penalty on the
    change of the pwm; the previous pwm is the state's ``pwm_prev1`` (0 at the start, as in
    the thesis, whose reset could not set it)."""
    task = quadrotor_altitude_lookback()
    return _with_reward(task, 3, task.plant.state_index("pwm_prev1"))


@register_task("quadrotor-altitude-r4")
def quadrotor_altitude_r4() -> Task:
    """``quadrotor-altitude-lookback`` with the thesis's R4 (eq. 4.14): a reward for velocity
    towards the set-point (or below 0.02 m/s) minus the pwm-change penalty."""
    task = quadrotor_altitude_lookback()
    return _with_reward(task, 4, task.plant.state_index("pwm_prev1"))


PWM_INCREMENTS = (-10.0, -3.0, -1.0, 0.0, 1.0, 3.0, 10.0)
"""Actions of ``quadrotor-altitude-delta``: pwm changes per 10 ms cycle (the integrating output of
Riedmiller et al. 2009, case study II, applied to the quadrotor): +-1 trims the hover, +-10 (1,000
pwm/s) crosses the pwm range in a quarter of a second."""


@register_task("quadrotor-altitude-delta")
def quadrotor_altitude_delta() -> Task:
    """``quadrotor-altitude`` controlled through pwm increments (the integrating output).

    The controller chooses a change of the pwm each cycle (:data:`PWM_INCREMENTS`, or any
    change in [-10, 10] for continuous learners) and the pwm is held between cycles, clipped to
    0..255 (:func:`loopfit.tasks.integrating.with_integrating_input`); the held pwm joins the
    state and the observation as ``pwm_held`` (why: docs/design-notes.md).
    Training episodes start with the pwm in [111, 131]; the thesis's three test cases start at
    the hover pwm 121. Cost R1 of the base state (:class:`AltitudeCost`). Its policies (and
    those of the variants below) are judged on ``quadrotor-altitude`` holding the pwm they
    choose (:class:`loopfit.control.held_input.HeldInputController`).
    """

    increments = with_integrating_input(
        quadrotor_altitude(),
        PWM_INCREMENTS,
        start_input=(111.0, 131.0),
        name="quadrotor-altitude-delta",
    )
    return dataclasses.replace(increments, judged_on="quadrotor-altitude")


ALTITUDE_TOLERANCE_M = 0.3
"""``quadrotor-altitude-delta-tanh2``: the tanh^2 cost reaches 95 % of its scale 0.01 at this
altitude error, in m (the pilots behind it: docs/design-notes.md)."""
INCREMENT_PENALTY = 1e-3
"""Weight of the increment penalty INCREMENT_PENALTY (delta pwm / 10)^2 of
``quadrotor-altitude-delta-tanh2`` (the thesis's R3 penalises the input change the same way;
the pilots behind the value: docs/design-notes.md)."""


@register_task("quadrotor-altitude-delta-tanh2")
def quadrotor_altitude_delta_tanh2() -> Task:
    """``quadrotor-altitude-delta`` with a tanh^2 cost and an increment penalty.

    c = 0.01 tanh^2(abs(z_err) w) + INCREMENT_PENALTY (delta pwm / 10)^2, w set so that the
    first term reaches 95 % of 0.01 at abs(z_err) = :data:`ALTITUDE_TOLERANCE_M`
    (:class:`~loopfit.tasks.costs.Tanh2Cost`, the cost of Riedmiller, Neural RL for Control
    (lecture slides)): unlike R1's K_z (1 - exp(-abs(z_err))), which is nearly linear near the
    set-point, the tanh^2 cost rises steeply within the tolerance, and the penalty on the
    increment discourages a bang-bang pwm (docs/design-notes.md).
    """

    task = quadrotor_altitude_delta()
    n = task.plant.state_dim
    cost = SumCost(
        (
            Tanh2Cost(index=task.plant.state_index("z_err"), mu=ALTITUDE_TOLERANCE_M, scale=0.01),
            QuadraticCost(state_weights=(0.0,) * n, input_weights=(INCREMENT_PENALTY / 100.0,)),
        )
    )
    return dataclasses.replace(
        task,
        name="quadrotor-altitude-delta-tanh2",
        description="quadrotor altitude through pwm increments, tanh^2 cost, increment penalty",
        cost=cost,
    )


HOLDING_TOLERANCE_M = 0.05
"""``quadrotor-altitude-delta-precise``: the second, narrow tanh^2 term reaches 95 % of its scale
at this altitude error (the 0.05 m goal band of the test cases)."""
INCREMENT_L1_PENALTY = 1e-4
"""Cost per pwm of increment of ``quadrotor-altitude-delta-precise`` (an L1 penalty: the pwm's
total variation per cycle times this; the pilots behind the value: docs/design-notes.md)."""


@register_task("quadrotor-altitude-delta-precise")
def quadrotor_altitude_delta_precise() -> Task:
    """``quadrotor-altitude-delta`` with a two-scale tanh^2 altitude cost and an L1 increment
    penalty.

    c = 0.01 tanh^2(abs(z_err) w_1) + 0.01 tanh^2(abs(z_err) w_2) + INCREMENT_L1_PENALTY
    abs(delta pwm), with w_1, w_2 set so that the terms reach 95 % of 0.01 at
    :data:`ALTITUDE_TOLERANCE_M` (0.3 m) and :data:`HOLDING_TOLERANCE_M` (0.05 m). The broad
    term draws the quadrotor in from a metre away; the narrow one makes a centimetre of offset
    costly (docs/design-notes.md). The L1 penalty charges every unit of pwm movement alike
    (:class:`~loopfit.tasks.costs.AbsoluteInputCost`).
    """

    task = quadrotor_altitude_delta()
    z_err = task.plant.state_index("z_err")
    cost = SumCost(
        (
            Tanh2Cost(index=z_err, mu=ALTITUDE_TOLERANCE_M, scale=0.01),
            Tanh2Cost(index=z_err, mu=HOLDING_TOLERANCE_M, scale=0.01),
            AbsoluteInputCost((INCREMENT_L1_PENALTY,)),
        )
    )
    return dataclasses.replace(
        task,
        name="quadrotor-altitude-delta-precise",
        description=(
            "quadrotor altitude through pwm increments, tanh^2 costs at 0.3 and 0.05 m, "
            "L1 increment penalty"
        ),
        cost=cost,
    )
