"""The GA-tuned PID a task's profile records, and PIDs stored as JSON.

A task family records the structure of its PID and the gains ``loopfit bench pid-tuning``
found for it (:class:`loopfit.tasks.profile.PIDPreset`, in ``Task.profile.pid``; the command,
seed and fitness are in docs/benchmarks.md and bench/results/pid-tuning.json).
:func:`pid_setup` and :func:`pid_preset` build the setup and the controller from it;
``save_pid`` / ``load_pid`` store and read a tuned PID as JSON.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.control.base import Controller
from loopfit.control.pid import PIDChannel, PIDSetup
from loopfit.tasks.base import Task
from loopfit.tasks.profile import PIDPreset
from loopfit.tasks.quadrotor import HOVER_PWM

__all__ = ["HOVER_PWM", "load_pid", "pid_preset", "pid_setup", "save_pid"]


def _recorded(task: Task) -> PIDPreset:
    if task.profile.pid is None:
        raise ValueError(
            f"no tuned PID recorded for task {task.name!r} (its profile's pid is None)"
        )
    return task.profile.pid


def pid_setup(task: Task) -> PIDSetup:
    """The structure of the PID recorded for ``task`` (channels, bias, limits, gene scales)."""
    return PIDSetup.of(_recorded(task).structure)


def pid_preset(task: Task) -> Controller:
    """The GA-tuned PID recorded for ``task``."""
    return pid_setup(task).controller(np.array(_recorded(task).gains), task.plant.dt_s)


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
