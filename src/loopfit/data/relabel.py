"""Recompute what a task says about stored transitions: cost, failure, goal, termination.

A transition (s, a, s') is a fact about the plant; its cost and its flags are the task's view of it
(Riedmiller et al. 2009, footnote 1). :func:`relabel` applies another task's view (another goal,
cost, failure set, TG or NoTG) to the same data, so one dataset serves several tasks, or the same
task with a new cost. The plant state layout must be the same.

An episode's last transition that was terminal under the old task but is not under the new one
becomes *truncated* (the data ends there: bootstrap through it); transitions recorded after a
state that the new task calls terminal stay in the data, they are valid experience of the
plant.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from loopfit.data.transitions import Transitions
from loopfit.tasks.base import Task


def relabel(transitions: Transitions, task: Task) -> Transitions:
    """``transitions`` with cost, failure, goal, terminal and truncated recomputed by ``task``."""
    if transitions.state_dim != task.plant.state_dim:
        raise ValueError(
            f"transitions have {transitions.state_dim} state columns, task {task.name!r} has "
            f"{task.plant.state_dim} ({', '.join(task.plant.state_names)})"
        )
    outcome = task.outcome(transitions.state, transitions.action, transitions.next_state)
    last = _episode_ends(transitions)
    truncated = ~outcome.terminal & (transitions.truncated | (last & transitions.terminal))
    return dataclasses.replace(
        transitions,
        cost=np.asarray(outcome.cost, dtype=np.float64),
        failure=outcome.failure,
        goal=outcome.goal,
        terminal=outcome.terminal,
        truncated=truncated,
    )


def _episode_ends(t: Transitions) -> np.ndarray:
    """Mask of each episode's last recorded transition (by time index within the episode)."""
    last = np.zeros(len(t), bool)
    if len(t) == 0:
        return last
    order = np.lexsort((t.time, t.episode))
    ep = t.episode[order]
    is_last = np.append(ep[1:] != ep[:-1], True)
    last[order[is_last]] = True
    return last


def hindsight_set_points(
    transitions: Transitions,
    task: Task,
    error: str,
    output: str,
    *,
    strategy: str = "final",
    copies: int = 1,
    rng: np.random.Generator | None = None,
) -> Transitions:
    """The data plus ``copies`` relabelled copies of every episode with hindsight set-points.

    For a set-point task whose state holds the control error ``error`` = r - y of an output
    ``output`` (the DC motor's E = w_d - w, the maglev's e = d_d - d), an episode that missed
    its set-point r is still a perfect demonstration of reaching the set-point it *did* reach
    (hindsight experience replay, Andrychowicz et al. 2017, applied to the set-point). Each
    copy replaces r by a new set-point r' and rewrites the error of every state and successor,
    e' = r' - y, then relabels cost and flags with ``task``. Strategies for r': ``"final"`` the
    output of the episode's last state, ``"random"`` the output of a uniformly drawn visited
    state of the episode (HER's "episode" strategy). Copies get new episode ids after the
    existing ones.

    Valid where the set-point is constant within an episode and the plant's dynamics do not
    depend on the error variable (it is bookkeeping: de/dt = -dy/dt); exogenous set-point
    steps (``dcmotor-speed-tracking``) break the first condition.
    """
    if strategy not in ("final", "random"):
        raise ValueError(f"strategy must be 'final' or 'random', got {strategy!r}")
    if not isinstance(copies, int) or copies < 1:
        raise ValueError(f"copies must be an integer >= 1, got {copies!r}")
    names = task.plant.state_names
    for name in (error, output):
        if name not in names:
            raise ValueError(f"no state variable {name!r}; valid: {', '.join(names)}")
    e, y = names.index(error), names.index(output)
    rng = rng or np.random.default_rng(0)
    episodes, inverse = np.unique(transitions.episode, return_inverse=True)
    ends = np.flatnonzero(_episode_ends(transitions))
    last_of_episode = np.empty(len(episodes), dtype=np.int64)
    last_of_episode[inverse[ends]] = ends
    next_id = int(transitions.episode.max()) + 1 if len(transitions) else 0
    parts = [transitions]
    for copy in range(copies):
        if strategy == "final":
            reached = transitions.next_state[last_of_episode, y]
        else:
            pick = np.array(
                [rng.choice(np.flatnonzero(inverse == k)) for k in range(len(episodes))]
            )
            reached = transitions.next_state[pick, y]
        set_point = reached[inverse]
        state, next_state = transitions.state.copy(), transitions.next_state.copy()
        state[:, e] = set_point - state[:, y]
        next_state[:, e] = set_point - next_state[:, y]
        moved = dataclasses.replace(
            transitions,
            state=state,
            next_state=next_state,
            episode=next_id + copy * len(episodes) + inverse.astype(np.int64),
        )
        parts.append(relabel(moved, task))
    return Transitions.concat(parts)
