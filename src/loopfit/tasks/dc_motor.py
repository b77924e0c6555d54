"""DC motor speed tasks: the set-point regulation of Riedmiller et al. 2009 (case study II), with
steps of the set-point."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from loopfit.plants.dc_motor import DCMotor
from loopfit.tasks.base import Task
from loopfit.tasks.costs import MinimumTimeCost, SumCost, Tanh2Cost
from loopfit.tasks.noise import GaussianNoise
from loopfit.tasks.profile import PIDChannel, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

_NAMES = ("I", "U", "E", "w", "T_L")
DELTA_U_V = (-0.3, -0.1, -0.01, 0.0, 0.01, 0.1, 0.3)
"""The action set of the integrating output, in V (Riedmiller et al. 2009, sect. 5.3)."""
SPEED_RANGE_RAD_S = 1.0
"""Set-points w_d in [-1, 1] rad/s (a choice: about 80% of the no-load speed at 12 V)."""
LOAD_RANGE_N_M = 0.02
"""Load torques T_L in [-0.02, 0.02] N m (a choice: shifts w_ss by up to 0.2 rad/s)."""
TOLERANCE_RAD_S = 0.02
"""Goal abs(E) <= delta with delta = 0.02 rad/s (Riedmiller et al. 2009, eq. 9, leave delta
open)."""
NOISE_STD = (0.05, 0.0, 0.005, 0.005)
"""Measurement noise on (I [A], U [V], E [rad/s], w [rad/s]); U is the controller's own."""
SET_POINT_PERIOD = 100
"""Tracking task: a new set-point every 100 cycles (3.3 s)."""

PROFILE = TaskProfile(
    map_variables=("E", "w"),
    # the rotor and load inertia J: the mass of the rotating system (the motor constant is
    # fixed by the motor; the inertia changes with what it drives)
    main_parameter="inertia_kg_m2",
    # the operating range of (I, U, E, w): speeds and set-points in +-1 rad/s (so E = w_d - w
    # spans +-2 rad/s) and the +-12 A that hold 1 rad/s against the largest load; U is the
    # controller's own held voltage, not a measurement (range 0: no sensor noise)
    observation_ranges=(24.0, 0.0, 4 * SPEED_RANGE_RAD_S, 2 * SPEED_RANGE_RAD_S),
)
"""Value map of the DC motor tasks (the speed error over the speed), main parameter and
observation ranges."""

SPEED_PI = PIDPreset(
    # A PI on the speed error (Riedmiller et al. 2009 compare against one): the observation is
    # (I, U, E, w) with E = w_d - w, so the PI acts on column 2 (set-point 0: its error is -E,
    # hence negative gains) and produces the voltage U, which the task's integrating input turns
    # into the step U_cmd - U (column 1), clipped to the action set's +-0.3 V per cycle. No
    # derivative term (kd scale 0); U saturates at +-24 V.
    PIDStructure(
        (PIDChannel(2, setpoint=0.0, windup=1.0),),
        u_min=-24.0,
        u_max=24.0,
        scale=(-30.0, -300.0, 0.0),
        increment_of=1,
        max_step=0.3,
    ),
    # loopfit bench pid-tuning --tasks dcmotor-speed (seed 0, 2026-12-14): a PI, kd fixed at 0
    gains=((-22.467176, -10.569567, 0.0),),
)
"""The GA-tuned PI of ``dcmotor-speed``."""


def _box(**bounds: tuple[float, float] | float) -> Box:
    return Box.from_bounds(_NAMES, bounds)


def _observe(x: np.ndarray) -> np.ndarray:
    """The controller input (I, U, E, w) of Riedmiller et al. 2009: the state without the load."""
    return x[:, :4]


@dataclass(frozen=True)
class SetPointSteps:
    """Exogenous set-point steps: every ``period`` cycles draw w_d ~ U[low, high] per episode.

    The plant keeps E = w_d - w, so a new set-point changes E by the step and leaves the
    motor alone. Cycle 0 keeps the start's set-point; the Generator is used only at a step.
    """

    period: int = SET_POINT_PERIOD
    low: float = -SPEED_RANGE_RAD_S
    high: float = SPEED_RANGE_RAD_S

    def __post_init__(self) -> None:
        if not isinstance(self.period, int) or self.period < 1:
            raise ValueError(f"SetPointSteps.period must be an integer >= 1, got {self.period!r}")
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low <= self.high):
            raise ValueError(
                f"SetPointSteps needs finite low <= high, got [{self.low}, {self.high}]"
            )

    def __call__(self, x: np.ndarray, t: int, rng: np.random.Generator) -> np.ndarray:
        if t == 0 or t % self.period:
            return x
        out = np.array(x, dtype=np.float64, copy=True)
        out[:, 2] = rng.uniform(self.low, self.high, size=len(out)) - out[:, 3]
        return out


def _hint_states(motor: DCMotor) -> np.ndarray:
    """Equilibria on the set-point (E = 0) over the speed and load ranges, as the maglev's.

    21 speeds in [-1, 1] rad/s x loads (-0.02, 0, 0.02) N m, each with the current and
    voltage that hold it (:meth:`DCMotorParams.equilibrium`): goal states with known zero path
    cost under the NoTG set-point task, spread over where the goal set lies. A single hint at
    the origin leaves the goal set away from w = 0 without an anchor.
    """
    speed, load = np.meshgrid(
        np.linspace(-SPEED_RANGE_RAD_S, SPEED_RANGE_RAD_S, 21),
        (-LOAD_RANGE_N_M, 0.0, LOAD_RANGE_N_M),
    )
    speed, load = speed.ravel(), load.ravel()
    current, voltage = motor.params.equilibrium(speed, load)
    return np.stack([current, voltage, np.zeros_like(speed), speed, load], axis=1)


def _task(name: str, description: str, **overrides: object) -> Task:
    speed, load = SPEED_RANGE_RAD_S, LOAD_RANGE_N_M
    motor = DCMotor()
    settings: dict[str, object] = dict(
        name=name,
        description=description,
        plant=motor,
        actions=np.array(DELTA_U_V)[:, None],
        train_starts=_box(I=0.0, U=12.0, E=speed, w=0.0, T_L=load),
        test_starts=_box(I=0.0, U=0.0, E=speed, w=0.0, T_L=load),
        working=_box(),
        goal=_box(E=TOLERANCE_RAD_S),
        terminate_at_goal=False,
        train_cycles=150,
        test_cycles=300,
        cost=MinimumTimeCost(0.01),
        gamma=1.0,
        observe=_observe,
        hint_states=_hint_states(motor),
        observation_noise=GaussianNoise(NOISE_STD),
        profile=PROFILE,
    )
    settings.update(overrides)
    return Task(**settings)  # type: ignore[arg-type]


@register_task("dcmotor-speed")
def dcmotor_speed() -> Task:
    """Reach and hold a speed set-point under a constant load (NoTG).

    Source: Riedmiller et al. 2009, sect. 5. Cost: eq. (9), c = 0 if abs(w_d - w) < delta else
    0.01, delta = 0.02 rad/s; gamma 1 (the paper's default); no terminal states (sect. 5.2), so
    the working set is unbounded and the voltage saturates at +-24 V instead of failing.
    Episodes: 150 cycles (5 s, the paper's data-collection episodes), test 300 cycles. Set-point
    w_d in [-1, 1] rad/s and load T_L in [-0.02, 0.02] N m drawn per episode. Test starts: the
    motor at rest with U = 0. Training starts: also at rest, but with the integrated voltage
    anywhere in [-12, 12] V, so that random exploration (a random walk of U) covers the whole
    speed range. Measurement noise N(0, std^2) with std (0.05 A, 0 V, 0.005 rad/s, 0.005 rad/s)
    on the observation (I, U, E, w), independent per column; the load is not observed (the
    paper's controller has to cope with unknown loads).
    """
    return _task(
        "dcmotor-speed",
        "Riedmiller et al. 2009: a DC motor's speed to a set-point under an unknown load (NoTG)",
        profile=replace(PROFILE, pid=SPEED_PI),
    )


@register_task("dcmotor-speed-tracking")
def dcmotor_speed_tracking() -> Task:
    """Follow a set-point that steps every 100 cycles (Riedmiller et al. 2009, fig. 11)."""
    return _task(
        "dcmotor-speed-tracking",
        "Riedmiller et al. 2009 fig. 11: a DC motor speed set-point stepping every 3.3 s (NoTG)",
        exogenous=SetPointSteps(),
        # the speed task's PI: it acts on the observed error E = w_d - w, so it follows every
        # new set-point as it comes. On the test set it never fails, but after the last step
        # 386 of 1000 episodes are still outside abs(E) <= 0.02 rad/s at the end (the slow
        # integral after a voltage slew at 0.3 V per cycle); retuning the PI with the GA's
        # squared-error fitness on this task settles fewer (109 of 1000), and no (kp, ki) of a
        # grid did better than about 70 %
        profile=replace(PROFILE, pid=SPEED_PI),
    )


SMOOTH_COST = SumCost((MinimumTimeCost(0.01), Tanh2Cost(index=2, mu=TOLERANCE_RAD_S, scale=0.01)))
"""The cost of the ``-tanh2`` variants: the minimum-time cost plus the tanh^2 term of
Riedmiller, Neural RL for Control (lecture slides) on the speed error E, reaching 95 % of 0.01
at the tolerance: inside the goal, where the minimum-time cost is flat, it still pulls E to 0."""


def _smooth(task: Task) -> Task:
    return replace(
        task,
        name=f"{task.name}-tanh2",
        description=f"{task.description}, minimum-time + tanh^2 cost on E",
        cost=SMOOTH_COST,
        judged_on=task.name,
    )


@register_task("dcmotor-speed-tanh2")
def dcmotor_speed_tanh2() -> Task:
    """``dcmotor-speed`` with :data:`SMOOTH_COST`, judged on ``dcmotor-speed`` (the same plant,
    starts, goal and test set)."""
    return _smooth(dcmotor_speed())


@register_task("dcmotor-speed-tracking-tanh2")
def dcmotor_speed_tracking_tanh2() -> Task:
    """``dcmotor-speed-tracking`` with :data:`SMOOTH_COST`, judged on ``dcmotor-speed-tracking``."""
    return _smooth(dcmotor_speed_tracking())
