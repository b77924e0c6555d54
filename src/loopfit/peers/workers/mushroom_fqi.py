"""MushroomRL's FQI with extra trees (Ernst et al. 2005) on a loopfit dataset, then serving.

Settings (JSON): ``n_iterations`` (default 20), ``n_estimators`` (50), ``min_samples_split``
(5), ``min_samples_leaf`` (2) - the settings of MushroomRL's own car-on-hill FQI example - and
``seed``. gamma and the number of actions come with the data; one extra-trees ensemble per
action (MushroomRL's action regressor).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from _protocol import run


def fit(data: dict[str, np.ndarray], settings: dict[str, Any]) -> Callable:
    from mushroom_rl.algorithms.value import FQI
    from mushroom_rl.core import MDPInfo
    from mushroom_rl.policy import EpsGreedy
    from mushroom_rl.utils.parameters import Parameter
    from mushroom_rl.utils.spaces import Box, Discrete
    from sklearn.ensemble import ExtraTreesRegressor

    state, next_state = data["state"], data["next_state"]
    n_actions = int(data["n_actions"])
    both = np.concatenate([state, next_state])
    mdp_info = MDPInfo(
        Box(both.min(axis=0), both.max(axis=0)),
        Discrete(n_actions),
        float(data["gamma"]),
        int(np.bincount(data["episode"] - data["episode"].min()).max()),
    )
    approximator_params = {
        "input_shape": (state.shape[1],),
        "n_actions": n_actions,
        "n_estimators": int(settings.get("n_estimators", 50)),
        "min_samples_split": int(settings.get("min_samples_split", 5)),
        "min_samples_leaf": int(settings.get("min_samples_leaf", 2)),
        "random_state": int(settings.get("seed", 0)),
        "n_jobs": 1,
    }
    agent = FQI(
        mdp_info,
        EpsGreedy(epsilon=Parameter(0.0)),
        ExtraTreesRegressor,
        n_iterations=int(settings.get("n_iterations", 20)),
        approximator_params=approximator_params,
        quiet=True,
    )
    action = data["action"]
    dataset = [
        (
            state[i],
            action[i : i + 1],
            float(data["reward"][i]),
            next_state[i],
            bool(data["absorbing"][i]),
            bool(data["last"][i]),
        )
        for i in range(len(state))
    ]
    agent.fit(dataset)
    return lambda obs: np.argmax(agent.approximator.predict(obs), axis=1)


if __name__ == "__main__":
    run(fit, ("mushroom-rl", "scikit-learn", "numpy"))
