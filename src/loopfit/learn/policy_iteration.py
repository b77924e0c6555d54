"""Neural fitted policy iteration (NFPI): evaluate the current policy, improve it greedily.

Riedmiller et al. 2009, sect. 3.2.3. One NFPI iteration is one pass through the outer loop of fig.
2: the experience is complete trajectories of the current policy pi_k; every visited state s gets
its Monte-Carlo path cost (eq. 6) as target, a value network J^pi_k is fitted to them by full-batch
Rprop, and the next policy pi_{k+1} is greedy on J^pi_k through the model (eq. 7, the one-step
look-ahead of :mod:`loopfit.learn.lookahead`). The experience then has to be collected anew: "the
experience collected is only useful for evaluating the corresponding policy".

Path costs (``mode="model"``). For an episode s_0, ..., s_T with immediate costs c_0..c_{T-1}
and a visited state s_t:

* ended in S- (failure at the last transition):  J(s_t) = sum_{j=t}^{T-2} gamma^(j-t) c_j
  + gamma^(T-1-t) C-. The failing transition's target is C- itself, as in NFQ and in the
  look-ahead (case study I: "failure states ... are associated with maximal
  costs of 1.0");
* ended in S+ under TG (goal-terminal):           J(s_t) = sum_{j=t}^{T-1} gamma^(j-t) c_j;
* ended by the time limit (truncated), or cut off with neither flag: neither success nor
  failure, case study I's "semi-success / semi-failure" episodes (sect. 4.2). By default
  (``truncated="exclude"``) such an episode is left out of the evaluation, as case study I
  "disregards" them (sect. 4.4); ``truncated="bootstrap"`` keeps it and values its tail by the
  current network: J(s_t) = sum_{j=t}^{T-1} gamma^(j-t) c_j + gamma^(T-t) J(s_T). On NoTG
  and avoidance tasks a good policy's episodes all run into the time limit: ``"exclude"`` then
  evaluates only the failing ones, and nothing once none fails (:meth:`NFPI.iterate`).

Which episodes are the current policy's (``evaluation``): the learner keeps a mark,
:attr:`NFPI.episode_mark`, the smallest episode id that belongs to the current policy. It starts
at ``None`` (every episode: the initial data evaluate the initial policy) and after every
improvement moves past the largest episode id evaluated, so the default ``"since_last"`` uses
exactly the episodes collected since the policy last changed; this holds for any loop that
numbers new episodes upwards (``run_episodes(first_episode_id=...)``, as the experiment loop
does). A loop may also set the mark itself. ``"recent"`` evaluates the ``episodes_per_evaluation``
episodes with the largest ids (a sliding window, which mixes the last policies when an
iteration sees fewer new episodes), ``"all"`` every episode (data of one fixed policy).

Rollouts (``mode="rollouts"``), the model-free variant of sect. 3.2.3 "following the idea of
rollout policies" (Tesauro and Galperin 1995): for ``rollout_states`` states drawn from the
recorded transitions and every action a, Q^pi(s, a) is estimated by simulating a from s and then
the current policy for at most ``rollout_horizon`` cycles (the task's closed loop, its noise
included), with the path-cost rules above and the tail at the horizon valued by the current
network (``rollout_tail="bootstrap"``) or as zero. A Q network (observation, action) -> cost,
like NFQ's, is fitted to these estimates, and the policy is greedy on it: no model is needed to
act, so this mode also works for tasks whose observation is not the state. Every iteration in
this mode is a complete policy iteration, so ``iterate(n)`` runs ``n`` of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from loopfit.control.base import DiscreteController
from loopfit.data.transitions import Transitions
from loopfit.learn.fitting import RpropFitter
from loopfit.learn.lookahead import (
    LookAheadLearner,
    ValueNetworkConfig,
    fit_network,
    require_state_observation,
)
from loopfit.learn.network import MLP
from loopfit.learn.nfq import GreedyQController, q_all_actions
from loopfit.learn.returns import PathCosts, path_costs
from loopfit.loop import run_episodes
from loopfit.tasks.base import Task

MODES = ("model", "rollouts")
EVALUATIONS = ("since_last", "recent", "all")
TRUNCATED = ("exclude", "bootstrap")
ROLLOUT_TAILS = ("bootstrap", "zero")


@dataclass(frozen=True)
class NFPIConfig(ValueNetworkConfig):
    """Settings of NFPI (the network settings are :class:`ValueNetworkConfig`'s).

    mode
        ``"model"``: Monte-Carlo evaluation of the recorded episodes and look-ahead with the model
        (Riedmiller et al. 2009, sect. 3.2.3, case study I); ``"rollouts"``: Q by simulated
        rollouts.
    evaluation
        Which recorded episodes ``"model"`` evaluates: ``"since_last"``, ``"recent"`` or
        ``"all"`` (see the module docstring).
    episodes_per_evaluation
        Window size of ``"recent"`` in episodes.
    truncated
        ``"exclude"`` (case study I) or ``"bootstrap"`` the episodes that end neither in failure
        nor at the goal.
    rollout_states
        ``"rollouts"``: number of recorded states drawn per iteration (each costs K rollouts).
    rollout_horizon
        ``"rollouts"``: most cycles of a rollout, the first action included (``None``: the
        task's ``train_cycles``).
    rollout_tail
        ``"rollouts"``: value the state at the horizon by the current network (``"bootstrap"``)
        or as ``"zero"``.
    """

    mode: str = "model"
    evaluation: str = "since_last"
    episodes_per_evaluation: int = 50
    truncated: str = "exclude"
    rollout_states: int = 500
    rollout_horizon: int | None = None
    rollout_tail: str = "bootstrap"

    def __post_init__(self) -> None:
        super().__post_init__()
        for label, valid in (
            ("mode", MODES),
            ("evaluation", EVALUATIONS),
            ("truncated", TRUNCATED),
            ("rollout_tail", ROLLOUT_TAILS),
        ):
            if getattr(self, label) not in valid:
                raise ValueError(
                    f"{label} must be one of {', '.join(valid)}, got {getattr(self, label)!r}"
                )
        for label in ("episodes_per_evaluation", "rollout_states"):
            value = getattr(self, label)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{label} must be an integer >= 1, got {value!r}")
        if self.rollout_horizon is not None and (
            not isinstance(self.rollout_horizon, int) or self.rollout_horizon < 1
        ):
            raise ValueError(
                f"rollout_horizon must be None or an integer >= 1, got {self.rollout_horizon!r}"
            )


class NFPI(LookAheadLearner):
    """Neural fitted policy iteration; see the module docstring for both modes."""

    name = "nfpi"

    def __init__(self, task: Task, config: NFPIConfig | None = None, seed: int = 0) -> None:
        self.task = task
        self.config = config or NFPIConfig()
        rollouts = self.config.mode == "rollouts"
        if not rollouts:
            require_state_observation(task, "NFPI with mode='model'")
        self.generator = torch.Generator().manual_seed(int(seed))
        self.rng = np.random.default_rng(int(seed))
        obs_dim = task.observation(task.test_start_states(1)).shape[1]
        inputs = obs_dim + task.plant.input_dim if rollouts else obs_dim
        self.net = self.config.network(inputs, self.generator)
        self.fitter = RpropFitter(self.config.rprop)
        self.iterations = 0
        #: smallest episode id of the current policy's episodes (``None``: all)
        self.episode_mark: int | None = None
        #: the path costs of the last evaluation (``mode="model"``)
        self.last_evaluation: PathCosts | None = None

    # -- policy evaluation from recorded episodes (mode "model") --------------------------
    def current_policy_episodes(self, transitions: Transitions) -> Transitions:
        """The transitions of the episodes to evaluate, chosen by ``config.evaluation``."""
        cfg = self.config
        if cfg.evaluation == "all" or len(transitions) == 0:
            return transitions
        if cfg.evaluation == "recent":
            ids = np.unique(transitions.episode)[-cfg.episodes_per_evaluation :]
            return transitions.select(np.isin(transitions.episode, ids))
        if self.episode_mark is None:
            return transitions
        return transitions.select(transitions.episode >= self.episode_mark)

    def path_costs(self, transitions: Transitions) -> PathCosts:
        """Path costs of the visited states of all episodes in ``transitions`` (module doc).

        Truncated episodes are left out, or with ``truncated="bootstrap"`` valued at their last
        state by the current network. No episode selection happens here.
        """
        task = self.task
        tail = self.state_values if self.config.truncated == "bootstrap" else None
        return path_costs(transitions, task.gamma, task.failure_cost, tail)

    def state_values(self, states: np.ndarray) -> np.ndarray:
        """J(s) (B,) of the current network: V(s), or min_a Q(o(s), a) with ``"rollouts"``."""
        if self.config.mode == "rollouts":
            obs = self.task.observation(np.asarray(states, dtype=np.float64))
            return q_all_actions(self.net, obs, self.task.actions).min(axis=1)
        return super().state_values(states)

    def rollout_policy(self) -> DiscreteController:
        """The policy that rollouts follow after their first action: greedy on the current Q."""
        return GreedyQController(self.net.copy(), self.task.actions)

    # -- policy evaluation by rollouts (mode "rollouts") ----------------------------------
    def rollout_q_values(self, states: np.ndarray) -> np.ndarray:
        """Q^pi(s, a_k) (B, K) of the current greedy policy pi by simulated rollouts."""
        task, cfg = self.task, self.config
        states = np.asarray(states, dtype=np.float64)
        B, K = len(states), task.n_actions
        horizon = cfg.rollout_horizon or task.train_cycles
        first = np.tile(np.arange(K), B)
        rollout = run_episodes(
            task,
            _FirstActionThen(first, self.rollout_policy()),
            np.repeat(states, K, axis=0),
            horizon,
            rng=self.rng,
        )
        assert rollout.transitions is not None
        data = rollout.transitions
        tail = self.state_values if cfg.rollout_tail == "bootstrap" else _zero_tail
        costs = path_costs(data, task.gamma, task.failure_cost, tail)
        at_start = data.time[costs.rows] == 0
        q = np.empty(B * K)
        q[data.episode[costs.rows[at_start]]] = costs.costs[at_start]
        return q.reshape(B, K)

    def _rollout_patterns(self, transitions: Transitions) -> tuple[np.ndarray, np.ndarray]:
        task = self.task
        if len(transitions) == 0:
            raise ValueError("NFPI with mode='rollouts' needs recorded states to start from")
        n = min(self.config.rollout_states, len(transitions))
        rows = self.rng.choice(len(transitions), n, replace=False)
        states = transitions.state[rows]
        q = self.rollout_q_values(states)
        K = task.n_actions
        inputs = np.concatenate(
            [np.repeat(task.observation(states), K, 0), np.tile(task.actions, (n, 1))], 1
        )
        return inputs, q.reshape(-1)

    # -- learning -------------------------------------------------------------------------
    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Evaluate the current policy and improve it; returns the last fit's final MSE.

        ``mode="model"``: the current policy's episodes are evaluated once and the value network is
        fitted to their path costs ``n`` times (the inner loop is meaningless for Monte-Carlo
        targets, Riedmiller et al. 2009, sect. 3.2.3; only bootstrapped tails change); then the
        episode mark moves past them. ``mode="rollouts"``: ``n`` complete policy iterations.

        When every episode to evaluate is left out (all truncated, ``truncated="exclude"``:
        on an avoidance task, a policy that no longer fails) nothing is fitted, the network and
        so the policy stay as they are, and the result is NaN; :attr:`last_evaluation` holds
        what was evaluated.

        Raises
        ------
        ValueError
            When there are no episodes since the mark (or no transitions at all).
        """
        cfg = self.config
        mse = float("nan")
        if cfg.mode == "rollouts":
            for _ in range(n):
                inputs, targets = self._rollout_patterns(transitions)
                mse = fit_network(
                    self.net, self.fitter, inputs, targets, cfg.reinitialise, self.generator
                )
                self.iterations += 1
            return mse
        episodes = self.current_policy_episodes(transitions)
        if len(episodes) == 0:
            raise ValueError(
                "NFPI has no episodes of the current policy to evaluate: collect episodes with "
                f"its controller after the last iteration (episode ids >= {self.episode_mark})"
            )
        for _ in range(n):
            costs = self.path_costs(episodes)
            self.last_evaluation = costs
            if len(costs.costs) == 0:
                break  # every episode left out: nothing tells the policy apart, keep it
            mse = fit_network(
                self.net, self.fitter, costs.states, costs.costs, cfg.reinitialise, self.generator
            )
            self.iterations += 1
        self.episode_mark = int(episodes.episode.max()) + 1
        return mse

    # -- controllers and networks ---------------------------------------------------------
    def controller(self) -> DiscreteController:
        """The greedy policy of the current network (look-ahead, or greedy over Q)."""
        if self.config.mode == "rollouts":
            return GreedyQController(self.net.copy(), self.task.actions)
        return super().controller()

    def networks(self) -> dict[str, MLP]:
        return {"q": self.net} if self.config.mode == "rollouts" else {"value": self.net}

    def load_networks(self, networks: dict[str, MLP]) -> None:
        if self.config.mode == "rollouts":
            self.net = _q_network(networks, self.task)
        else:
            super().load_networks(networks)

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, MLP]) -> DiscreteController:
        """Greedy over Q for a network named ``"q"``, else look-ahead on ``"value"``."""
        if "q" in networks:
            return GreedyQController(_q_network(networks, task), task.actions)
        return super().controller_from_networks(task, networks)


def _zero_tail(states: np.ndarray) -> np.ndarray:
    return np.zeros(len(states))


def _q_network(networks: dict[str, MLP], task: Task) -> MLP:
    if "q" not in networks:
        raise KeyError(f"expected a network named 'q' (mode='rollouts'), got {sorted(networks)}")
    net = networks["q"]
    q_all_actions(net, task.observation(task.test_start_states(1)), task.actions)  # shape check
    return net


class _FirstActionThen(DiscreteController):
    """Takes the given action index in each episode's first cycle, then follows ``policy``."""

    def __init__(self, first: np.ndarray, policy: DiscreteController) -> None:
        super().__init__(policy.actions)
        self.first, self.policy = first, policy
        self.started = False

    def reset(self, n_episodes: int) -> None:
        if n_episodes != len(self.first):
            raise ValueError(f"{len(self.first)} first actions for {n_episodes} episodes")
        self.started = False
        self.policy.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.policy.select(keep)

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        if not self.started:
            self.started = True
            return self.first.copy()
        return self.policy.act_index(observations)
