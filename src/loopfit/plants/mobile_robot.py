"""Mobile robot positioning: a wheeled robot on a line whose speed follows a commanded speed.

Description
    The positioning example of Riedmiller, Neural RL for Control (lecture slides) ("driving the
    robot to a certain position", reach and keep a position fast without overshoot). The slides give
    no model. A wheeled robot with an inner wheel-speed controller is commonly modelled, for a
    controller that commands speeds, as a first-order lag from commanded to actual speed (the
    velocity interface of the soccer robots of Riedmiller et al. 2009 and of most mobile-robot
    drivers); the robot drives along one axis.

State (SI units)
    ``p`` position [m]; ``v`` speed [m/s]; ``e`` = p_d - p, position error [m] for the target
    p_d. The target is constant (p_d = p + e, so e_dot = -v); carrying the error instead of p_d
    keeps the state Markov and lets a goal box be drawn on e. A new target is a jump of e.

Input
    ``v_cmd`` commanded speed [m/s].

Dynamics
    p_dot = v
    v_dot = (v_cmd - v) / T
    e_dot = -v
    Closed form under a held v_cmd: v(t) = v_cmd + (v0 - v_cmd) exp(-t / T),
    p(t) = p0 + v_cmd t + (v0 - v_cmd) T (1 - exp(-t / T)).

Parameters
    Speed time constant T = 0.2 s (our choice: a small indoor robot's speed loop; the slides are
    silent). dt = 0.033 s (the 33 ms control cycle of the soccer robots in the slides' dribbling
    example and Riedmiller et al. 2009). RK4 with 4 substeps (within 1e-7 m of the closed form over
    2 s).

Tasks/Costs
    ``mobile-robot-positioning`` (loopfit.tasks.mobile_robot): reach p_d within 2 cm at rest
    and stay there (NoTG), minimum-time cost.

Start
    See the task.

End
    Failure when the robot leaves the field (abs(p) > 5 m); see the task.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class MobileRobotParams:
    """Speed time constant of the robot's first-order speed response (seconds)."""

    speed_time_constant_s: float = 0.2

    def __post_init__(self) -> None:
        value = self.speed_time_constant_s
        if not (np.isfinite(value) and value > 0):
            raise ValueError(
                f"MobileRobotParams.speed_time_constant_s must be a positive number of seconds, "
                f"got {value!r}"
            )


class MobileRobot(Plant):
    """Mobile robot plant; see the module docstring for equations, units and sources."""

    name = "mobile_robot"
    state_variables = (
        Variable("p", "m", "position along the line"),
        Variable("v", "m/s", "speed"),
        Variable("e", "m", "position error p_d - p"),
    )
    input_variables = (Variable("v_cmd", "m/s", "commanded speed"),)

    def __init__(
        self,
        params: MobileRobotParams | None = None,
        dt_s: float = 0.033,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or MobileRobotParams(), dt_s, integrator or Integrator("rk4", 4))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: MobileRobotParams) -> np.ndarray:
        v = x[:, 1]
        v_acc = (u[:, 0] - v) / params.speed_time_constant_s
        return np.stack([v, v_acc, -v], axis=1)
