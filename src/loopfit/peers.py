"""Peer libraries inside loopfit's loop: a Stable-Baselines3 model as a controller, and the
episode counter a peer's training needs to stop at the same budget in episodes.

Imported only when a benchmark asks for a peer (the optional ``peers`` extra, ``pip install
-e .[peers]``); nothing here is needed to use loopfit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from loopfit.control.base import Controller, DiscreteController


def require_sb3() -> Any:
    """The ``stable_baselines3`` module, or a clear error naming the extra to install."""
    try:
        import stable_baselines3
    except ImportError as error:
        raise RuntimeError(
            f"this peer needs the peers extra (pip install -e .[peers]): {error}"
        ) from None
    return stable_baselines3


class SB3Controller(Controller):
    """A Stable-Baselines3 model's deterministic policy as a loopfit controller (inputs)."""

    def __init__(self, model: Any) -> None:
        self.model = model

    def act(self, observations: np.ndarray) -> np.ndarray:
        actions, _ = self.model.predict(observations.astype(np.float32), deterministic=True)
        return np.asarray(actions, dtype=np.float64).reshape(len(observations), -1)


class SB3DiscreteController(DiscreteController):
    """A Stable-Baselines3 model over a task's discrete actions (DQN on ``Discrete(K)``)."""

    def __init__(self, model: Any, actions: np.ndarray) -> None:
        super().__init__(actions)
        self.model = model

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        index, _ = self.model.predict(observations.astype(np.float32), deterministic=True)
        return np.asarray(index, dtype=np.int64).reshape(len(observations))
