"""Online learners: they learn while they act, one control cycle at a time.

The online baselines of the quadrotor altitude thesis and Ali, cart-pole dissertation (tabular
Q-learning and SARSA, Q-learning on random features, REINFORCE, DDPG) share loopfit's loop with the
batch learners: the experiment loop (:func:`loopfit.experiment.learn`) runs their exploring
controller through :func:`loopfit.loop.run_episodes` with ``on_step=learner.observe``, stores the
transitions, evaluates the greedy policy on the task's test set and writes the same run directory.
An online learner is a :class:`~loopfit.learn.base.BatchLearner` whose :meth:`observe` sees each
cycle as it happens and whose :meth:`~loopfit.learn.base.BatchLearner.iterate` runs once per
collection round on all stored transitions (REINFORCE's update at the end of an episode, the
schedules' step, DDPG's precision training).

Its exploration is its own (the schedules in its settings); ``LearnConfig.epsilon`` is passed
to :meth:`exploring_controller` and a learner says in its docstring whether it uses it.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

from loopfit.learn.base import BatchLearner
from loopfit.loop import Step


class OnlineLearner(BatchLearner):
    """Base class of the online baselines (module doc)."""

    online: ClassVar[bool] = True

    @abstractmethod
    def observe(self, step: Step) -> None:
        """Learn from one control cycle of the running exploring episodes."""
