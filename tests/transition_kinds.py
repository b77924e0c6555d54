"""Tests' helper: hand-made transitions of the four kinds a pattern set treats apart."""

import numpy as np

from loopfit.data import Transitions


def four_kinds(
    state: np.ndarray,
    next_state: np.ndarray,
    action: np.ndarray,
    action_index: np.ndarray,
    cost: np.ndarray,
) -> Transitions:
    """Four rows: a failure, a goal-terminal step (TG), an ordinary NoTG step, a time-limit
    truncation (SPECS.md sect. 1), with the given states, actions and costs."""
    return Transitions(
        state=state,
        action=action,
        action_index=action_index,
        next_state=next_state,
        cost=cost,
        failure=np.array([True, False, False, False]),
        goal=np.array([False, True, False, False]),
        terminal=np.array([True, True, False, False]),
        truncated=np.array([False, False, False, True]),
        episode=np.arange(4),
        time=np.zeros(4, np.int64),
    )
