"""A task: a plant plus what the controller must achieve.

Start-state sets, the goal set S+, the failure set S- (leaving the working set, or entering one
of the failure boxes), the immediate cost, termination at goal (TG) or not (NoTG), the episode
lengths, the discrete action set and the observation the controller sees. The conventions (costs
minimised, failure target C- = 1, TG/NoTG) are those of Riedmiller 2005 and Riedmiller et al.
2009, sect. 3.3.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from loopfit.plants.base import Plant
from loopfit.tasks.costs import Cost, MinimumTimeCost
from loopfit.tasks.profile import TaskProfile
from loopfit.tasks.regions import Box

Observation = Callable[[np.ndarray], np.ndarray]
Noise = Callable[[np.ndarray, np.random.Generator], np.ndarray]
"""Maps a batch (B, k) and a Generator to a perturbed batch of the same shape."""
Exogenous = Callable[[np.ndarray, int, np.random.Generator], np.ndarray]
"""Maps states (B, n), the cycle index t and a Generator to states with exogenous parts updated."""
StartSampler = Callable[[np.random.Generator, int, bool], np.ndarray]
"""Draws n start states (n, state_dim) from a Generator; the flag asks for test starts."""


@dataclass(frozen=True)
class Outcome:
    """How a batch of transitions (s, a, s') ends, as the task classifies it (all (B,))."""

    cost: np.ndarray
    failure: np.ndarray  # s' in S-: terminal with target C-
    goal: np.ndarray  # s' in S+
    terminal: np.ndarray  # failure, or goal under TG


@dataclass(frozen=True, eq=False)
class Task:
    """Everything a learner and an evaluator need to know about one control problem.

    Attributes
    ----------
    name, description
        Registry name and a one-line description.
    plant
        The plant (dynamics, control period ``dt_s``).
    actions
        Discrete action set, shape (K, m): row k is the plant input of action k.
    train_starts, test_starts
        Boxes from which training and test start states are drawn uniformly.
    working
        The working set; a state outside it is a failure (terminal, target C- = 1).
    goal
        The goal set S+ (``None`` for pure avoidance tasks).
    terminate_at_goal
        TG (episode ends on reaching S+, terminal cost 0) or NoTG (set-point regulation).
    train_cycles, test_cycles
        Episode lengths in control cycles.
    cost
        Immediate cost c(s, a, s').
    failure_cost
        Terminal target for a failure, C- (1.0: the sigmoid output's maximum).
    gamma
        Discount factor.
    n_test_starts, test_seed
        Size and seed of the fixed test set of start states.
    failure_regions
        Extra boxes inside the working set whose entry is a failure (CLS^2's xminus).
    observe
        Maps plant states (B, n) to what the controller sees; identity by default.
    hint_states
        States with known zero path cost for the hint-to-goal heuristic (default: the goal
        centre, e.g. (0, 0, 0, 0) for the cart-pole regulator as in Riedmiller, Neural RL for
        Control (lecture slides)).
    input_bounds
        Box over the plant inputs that a continuous-action controller may use (NFQCA, DDPG,
        PID); ``None``: the span of the discrete action set.
    input_noise
        Perturbs the applied input every cycle (the pole's uniform +-10 N noise); the
        transitions keep the input the controller chose.
    observation_noise
        Perturbs what the controller sees (measurement noise); the transitions keep the true
        states, so learners build pattern sets from noise-free observations.
    exogenous
        Updates exogenous state variables before every cycle: set-points that change during an
        episode, load torques that step. Per-episode parameters (a load torque drawn per
        episode, a set-point) are state variables with zero derivative, drawn with the starts.
    fixed_test_starts
        A fixed list of test start states (k, n) instead of draws from ``test_starts`` (the
        quadrotor altitude thesis's three altitude cases); asked for more than k, the list repeats
        in order.
    start_sampler
        Draws start states where boxes cannot describe them (a Gymnasium environment's reset,
        history-augmented states); used for both training and test starts instead of the boxes.
    profile
        Designed controllers, value-map variables and picture (:mod:`loopfit.tasks.profile`);
        a transformation of the task derives its own.
    judged_on
        The registered task whose test set and designed controllers judge a policy learned
        here, for a learning form of it (another cost, an integrating input: the same starts,
        goal and failures; :func:`loopfit.control.held_input.on_task` runs the policy there);
        ``None``: this task itself.

    The stochastic parts draw from the Generator the closed loop is given (seeded: same seed,
    same episodes).
    """

    name: str
    description: str
    plant: Plant
    actions: np.ndarray
    train_starts: Box
    test_starts: Box
    working: Box
    goal: Box | None = None
    terminate_at_goal: bool = False
    train_cycles: int = 100
    test_cycles: int = 3000
    cost: Cost = field(default_factory=MinimumTimeCost)
    failure_cost: float = 1.0
    gamma: float = 1.0
    n_test_starts: int = 1000
    test_seed: int = 20050101
    failure_regions: tuple[Box, ...] = ()
    observe: Observation | None = None
    hint_states: np.ndarray | None = None
    input_bounds: Box | None = None
    input_noise: Noise | None = None
    observation_noise: Noise | None = None
    exogenous: Exogenous | None = None
    start_sampler: StartSampler | None = None
    fixed_test_starts: np.ndarray | None = None
    profile: TaskProfile = field(default_factory=TaskProfile)
    judged_on: str | None = None

    def __post_init__(self) -> None:
        actions = np.asarray(self.actions, dtype=np.float64)
        if actions.ndim == 1:
            actions = actions[:, None]
        if actions.ndim != 2 or actions.shape[1] != self.plant.input_dim or len(actions) < 1:
            raise ValueError(
                f"task {self.name!r}: actions must have shape (K, {self.plant.input_dim}), "
                f"got {np.shape(self.actions)}"
            )
        object.__setattr__(self, "actions", actions)
        n = self.plant.state_dim
        for label in ("train_starts", "test_starts", "working", "goal"):
            box = getattr(self, label)
            if box is not None and box.dim != n:
                raise ValueError(f"task {self.name!r}: {label} has {box.dim} dims, plant has {n}")
        for label in ("train_cycles", "test_cycles", "n_test_starts"):
            value = getattr(self, label)
            if not isinstance(value, int) or value < 1:
                raise ValueError(
                    f"task {self.name!r}: {label} must be an integer >= 1, got {value!r}"
                )
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"task {self.name!r}: gamma must lie in (0, 1], got {self.gamma!r}")
        if self.input_bounds is None:
            object.__setattr__(
                self,
                "input_bounds",
                Box(tuple(actions.min(0).tolist()), tuple(actions.max(0).tolist())),
            )
        elif self.input_bounds.dim != self.plant.input_dim:
            raise ValueError(
                f"task {self.name!r}: input_bounds has {self.input_bounds.dim} dims, "
                f"plant has {self.plant.input_dim} inputs"
            )
        if self.fixed_test_starts is not None:
            fixed = np.atleast_2d(np.asarray(self.fixed_test_starts, dtype=np.float64))
            if len(fixed) < 1 or fixed.shape[1] != n:
                raise ValueError(
                    f"task {self.name!r}: fixed_test_starts must have shape (k >= 1, {n}), "
                    f"got {fixed.shape}"
                )
            object.__setattr__(self, "fixed_test_starts", fixed)
        if self.hint_states is None and self.goal is not None:
            object.__setattr__(self, "hint_states", self.goal.centre()[None, :])

    @property
    def stochastic(self) -> bool:
        """True when the loop draws random numbers (input or observation noise, exogenous)."""
        return any(
            f is not None for f in (self.input_noise, self.observation_noise, self.exogenous)
        )

    # -- sets -------------------------------------------------------------------------------
    @property
    def n_actions(self) -> int:
        return len(self.actions)

    def is_failure(self, x: np.ndarray) -> np.ndarray:
        """Mask (B,) of states in S-: outside the working set or inside a failure box."""
        failed = ~self.working.contains(x)
        for region in self.failure_regions:
            failed |= region.contains(x)
        return failed

    def is_goal(self, x: np.ndarray) -> np.ndarray:
        """Mask (B,) of states in S+ (all False for a task without a goal)."""
        if self.goal is None:
            return np.zeros(np.shape(x)[0], dtype=bool)
        return self.goal.contains(x)

    def outcome(self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray) -> Outcome:
        """Cost, failure, goal and termination of transitions; one rule for loop and env."""
        cost = self.immediate_cost(state, action, next_state)
        failure = self.is_failure(next_state)
        goal = self.is_goal(next_state)
        terminal = failure | (goal & self.terminate_at_goal)
        return Outcome(cost, failure, goal, terminal)

    def immediate_cost(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray
    ) -> np.ndarray:
        return np.asarray(self.cost(state, action, next_state, self.goal), dtype=np.float64)

    def observation(self, x: np.ndarray) -> np.ndarray:
        """What the controller sees of plant states ``x`` (B, n)."""
        return x if self.observe is None else self.observe(x)

    # -- starts -----------------------------------------------------------------------------
    def sample_train_starts(self, rng: np.random.Generator, n: int = 1) -> np.ndarray:
        if self.start_sampler is not None:
            return self.start_sampler(rng, n, False)
        return self.train_starts.sample(rng, n)

    def test_start_states(self, n: int | None = None, seed: int | None = None) -> np.ndarray:
        """The fixed, seeded test set of start states, shape (n, state_dim)."""
        rng = np.random.default_rng(self.test_seed if seed is None else seed)
        n = self.n_test_starts if n is None else n
        if self.fixed_test_starts is not None:
            reps = -(-n // len(self.fixed_test_starts))
            return np.tile(self.fixed_test_starts, (reps, 1))[:n].copy()
        if self.start_sampler is not None:
            return self.start_sampler(rng, n, True)
        return self.test_starts.sample(rng, n)

    def action_index(self, u: np.ndarray) -> np.ndarray:
        """Index into :attr:`actions` of each input row of ``u`` (B, m); -1 where none matches."""
        u = np.asarray(u, dtype=np.float64).reshape(-1, self.plant.input_dim)
        match = np.all(np.isclose(u[:, None, :], self.actions[None, :, :], rtol=0, atol=1e-12), -1)
        return np.where(match.any(1), match.argmax(1), -1)
