"""Observed path costs of recorded episodes: the Monte-Carlo returns of every visited state.

Shared by neural fitted policy iteration (:mod:`loopfit.learn.policy_iteration`, which
evaluates its policy by them, Riedmiller et al. 2009, sect. 3.2.3) and NFQ's path-cost bound
(:attr:`loopfit.learn.nfq.NFQConfig.path_cost_bound`). The rules for an episode's last
transition (failure, goal-terminal, cut off) are those of the policy-iteration module's
docstring.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.signal

from loopfit.data.transitions import Transitions

TailValue = Callable[[np.ndarray], np.ndarray]
"""Values J(s_T) (M,) of the last states (M, n) of episodes cut off by the time limit."""


@dataclass(frozen=True)
class PathCosts:
    """Monte-Carlo path costs of the visited states of the evaluated episodes.

    ``rows`` index the transitions given (the transition taken in each state), ``states`` and
    ``costs`` are (M, n) and (M,); ``episodes`` lists the evaluated episode ids, ``left_out``
    the truncated ones that were excluded.
    """

    rows: np.ndarray
    states: np.ndarray
    costs: np.ndarray
    episodes: np.ndarray
    left_out: np.ndarray


def path_costs(
    transitions: Transitions, gamma: float, failure_cost: float, tail: TailValue | None
) -> PathCosts:
    """Discounted path costs of every visited state (see the module docstring for the rules).

    ``tail`` values the last state of an episode that ended neither in failure nor at the goal;
    ``None`` leaves such episodes out. The rows of an episode must have consecutive time
    indices (any order of the rows is accepted).
    """
    order = np.lexsort((transitions.time, transitions.episode))
    episode, time = transitions.episode[order], transitions.time[order]
    starts = np.flatnonzero(np.r_[True, episode[1:] != episode[:-1]])
    ends = np.r_[starts[1:], len(order)]
    gaps = np.flatnonzero((np.diff(time) != 1) & (episode[1:] == episode[:-1]))
    if len(gaps):
        raise ValueError(
            f"episode {int(episode[gaps[0]])} has non-consecutive time indices "
            f"({int(time[gaps[0]])} then {int(time[gaps[0] + 1])}); Monte-Carlo evaluation "
            "needs complete trajectories"
        )
    last = order[ends - 1]
    failed = transitions.failure[last]
    goal_terminal = transitions.terminal[last] & ~failed
    open_ended = ~(failed | goal_terminal)
    kept = ~open_ended if tail is None else np.ones(len(starts), bool)
    # the last transition's contribution: C- for a failure, c + gamma J(s_T) for an open end
    final = transitions.cost[last].astype(np.float64)
    final[failed] = failure_cost
    if tail is not None and open_ended.any():
        final[open_ended] += gamma * np.asarray(
            tail(transitions.next_state[last[open_ended]]), dtype=np.float64
        )
    rows, costs = [], []
    for e in np.flatnonzero(kept):
        r = order[starts[e] : ends[e]]
        c = transitions.cost[r].astype(np.float64)
        c[-1] = final[e]
        rows.append(r)
        costs.append(discounted_cost_to_go(c, gamma))
    n = transitions.state_dim
    rows_all = np.concatenate(rows) if rows else np.zeros(0, np.int64)
    return PathCosts(
        rows=rows_all,
        states=transitions.state[rows_all].reshape(-1, n),
        costs=np.concatenate(costs) if costs else np.zeros(0),
        episodes=episode[starts[kept]],
        left_out=episode[starts[~kept]],
    )


def discounted_cost_to_go(costs: np.ndarray, gamma: float) -> np.ndarray:
    """y_t = sum_{j >= t} gamma^(j - t) costs_j for a 1-d array (a reversed IIR filter)."""
    return scipy.signal.lfilter([1.0], [1.0, -gamma], costs[::-1])[::-1].copy()


def path_cost_bounds(transitions: Transitions, gamma: float, failure_cost: float) -> np.ndarray:
    """The discounted cost (N,) that each transition's episode paid from it on, for episodes
    that ended in a failure or at the goal (:func:`path_costs`), and +inf for the others (cut
    off by the time limit: their cost from there on is unknown)."""
    observed = path_costs(transitions, gamma, failure_cost, tail=None)
    bounds = np.full(len(transitions), np.inf)
    bounds[observed.rows] = observed.costs
    return bounds
