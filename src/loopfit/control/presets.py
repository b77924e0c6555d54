"""PID structures per task and the gains the genetic algorithm found for them.

``PID_SETUPS`` says how a task's PID is wired (which observed variables, set-points, bias,
limits, quantisation, gene scales); ``PID_GAINS`` holds the gains that
``loopfit bench pid-tuning`` found with seed 001's GA (the command, seed and fitness are in
docs/benchmarks.md and bench/results/pid-tuning.json). ``save_pid`` / ``load_pid`` store and
read a tuned PID as JSON.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.control.base import Controller
from loopfit.control.pid import PIDChannel, PIDSetup
from loopfit.tasks.base import Task
from loopfit.tasks.quadrotor import PWM_INCREMENTS

HOVER_PWM = 121.0  # seed 001: the quadrotor hovers near pwm 121 (v_g, the feed-forward)

PID_SETUPS: dict[str, PIDSetup] = {
    # seed 001 sect. 4.3.2: one PID on the altitude error, integrator clamped at 0.5, the hover
    # input as feed-forward, an 8-bit pwm output. Observation column 0 is z_err = z - z_d, so
    # the set-point of the error is 0. Genes are scaled to pwm per metre (and per m s, m/s).
    "quadrotor-altitude": PIDSetup(
        (PIDChannel(0, setpoint=0.0, windup=0.5),),
        bias=HOVER_PWM,
        u_min=0.0,
        u_max=255.0,
        quantum=1.0,
        scale=(50.0, 50.0, 50.0),
    ),
    # PID-style state feedback for the cart-pole regulator: one PID on the cart position and
    # one on the pole angle, summed (derivatives on the measurement). Both gains are negative
    # in this plant's convention (a positive force decreases theta_ddot), hence the scales.
    "cartpole-regulator": PIDSetup(
        (PIDChannel(0, setpoint=0.0, windup=1.0), PIDChannel(2, setpoint=0.0, windup=1.0)),
        u_min=-10.0,
        u_max=10.0,
        scale=(-1.0, -0.1, -2.0, -30.0, -1.0, -8.0),
    ),
    # A PI on the DC motor's speed error (seed 002 case study II compares against one): the
    # observation is (I, U, E, w) with E = w_d - w, so the PI acts on column 2 (set-point 0:
    # its error is -E, hence negative gains) and produces the voltage U, which the task's
    # integrating input turns into the step U_cmd - U (column 1), clipped to the action
    # set's +-0.3 V per cycle. No derivative term (kd scale 0); U saturates at +-24 V.
    "dcmotor-speed": PIDSetup(
        (PIDChannel(2, setpoint=0.0, windup=1.0),),
        u_min=-24.0,
        u_max=24.0,
        scale=(-30.0, -300.0, 0.0),
        increment_of=1,
        max_step=0.3,
    ),
}

PID_GAINS: dict[str, list[list[float]]] = {
    # loopfit bench pid-tuning (seed 0, 2026-12-14); (kp, ki, kd) per channel
    "quadrotor-altitude": [[114.943415, -1.317802, 43.447511]],
    "cartpole-regulator": [[-2.260515, -0.052269, -2.196111], [-31.910302, -0.204294, -3.077026]],
    # loopfit bench pid-tuning --tasks dcmotor-speed (seed 0, 2026-12-14): a PI, kd fixed at 0
    "dcmotor-speed": [[-22.467176, -10.569567, 0.0]],
}
# The quadrotor's PID behind the integrating input (``quadrotor-altitude-delta`` and its two
# cost variants, whose observation column 3 is the held pwm): the same gains, the output is the
# step from the held pwm to the PID's pwm, at most the largest increment per cycle. As a prior
# controller (``--prior pid``) of a discrete learner its steps go to the nearest increment.
for _delta_task in (
    "quadrotor-altitude-delta",
    "quadrotor-altitude-delta-tanh2",
    "quadrotor-altitude-delta-precise",
):
    PID_SETUPS[_delta_task] = dataclasses.replace(
        PID_SETUPS["quadrotor-altitude"],
        increment_of=3,
        max_step=max(abs(step) for step in PWM_INCREMENTS),
    )
    PID_GAINS[_delta_task] = PID_GAINS["quadrotor-altitude"]


def pid_preset(task: Task) -> Controller:
    """The GA-tuned PID recorded for ``task``."""
    if task.name not in PID_GAINS:
        known = ", ".join(sorted(PID_GAINS)) or "none yet"
        raise ValueError(f"no tuned PID recorded for task {task.name!r}; recorded: {known}")
    return PID_SETUPS[task.name].controller(np.array(PID_GAINS[task.name]), task.plant.dt_s)


def save_pid(path: str | Path, setup: PIDSetup, gains: np.ndarray, **provenance: Any) -> Path:
    """Write a PID (structure and gains (C, 3)) and where it came from as JSON."""
    path = Path(path)
    data = {**setup.as_dict(), "gains": np.asarray(gains).tolist(), "provenance": provenance}
    path.write_text(json.dumps(data, indent=2, default=float))
    return path


def load_pid(path: str | Path, dt_s: float) -> Controller:
    """Rebuild a PID saved by :func:`save_pid` for control period ``dt_s``."""
    try:
        data = json.loads(Path(path).read_text())
        channels = tuple(PIDChannel(**c) for c in data["channels"])
        setup = PIDSetup(
            channels, data["bias"], data["u_min"], data["u_max"], data["quantum"],
            increment_of=data.get("increment_of"), max_step=data.get("max_step", np.inf),
        )  # fmt: skip
        return setup.controller(np.array(data["gains"]), dt_s)
    except (OSError, KeyError, TypeError, json.JSONDecodeError) as error:
        raise ValueError(f"cannot read a PID from {path}: {error}") from error
