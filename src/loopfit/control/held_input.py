"""A controller of input increments run on the task without the integrating input.

A policy learned on :func:`loopfit.tasks.integrating.with_integrating_input` of a task chooses
increments and observes the held input beside the task's own observation. On the task itself
(its test set, its robustness variants, a comparison with designed controllers) the controller
holds that input: u_t = clip(u_{t-1} + delta_t, low, high), exactly what the integrating plant
does, so the policy meets the same states it meets there.
"""

from __future__ import annotations

import numpy as np

from loopfit.control.base import Controller
from loopfit.tasks.base import Task
from loopfit.tasks.integrating import IntegratingPlant


class HeldInputController(Controller):
    """Drives a task's input with ``increments``, a controller of (observation, held input).

    Every episode starts with the input at ``start`` (m,); each cycle the increments controller
    sees the observation with the held input appended, and the input becomes
    clip(u + delta, ``low``, ``high``).
    """

    def __init__(
        self, increments: Controller, low: np.ndarray, high: np.ndarray, start: np.ndarray
    ) -> None:
        self.increments = increments
        self.low = np.asarray(low, dtype=np.float64).reshape(-1)
        self.high = np.asarray(high, dtype=np.float64).reshape(-1)
        self.start = np.asarray(start, dtype=np.float64).reshape(-1)
        if not (len(self.low) == len(self.high) == len(self.start)):
            raise ValueError(
                f"need one low, high and start value per input, got {self.low.tolist()}, "
                f"{self.high.tolist()}, {self.start.tolist()}"
            )
        self.held = np.tile(self.start, (0, 1))

    def reset(self, n_episodes: int) -> None:
        self.held = np.tile(self.start, (n_episodes, 1))
        self.increments.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.held = self.held[np.asarray(keep, bool)]
        self.increments.select(keep)

    def act(self, observations: np.ndarray) -> np.ndarray:
        if len(observations) != len(self.held):
            raise ValueError(
                f"the controller holds the input of {len(self.held)} episodes, got "
                f"{len(observations)} observations (reset it first)"
            )
        delta = np.asarray(
            self.increments.act(np.concatenate([observations, self.held], axis=1)), np.float64
        ).reshape(self.held.shape)
        self.held = np.clip(self.held + delta, self.low, self.high)
        return self.held.copy()


def on_task(controller: Controller, learned_on: Task, task: Task) -> Controller:
    """``controller``, learned on ``learned_on``, as a controller of ``task``: wrapped in a
    :class:`HeldInputController` where ``learned_on`` is ``task``'s integrating-input form
    (its plant an :class:`~loopfit.tasks.integrating.IntegratingPlant` and ``task``'s not),
    else itself."""
    plant = learned_on.plant
    if not isinstance(plant, IntegratingPlant) or isinstance(task.plant, IntegratingPlant):
        return controller
    if (
        type(plant.base) is not type(task.plant)
        or plant.base.state_dim != task.plant.state_dim
        or plant.base.input_dim != task.plant.input_dim
    ):
        raise ValueError(
            f"a controller learned on {learned_on.name!r} (increments of {plant.base.name}) "
            f"cannot run on {task.name!r} ({task.plant.name})"
        )
    start = learned_on.test_start_states(1)[0, plant.base.state_dim :]
    return HeldInputController(controller, plant.low, plant.high, start)
