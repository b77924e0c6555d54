"""Peer libraries inside loopfit's loop: a Stable-Baselines3 model as a controller, and the
episode counter a peer's training needs to stop at the same budget in episodes.

Imported only when a benchmark asks for a peer (the optional ``peers`` extra, ``pip install
-e .[peers]``); nothing here is needed to use loopfit.
"""

from __future__ import annotations

from collections.abc import Callable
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


SB3_CONTINUOUS = ("ddpg", "td3", "sac")
"""Stable-Baselines3's continuous-action learners a benchmark can set beside loopfit's."""


def sb3_continuous(name: str) -> Any:
    """The Stable-Baselines3 class of ``name`` (``ddpg``, ``td3`` or ``sac``)."""
    if name not in SB3_CONTINUOUS:
        raise ValueError(f"unknown SB3 learner {name!r}; valid: {', '.join(SB3_CONTINUOUS)}")
    sb3 = require_sb3()
    return getattr(sb3, name.upper())


def episode_budget(
    episodes: int, on_episode: Callable[[int, int, dict], bool | None] | None = None
) -> Any:
    """An SB3 callback that stops training after ``episodes`` episodes (a budget in episodes,
    as loopfit's learners have, rather than SB3's budget in steps).

    ``on_episode(episode, length, info)`` runs at the end of every episode (1-based count, its
    length in steps, the environment's last info); returning ``False`` stops training early.
    One environment only (``n_envs`` 1, as loopfit's loop runs one training episode at a time).
    Give ``learn`` a ``total_timesteps`` of at least ``episodes`` x the episode limit.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    require_sb3()
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeBudget(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.episode, self.length, self.steps = 0, 0, 0

        def _on_step(self) -> bool:
            self.length += 1
            self.steps += 1
            if not self.locals["dones"][0]:
                return True
            self.episode += 1
            info = self.locals["infos"][0]
            keep_going = on_episode(self.episode, self.length, info) if on_episode else None
            self.length = 0
            return self.episode < episodes and keep_going is not False

    return EpisodeBudget()
