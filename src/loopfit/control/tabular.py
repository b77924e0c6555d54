"""The greedy policy of a table of Q values over discretised observations.

Tabular Q-learning and SARSA (:mod:`loopfit.learn.tabular`) learn Q(cell, action), the expected
discounted *cost* of taking action k in the cell the discretiser maps an observation to and
acting greedily (or by the exploring policy) afterwards. Their greedy policy picks the action of
least cost; ties go to the lowest action index (``numpy.argmin``), so an unvisited cell with
every entry at the initial value takes action 0.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from loopfit.control.base import DiscreteController


class TabularPolicy(DiscreteController):
    """argmin_k table[cell(o), k] for a batch of observations o.

    Parameters
    ----------
    actions
        The task's action set (K, m); row k is the input of action index k.
    discretiser
        Maps observations (B, d) to cells (B,) in [0, n_cells), with an ``n_cells`` attribute
        (:class:`loopfit.learn.discretise.StateDiscretiser`).
    table
        Q values (n_cells, K), costs. Used as given, not copied: a policy over a learner's live
        table follows its updates (the exploring policy); pass a copy for a snapshot.
    """

    def __init__(
        self,
        actions: np.ndarray,
        discretiser: Callable[[np.ndarray], np.ndarray],
        table: np.ndarray,
    ) -> None:
        super().__init__(actions)
        table = np.asarray(table, dtype=np.float64)
        n_cells = getattr(discretiser, "n_cells", None)
        if (
            table.ndim != 2
            or table.shape[1] != len(self.actions)
            or (n_cells is not None and table.shape[0] != n_cells)
        ):
            raise ValueError(
                f"the Q table must have shape (cells={n_cells}, actions={len(self.actions)}), "
                f"got {table.shape}"
            )
        self.discretiser, self.table = discretiser, table

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        return self.table[self.discretiser(observations)].argmin(axis=1)
