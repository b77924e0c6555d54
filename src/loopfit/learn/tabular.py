"""Tabular Q-learning and SARSA on discretised observations (Ali, cart-pole dissertation, sect.
3.1-3.2, the quadrotor altitude thesis, sect. 3.1).

The online baselines of the thesis and Ali's dissertation: a table Q(cell,
action) over the cells of a :class:`~loopfit.learn.discretise.StateDiscretiser`, updated after every
control cycle of the exploring episodes (:meth:`TabularLearner.observe`) by

    Q(s, a) <- Q(s, a) + alpha (target - Q(s, a))

In loopfit's convention Q holds the expected discounted *cost* (both works write
rewards and maximise; here the greedy action is the argmin). For a cycle (s, a, c, s'):

* s' a failure (S-):               target = C- (``task.failure_cost``)
* s' goal-terminal (TG):            target = c
* otherwise (and at the time limit): target = c + gamma V(s'), with
  V(s') = min_b Q(s', b) for Q-learning (off-policy, the dissertation, eq. 3.2) and
  V(s') = Q(s', a') for SARSA, a' the action taken next in that episode (on-policy, eq. 3.1).

A truncated episode bootstraps through the time limit: it is not terminal. s is the cell of
the observation the controller acted on, s' that of the successor's noise-free observation
(what :class:`~loopfit.loop.Step` carries).

Settings (:class:`TabularConfig`): the discretiser (the dissertation's cart-pole buckets and bounds
by default; one-hot cells for a Gymnasium Discrete observation such as ``gym/Taxi``), the learning
rate alpha and the exploration rate epsilon as schedules of the episode count
(:mod:`loopfit.learn.schedules`; the dissertation's log schedule with decay 25 and floor 0.1 for
both by default), the initial Q value, and gamma (``None``: the task's). The thesis's Taxi runs are
``alpha=0.1, epsilon=0.1`` (or 0.2, or ``{"kind": "exponential", "start": 0.2, "time_constant":
5000}``), ``gamma=0.6``, 10,000 episodes; the dissertation's cart-pole runs use alpha 0.1
(Q-learning code) or the log schedule (SARSA code), gamma 0.98, 1500 episodes.

Batches: the experiment loop may run several episodes at once (``episodes_per_round``). A
cycle's B' rows then update the table together: each (cell, action) pair moves by alpha times
the *mean* TD error of its rows, all computed from the table before the cycle (exactly the
sequential update for B' = 1, and no overshoot when many episodes share a cell).
"""

from __future__ import annotations

import dataclasses
import math
from abc import abstractmethod
from dataclasses import dataclass
from typing import ClassVar, cast

import numpy as np

from loopfit.control.base import Controller, DiscreteController
from loopfit.control.tabular import TabularPolicy
from loopfit.data.transitions import Transitions
from loopfit.learn.base import bootstrapped_targets, epsilon_greedy
from loopfit.learn.discretise import MODES, DiscretiserSettings, StateDiscretiser
from loopfit.learn.models import ArrayModel, Model
from loopfit.learn.online import OnlineLearner
from loopfit.learn.schedules import LogSchedule, Schedule, make_schedule
from loopfit.loop import Step
from loopfit.tasks.base import Task

#: buckets of (x, x_dot, theta, theta_dot) as the dissertation, sect. 3.2.2 states
#: them (3 for theta_dot, x and x_dot, 6 for theta); its appendix code's (3, 3, 3, 6) gives
#: theta_dot the 6 buckets and theta 3 (docs/design-notes.md)
SEED004_BUCKETS = (3, 3, 6, 3)
#: bounds in m, m/s, rad, rad/s (the dissertation's appendix I): x and theta from CartPole-v0's
#: observation space (twice the failure limits), x_dot and theta_dot from its Q-learning code
SEED004_LOWER = (-4.8, -0.5, -math.radians(24.0), -math.radians(50.0))
SEED004_UPPER = (4.8, 0.5, math.radians(24.0), math.radians(50.0))
#: alpha and epsilon of the dissertation's code: max(0.1, min(1, 1 - log10((t + 1) / 25)))
SEED004_SCHEDULE = LogSchedule(25.0, 0.1)


@dataclass(frozen=True)
class TabularConfig:
    """Settings of :class:`QLearning` and :class:`SARSA` (module doc).

    discretise
        ``"auto"`` (default): one-hot cells when the task's observation is a one-hot encoded
        Gymnasium Discrete space (``gym/Taxi``), else ``"bounds"``. ``"bounds"`` uses
        ``buckets``, ``lower`` and ``upper``; ``"edges"`` uses ``edges``; ``"onehot"`` the
        argmax of the observation (see :mod:`loopfit.learn.discretise`).
    buckets, lower, upper
        Buckets per observation variable (1: leave it out) and their bounds in the variable's units.
        Defaults: the cart-pole of the dissertation, (3, 3, 6, 3) buckets over x in +-4.8
        m, x_dot in +-0.5 m/s, theta in +-24 deg, theta_dot in +-50 deg/s (its Q-learning code; its
        SARSA code has theta_dot's upper bound divided by 1.1). The buckets follow the
        dissertation's text (sect. 3.2.2: 6 for theta, 3 for the others); its appendix code writes
        (3, 3, 3, 6) in the observation order (x, x_dot, theta, theta_dot), i.e. 6 for theta_dot
        (how the two compare: docs/design-notes.md).
    edges
        Inner bin edges per observation variable (``discretise="edges"``).
    alpha, epsilon
        Learning rate and exploration rate, each a schedule of the episode count t (from 0):
        a number (constant) or a schedule dict, e.g. ``{"kind": "log", "decay": 25, "floor":
        0.1}`` (the dissertation's ``get_learning_rate`` / ``get_epsilon``, the default for both) or
        ``{"kind": "exponential", "start": 0.2, "time_constant": 5000}`` (the thesis). Values must
        lie in [0, 1].
    initial_q
        Every table entry's initial value (a cost: 0 is optimistic for non-negative costs).
    gamma
        Discount factor; ``None`` keeps the task's.
    """

    discretise: str = "auto"
    buckets: tuple[int, ...] = SEED004_BUCKETS
    lower: tuple[float, ...] = SEED004_LOWER
    upper: tuple[float, ...] = SEED004_UPPER
    edges: tuple[tuple[float, ...], ...] = ()
    alpha: Schedule = SEED004_SCHEDULE
    epsilon: Schedule = SEED004_SCHEDULE
    initial_q: float = 0.0
    gamma: float | None = None

    def __post_init__(self) -> None:
        if self.discretise not in ("auto", *MODES):
            raise ValueError(
                f"discretise must be one of auto, {', '.join(MODES)}; got {self.discretise!r}"
            )
        for name in ("alpha", "epsilon"):
            try:
                schedule = make_schedule(getattr(self, name))
            except ValueError as error:
                raise ValueError(f"{name}: {error}") from None
            if not 0.0 <= schedule(0) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], its schedule starts at {schedule(0)}")
            object.__setattr__(self, name, schedule)
        if not math.isfinite(self.initial_q):
            raise ValueError(f"initial_q must be finite, got {self.initial_q!r}")
        if self.gamma is not None and not 0.0 < self.gamma <= 1.0:
            raise ValueError(
                f"gamma must lie in (0, 1] (or be None: the task's), got {self.gamma!r}"
            )
        # validate (and normalise) the discretiser settings now; a one-hot width needs the task
        if self.discretise in ("auto", "bounds"):
            settings = self._settings("bounds", 0)
            for name in ("buckets", "lower", "upper"):
                object.__setattr__(self, name, getattr(settings, name))
        elif self.discretise == "edges":
            object.__setattr__(self, "edges", self._settings("edges", 0).edges)

    def _settings(self, mode: str, width: int) -> DiscretiserSettings:
        if mode == "bounds":
            return DiscretiserSettings("bounds", self.buckets, self.lower, self.upper)
        if mode == "edges":
            return DiscretiserSettings("edges", edges=self.edges)
        return DiscretiserSettings("onehot", categories=width)

    def discretiser_settings(self, task: Task, width: int) -> DiscretiserSettings:
        """The discretiser for ``task``, whose observations have ``width`` columns."""
        mode = self.discretise
        if mode == "auto":
            # loopfit's Gymnasium tasks one-hot encode a Discrete observation space
            mode = "onehot" if getattr(task.observe, "n_discrete", None) else "bounds"
        settings = self._settings(mode, width)
        if settings.n_inputs != width:
            raise ValueError(
                f"the {mode} discretiser covers {settings.n_inputs} observation variables but "
                f"task {task.name!r} observes {width}; give buckets/lower/upper (or edges) "
                f"with {width} entries"
            )
        return settings


class TabularLearner(OnlineLearner):
    """What Q-learning and SARSA share: the table, the discretiser, the update, the models.

    Subclasses say how a cycle's targets are bootstrapped (:meth:`_learn`). The schedules are
    evaluated at t = the number of episodes this learner has seen end, taken at the end of
    every collection round (:meth:`iterate`), so with one episode per round t is the episode
    number, as in the dissertation's ``train`` loop; a resumed run restores t from its stored table.
    """

    name: ClassVar[str]

    def __init__(self, task: Task, config: TabularConfig | None = None, seed: int = 0) -> None:
        self.config = config or TabularConfig()
        if self.config.gamma is not None and self.config.gamma != task.gamma:
            task = dataclasses.replace(task, gamma=self.config.gamma)
        self.task = task
        width = task.observation(task.test_start_states(1)).shape[1]
        self.discretiser = StateDiscretiser(self.config.discretiser_settings(task, width))
        self.table = np.full((self.discretiser.n_cells, task.n_actions), self.config.initial_q)
        self.rng = np.random.default_rng(seed)
        self.iterations = 0  # collection rounds closed by iterate()
        self.episodes = 0  # episodes seen to end (terminal or truncated) in observe()
        self.schedule_step = 0  # t of the schedules: self.episodes at the last iterate()
        self.updates = 0  # table updates so far
        self._epsilon: float | None = None  # the exploring controller's epsilon, if overridden
        self._td_sq, self._td_n = 0.0, 0

    # -- schedules -------------------------------------------------------------------------
    @property
    def alpha(self) -> float:
        """The learning rate now, alpha(t)."""
        return float(self.config.alpha(self.schedule_step))

    @property
    def epsilon(self) -> float:
        """The exploration rate now: epsilon(t), or the exploring controller's override."""
        if self._epsilon is not None:
            return self._epsilon
        return float(self.config.epsilon(self.schedule_step))

    # -- acting ----------------------------------------------------------------------------
    def q_values(self, observations: np.ndarray) -> np.ndarray:
        """Q(o, a_k) for every action, shape (B, K)."""
        return self.table[self.discretiser(observations)]

    def controller(self) -> Controller:
        """The greedy policy of a copy of the table (later learning leaves it)."""
        return TabularPolicy(self.task.actions, self.discretiser, self.table.copy())

    def exploring_controller(
        self, exploration: float, rng: np.random.Generator
    ) -> DiscreteController:
        """Epsilon-greedy over the live table (it follows the updates within an episode).

        epsilon is the learner's schedule at the current episode count, unless
        ``exploration`` > 0 (``LearnConfig.epsilon``, ``loopfit learn --epsilon``): then that
        constant overrides the schedule. ``exploration`` 0, LearnConfig's default, therefore
        means "the learner's own schedule", not greedy; the greedy policy is
        :meth:`controller`.
        """
        self._epsilon = float(exploration) if exploration > 0 else None
        greedy = TabularPolicy(self.task.actions, self.discretiser, self.table)
        return epsilon_greedy(greedy, self.epsilon, rng)

    # -- learning --------------------------------------------------------------------------
    def observe(self, step: Step) -> None:
        """Update the table from one cycle of the B' running episodes (module doc)."""
        actions = self._action_indices(step)
        cells = self.discretiser(step.observation)
        next_cells = self.discretiser(step.next_observation)
        self._learn(step, cells, actions, next_cells)
        self.episodes += int(np.count_nonzero(step.terminal | step.truncated))

    @abstractmethod
    def _learn(
        self, step: Step, cells: np.ndarray, actions: np.ndarray, next_cells: np.ndarray
    ) -> None:
        """Update the table from a cycle whose rows are in ``cells`` (B',), took ``actions``
        (B',) and moved to ``next_cells`` (B',)."""

    def _targets(self, step: Step, next_value: np.ndarray) -> np.ndarray:
        """The targets (B',) of a cycle's rows given V(s') (B',) (module doc)."""
        # bootstrapped_targets reads only cost, terminal and failure, which a Step has too
        return bootstrapped_targets(self.task, cast(Transitions, step), next_value)

    def update(self, cells: np.ndarray, actions: np.ndarray, targets: np.ndarray) -> None:
        """Q(s, a) += alpha (target - Q(s, a)) for each row, the mean TD error per pair."""
        if len(cells) == 0:
            return
        flat_q = self.table.reshape(-1)  # a view: the live table changes
        flat = np.asarray(cells, np.int64) * self.table.shape[1] + np.asarray(actions, np.int64)
        td = np.asarray(targets, dtype=np.float64) - flat_q[flat]
        pairs, inverse = np.unique(flat, return_inverse=True)
        mean_td = np.bincount(inverse, weights=td) / np.bincount(inverse)
        flat_q[pairs] += self.alpha * mean_td
        self._td_sq += float(td @ td)
        self._td_n += len(td)
        self.updates += len(td)

    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Close a collection round; return the mean squared TD error of its updates.

        The table is learnt cycle by cycle in :meth:`observe`; the stored ``transitions`` are
        not replayed and ``n`` is ignored. The schedules step to the episode count (0.0 is
        returned for a round without updates).
        """
        self.iterations += 1
        self.schedule_step = self.episodes
        mse = self._td_sq / self._td_n if self._td_n else 0.0
        self._td_sq, self._td_n = 0.0, 0
        return mse

    def _action_indices(self, step: Step) -> np.ndarray:
        index = step.action_index
        if index is None:
            index = self.task.action_index(step.action)
        index = np.asarray(index, dtype=np.int64)
        if np.any(index < 0):
            row = int(np.flatnonzero(index < 0)[0])
            raise ValueError(
                f"{self.name} learns Q over the task's discrete actions, but episode "
                f"{int(step.episode[row])} applied input {step.action[row].tolist()} at cycle "
                f"{step.time}, not one of {self.task.actions.tolist()}"
            )
        return index

    def _explore(self, cells: np.ndarray) -> np.ndarray:
        """Actions of the exploring policy in ``cells``, drawn from the learner's Generator."""
        index = self.table[cells].argmin(axis=1)
        explore = self.rng.random(len(index)) < self.epsilon
        index[explore] = self.rng.integers(0, self.table.shape[1], size=int(explore.sum()))
        return index

    # -- models ----------------------------------------------------------------------------
    def networks(self) -> dict[str, Model]:
        """The Q table as an :class:`ArrayModel` of kind ``"q-table"``, with the discretiser."""
        settings = {
            "learner": self.name,
            "discretiser": self.discretiser.settings.to_dict(),
            "episodes": self.episodes,
            "schedule_step": self.schedule_step,
            "gamma": self.task.gamma,
        }
        return {"q": ArrayModel("q-table", {"q": self.table.copy()}, settings)}

    def load_networks(self, networks: dict[str, Model]) -> None:
        """Continue from a stored table (same discretiser and actions), with its episode count."""
        model = _q_table(networks)
        stored = DiscretiserSettings.from_dict(model.settings["discretiser"])
        if stored != self.discretiser.settings:
            raise ValueError(
                f"the stored Q table was learnt with discretiser {stored.to_dict()}, this "
                f"learner uses {self.discretiser.settings.to_dict()}"
            )
        table = model.arrays["q"]
        if table.shape != self.table.shape:
            raise ValueError(f"stored Q table has shape {table.shape}, expected {self.table.shape}")
        self.table[...] = table  # in place: exploring policies over the live table follow
        self.episodes = int(model.settings.get("episodes", 0))
        self.schedule_step = int(model.settings.get("schedule_step", self.episodes))

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, Model]) -> Controller:
        """The greedy :class:`TabularPolicy` of a stored Q table."""
        model = _q_table(networks)
        discretiser = StateDiscretiser(DiscretiserSettings.from_dict(model.settings["discretiser"]))
        return TabularPolicy(task.actions, discretiser, model.arrays["q"])


class QLearning(TabularLearner):
    """Tabular Q-learning: target c + gamma min_b Q(s', b) (the dissertation, eq. 3.2,
    the thesis, sect. 3.1)."""

    name = "qlearning"

    def _learn(
        self, step: Step, cells: np.ndarray, actions: np.ndarray, next_cells: np.ndarray
    ) -> None:
        value = self.table[next_cells].min(axis=1)
        self.update(cells, actions, self._targets(step, value))


class SARSA(TabularLearner):
    """Tabular SARSA: target c + gamma Q(s', a'), a' the episode's next action (the dissertation,
    sect. 3.1).

    The update of a cycle (s, a, c, s') that does not end its episode waits for the episode's
    next cycle, whose ``action_index`` is a', the action the running controller actually took
    in s' (the textbook order: choose a' in s', then update Q(s, a)). So a' is on-policy for
    whichever controller runs the episodes (the exploring controller, a prior controller),
    and no coupling between controller and learner is needed. A cycle that ends its episode
    is updated at once: at a failure or goal-terminal cycle no a' is needed; at the time limit
    a' is drawn from the exploring policy (epsilon-greedy, the learner's Generator) in s'.
    A cycle whose episode does not show up in the next observed cycle (a closed loop stopped
    early) is dropped.
    """

    name = "sarsa"

    def __init__(self, task: Task, config: TabularConfig | None = None, seed: int = 0) -> None:
        super().__init__(task, config, seed)
        self._pending = _Pending.empty()

    def _learn(
        self, step: Step, cells: np.ndarray, actions: np.ndarray, next_cells: np.ndarray
    ) -> None:
        pending = self._pending
        rows, matched = pending.match(step)
        if len(rows):
            value = self.table[pending.next_cell[matched], actions[rows]]
            targets = pending.cost[matched] + self.task.gamma * value
            self.update(pending.cell[matched], pending.action[matched], targets)

        ended = step.terminal | step.truncated
        done = np.flatnonzero(ended)
        if len(done):
            value = np.zeros(len(cells))  # V(s') is not used at failure and goal-terminal
            cut = np.flatnonzero(step.truncated & ~step.terminal)
            value[cut] = self.table[next_cells[cut], self._explore(next_cells[cut])]
            self.update(cells[done], actions[done], self._targets(step, value)[done])
        go_on = np.flatnonzero(~ended)
        self._pending = _Pending(
            episode=np.asarray(step.episode)[go_on],
            time=np.full(len(go_on), step.time, np.int64),
            cell=cells[go_on],
            action=actions[go_on],
            cost=np.asarray(step.cost, dtype=np.float64)[go_on],
            next_cell=next_cells[go_on],
        )


@dataclass(frozen=True)
class _Pending:
    """SARSA's cycles waiting for their episode's next action, sorted by episode id."""

    episode: np.ndarray
    time: np.ndarray
    cell: np.ndarray
    action: np.ndarray
    cost: np.ndarray
    next_cell: np.ndarray

    def __post_init__(self) -> None:
        order = np.argsort(self.episode, kind="stable")
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, getattr(self, f.name)[order])

    @classmethod
    def empty(cls) -> _Pending:
        i = np.zeros(0, np.int64)
        return cls(i, i, i, i, np.zeros(0), i)

    def match(self, step: Step) -> tuple[np.ndarray, np.ndarray]:
        """Rows of ``step`` continuing a pending cycle, and the pending entries they continue."""
        if len(self.episode) == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        episode = np.asarray(step.episode)
        at = np.minimum(np.searchsorted(self.episode, episode), len(self.episode) - 1)
        hit = (self.episode[at] == episode) & (self.time[at] == step.time - 1)
        return np.flatnonzero(hit), at[hit]


def _q_table(networks: dict[str, Model]) -> ArrayModel:
    model = networks.get("q")
    if not isinstance(model, ArrayModel) or model.kind != "q-table":
        raise ValueError(
            "a tabular learner's models are {'q': ArrayModel of kind 'q-table'}, got "
            f"{ {k: getattr(v, 'kind', type(v).__name__) for k, v in networks.items()} }"
        )
    if "q" not in model.arrays or "discretiser" not in model.settings:
        raise ValueError("the q-table model lacks its 'q' array or its discretiser settings")
    return model
