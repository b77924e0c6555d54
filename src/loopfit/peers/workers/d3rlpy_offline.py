"""d3rlpy's NFQ or DQN fitted offline on a loopfit dataset, then serving its greedy actions.

Settings (JSON): ``algorithm`` ("nfq" or "dqn"), ``n_steps`` (gradient steps), ``seed``,
optionally ``batch_size`` (d3rlpy default 32), ``learning_rate`` (default 6.25e-5),
``target_update_interval`` (DQN; d3rlpy's default 8000) and ``scale_observations`` (default
true: d3rlpy's StandardObservationScaler, fitted on the dataset). gamma comes with the data.

Episodes go to d3rlpy's MDPDataset row by row; an episode cut by the time limit gets its last
next state appended as a final observation marked ``timeouts`` (d3rlpy builds a transition
from each observation to the next, so without it that episode's last transition would be
lost); an absorbing episode ends with ``terminals`` on its last row.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from _protocol import run


def mdp_arrays(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    obs, act, rew, term, tout = [], [], [], [], []
    ends = np.flatnonzero(data["last"])
    begin = 0
    for end in ends:
        rows = slice(begin, end + 1)
        obs.append(data["state"][rows])
        act.append(data["action"][rows])
        rew.append(data["reward"][rows])
        n = end + 1 - begin
        terminal = np.zeros(n)
        timeout = np.zeros(n)
        if data["absorbing"][end]:
            terminal[-1] = 1.0
        else:
            obs.append(data["next_state"][end : end + 1])
            act.append(np.zeros(1, np.int64))
            rew.append(np.zeros(1))
            terminal = np.r_[terminal, 0.0]
            timeout = np.r_[timeout, 1.0]
        term.append(terminal)
        tout.append(timeout)
        begin = end + 1
    return {
        "observations": np.concatenate(obs).astype(np.float32),
        "actions": np.concatenate(act).astype(np.int64),
        "rewards": np.concatenate(rew).astype(np.float32),
        "terminals": np.concatenate(term).astype(np.float32),
        "timeouts": np.concatenate(tout).astype(np.float32),
    }


def fit(data: dict[str, np.ndarray], settings: dict[str, Any]) -> Callable:
    import d3rlpy
    import torch

    torch.set_num_threads(1)
    d3rlpy.seed(int(settings.get("seed", 0)))
    dataset = d3rlpy.dataset.MDPDataset(
        **mdp_arrays(data),
        action_space=d3rlpy.constants.ActionSpace.DISCRETE,
        action_size=int(data["n_actions"]),
    )
    common = {
        "gamma": float(data["gamma"]),
        "batch_size": int(settings.get("batch_size", 32)),
        "learning_rate": float(settings.get("learning_rate", 6.25e-5)),
    }
    if settings.get("scale_observations", True):
        common["observation_scaler"] = d3rlpy.preprocessing.StandardObservationScaler()
    algorithm = settings["algorithm"]
    if algorithm == "nfq":
        config = d3rlpy.algos.NFQConfig(**common)
    elif algorithm == "dqn":
        config = d3rlpy.algos.DQNConfig(
            **common, target_update_interval=int(settings.get("target_update_interval", 8000))
        )
    else:
        raise SystemExit(f"algorithm must be 'nfq' or 'dqn', got {algorithm!r}")
    algo = config.create(device=False)
    n_steps = int(settings["n_steps"])
    algo.fit(
        dataset,
        n_steps=n_steps,
        n_steps_per_epoch=n_steps,
        show_progress=False,
        save_interval=n_steps + 1,
        logger_adapter=d3rlpy.logging.NoopAdapterFactory(),
    )
    return lambda obs: algo.predict(obs.astype(np.float32))


if __name__ == "__main__":
    run(fit, ("d3rlpy", "torch", "numpy"))
