"""REINFORCE (Williams 1992): a softmax policy network trained by Monte-Carlo policy gradients.

The baseline of the quadrotor altitude thesis, sect. 3.2 (Algorithm 4, CartPole-v0): a 4-10-2-2
network with ReLU hidden units and a softmax over the two actions, learning rate 0.01, discount
0.95, 2000 episodes, with and without normalising the returns (eq. 3.7), and no training on
successful episodes (those that reach the 200-step limit: with a constant reward per step they
cannot be told apart from failing ones, and "if you train on successful episodes you will
effectively unlearn the sought after behaviour").

In loopfit's convention the policy *minimises* the expected discounted cost. For
an episode s_0, a_0, c_0, ..., s_{T-1}, a_{T-1}, c_{T-1} the cost-to-go is

    G_t = sum_{k=t}^{T-1} gamma^(k-t) c'_k,   c'_k = C- (task.failure_cost) if s_{k+1} in S-,
                                              else c_k,

so a failure costs C- as it does in the dynamic-programming targets of the NFQ family, a
goal-terminal step (TG) costs its own c, and a truncated episode (time limit) ends with no
bootstrapped tail (Monte Carlo). The loss minimised over a round's episodes is

    L(theta) = sum_t G_t log pi(a_t | s_t, theta),

the negative of the thesis's eq. 3.5 with rewards turned into costs: its gradient descent makes
actions followed by high cost less likely. With ``normalise_returns`` the G_t of all steps of the
round's trained episodes are replaced by (G_t - mean) / std (the thesis, eq.
3.7), which turns a failing episode's late steps into "worse than average" and its early steps into
"better". The gamma^t factor of eq. 3.6 is left out, as in common implementations: for an avoidance
task it would weight every step of a failing episode by the same gamma^(T-1).

The network is a :class:`~loopfit.learn.network.MLP` with linear outputs (the logits), stored as
every other network (``network.safetensors``), trained on raw (unscaled) observations as in the
thesis, with Adam (or plain SGD, eq. 3.6) on a leaf copy of its flat parameters.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch
from scipy.signal import lfilter

from loopfit.control.base import DiscreteController
from loopfit.data.transitions import Transitions
from loopfit.learn.network import MLP, MLPSpec
from loopfit.learn.online import OnlineLearner
from loopfit.loop import Step
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class REINFORCEConfig:
    """Settings of REINFORCE; defaults follow the thesis, sect. 3.2.3.

    hidden, hidden_activation
        Hidden layer sizes and activation: (10, 2) ReLU gives the thesis's 4-10-2-2 network on
        the cart-pole (the outputs are one logit per action; the softmax makes them
        probabilities).
    init_range, zero_biases
        Initial weights from U[-init_range, init_range]; biases from the same or, with
        ``zero_biases``, 0 (as Keras and TensorFlow start them), so that the 2-unit ReLU layer
        does not start dead for every state.
    learning_rate
        Step size of the optimiser (the thesis: alpha = 0.01).
    optimiser
        ``"adam"`` (torch.optim.Adam) or ``"sgd"`` (plain gradient descent, the thesis, eq. 3.6).
    normalise_returns
        Normalise the costs-to-go of each round's trained steps to zero mean and unit standard
        deviation (the thesis, eq. 3.7; the red curve of its fig. 3.5).
    skip_successful
        Do not train on an episode that ran the full training length without failure (the thesis,
        sect. 3.2.3). Episodes ending at the goal (TG) are trained on.
    gamma
        Discount of the costs-to-go; ``None`` takes the task's (the thesis:
        0.95).
    """

    hidden: tuple[int, ...] = (10, 2)
    hidden_activation: str = "relu"
    init_range: float = 0.5
    zero_biases: bool = True
    learning_rate: float = 0.01
    optimiser: str = "adam"
    normalise_returns: bool = True
    skip_successful: bool = True
    gamma: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.optimiser not in ("adam", "sgd"):
            raise ValueError(f"optimiser must be 'adam' or 'sgd', got {self.optimiser!r}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate must be positive, got {self.learning_rate!r}")
        if self.gamma is not None and not 0.0 < self.gamma <= 1.0:
            raise ValueError(
                f"gamma must lie in (0, 1] (or be None: the task's), got {self.gamma!r}"
            )


def costs_to_go(transitions: Transitions, gamma: float, failure_cost: float) -> np.ndarray:
    """The discounted cost-to-go G_t (N,) of every row of whole episodes (module doc).

    Rows may come in any order; each episode's rows are ordered by ``time``. A failure's cost
    counts as ``failure_cost``; nothing is bootstrapped after an episode's last row.
    """
    cost = np.where(transitions.failure, failure_cost, transitions.cost).astype(np.float64)
    order = np.lexsort((transitions.time, transitions.episode))
    episode = transitions.episode[order]
    bounds = np.flatnonzero(np.diff(episode)) + 1
    out = np.empty(len(cost))
    for rows in np.split(order, bounds):
        # G_t = c_t + gamma G_{t+1}: a first-order filter run backwards in time
        out[rows] = lfilter([1.0], [1.0, -gamma], cost[rows][::-1])[::-1]
    return out


def successful_episodes(transitions: Transitions) -> np.ndarray:
    """Ids of the episodes that reached the time limit (truncated) without a failure."""
    ids = np.unique(transitions.episode)
    failed = np.unique(transitions.episode[transitions.failure])
    truncated = np.unique(transitions.episode[transitions.truncated])
    return np.setdiff1d(np.intersect1d(ids, truncated), failed)


def log_softmax_policy(net: MLP, observations: torch.Tensor, theta: torch.Tensor) -> torch.Tensor:
    """log pi(. | o) (B, K): the log-softmax of the network's logits (differentiable)."""
    return torch.log_softmax(net.forward(observations, theta), dim=1)


class SoftmaxPolicy(DiscreteController):
    """Acts on the softmax of a policy network's logits.

    With a Generator it samples a_k with probability pi(a_k | o) (REINFORCE's exploration);
    without one it picks the most probable action (the greedy policy; ties: lowest index).
    """

    def __init__(
        self, net: MLP, actions: np.ndarray, rng: np.random.Generator | None = None
    ) -> None:
        super().__init__(actions)
        if net.spec.outputs != len(self.actions):
            raise ValueError(
                f"the policy network has {net.spec.outputs} outputs for {len(self.actions)} actions"
            )
        self.net, self.rng = net, rng

    def probabilities(self, observations: np.ndarray) -> np.ndarray:
        """pi(a_k | o) for every action, shape (B, K)."""
        logits = self.net.predict(observations).astype(np.float64)
        z = np.exp(logits - logits.max(axis=1, keepdims=True))
        return z / z.sum(axis=1, keepdims=True)

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        if self.rng is None:
            return self.net.predict(observations).argmax(axis=1)
        cumulative = np.cumsum(self.probabilities(observations), axis=1)
        u = self.rng.random((len(cumulative), 1))
        return np.minimum((cumulative < u).sum(axis=1), len(self.actions) - 1)


class REINFORCE(OnlineLearner):
    """REINFORCE with a softmax policy network (module doc), learning once per round.

    :meth:`observe` only notes which episodes ran; :meth:`iterate` takes those episodes (all
    of them whole) from the stored transitions, drops the successful ones if so configured,
    and takes ``n`` optimiser steps on their loss (``LearnConfig.iterations_per_episode``;
    1 is the thesis's one update per episode). Called without :meth:`observe` (on stored data)
    it trains on the episodes after the last one it trained on.

    Exploration is the policy's own sampling: ``exploring_controller`` ignores its
    ``exploration`` argument (``LearnConfig.epsilon``). Episodes of a prior controller are
    trained on like the policy's own (their actions are then not drawn from pi).
    """

    name = "reinforce"

    def __init__(self, task: Task, config: REINFORCEConfig | None = None, seed: int = 0) -> None:
        self.config = cfg = config or REINFORCEConfig()
        self.task = task if cfg.gamma is None else dataclasses.replace(task, gamma=cfg.gamma)
        obs_dim = task.observation(task.test_start_states(1)).shape[1]
        self.spec = MLPSpec(
            inputs=obs_dim,
            hidden=cfg.hidden,
            outputs=task.n_actions,
            hidden_activation=cfg.hidden_activation,  # type: ignore[arg-type]
            output_activation="linear",
            init_range=cfg.init_range,
        )
        self.generator = torch.Generator().manual_seed(int(seed))
        self.net = MLP(self.spec, self.generator)
        if cfg.zero_biases:
            with torch.no_grad():
                for _, bias in self.net.layers():
                    bias.zero_()
        self._new_optimiser()
        self.iterations = 0  # optimiser steps taken
        self.episodes = 0  # episodes trained on or skipped
        self._observed: set[int] = set()
        self._last_episode = -1

    def _new_optimiser(self) -> None:
        """A leaf copy of the network's parameters and a fresh optimiser on it."""
        self.theta = self.net.theta.detach().clone().requires_grad_()
        if self.config.optimiser == "adam":
            self.optimiser: torch.optim.Optimizer = torch.optim.Adam(
                [self.theta], lr=self.config.learning_rate
            )
        else:
            self.optimiser = torch.optim.SGD([self.theta], lr=self.config.learning_rate)

    # -- the loss -------------------------------------------------------------------------
    def trained_rows(self, transitions: Transitions) -> np.ndarray:
        """Boolean mask of the rows that are trained on (successful episodes left out)."""
        if not self.config.skip_successful:
            return np.ones(len(transitions), bool)
        return ~np.isin(transitions.episode, successful_episodes(transitions))

    def weights(self, transitions: Transitions) -> np.ndarray:
        """The weight G_t (normalised if configured) of every row of whole episodes."""
        G = costs_to_go(transitions, self.task.gamma, self.task.failure_cost)
        if self.config.normalise_returns and len(G):
            G = (G - G.mean()) / max(float(G.std()), 1e-8)
        return G

    def loss(self, transitions: Transitions) -> torch.Tensor:
        """L = sum_t G_t log pi(a_t | s_t) over ``transitions`` (whole, trained episodes)."""
        index = transitions.action_index
        if np.any(index < 0):
            raise ValueError(
                "REINFORCE needs every transition's action in the task's action set "
                "(action_index -1 found)"
            )
        obs = torch.as_tensor(self.task.observation(transitions.state), dtype=torch.float32)
        log_pi = log_softmax_policy(self.net, obs, self.theta)
        chosen = log_pi[torch.arange(len(index)), torch.as_tensor(index)]
        G = torch.as_tensor(self.weights(transitions), dtype=torch.float32)
        return (G * chosen).sum()

    # -- learning -------------------------------------------------------------------------
    def observe(self, step: Step) -> None:
        """Note the running episodes; the update waits for their end (:meth:`iterate`)."""
        self._observed.update(int(e) for e in step.episode)

    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Take ``n`` policy-gradient steps on the round's new episodes; returns the last loss.

        0.0 when every new episode was successful and skipped (no step is taken).
        """
        if self._observed:
            new = np.isin(transitions.episode, np.fromiter(self._observed, np.int64))
        else:
            new = transitions.episode > self._last_episode
        self._observed = set()
        if not new.any():
            return 0.0
        batch = transitions.select(new)
        self._last_episode = max(self._last_episode, int(batch.episode.max()))
        self.episodes += batch.n_episodes
        batch = batch.select(self.trained_rows(batch))
        if len(batch) == 0:
            return 0.0
        value = 0.0
        for _ in range(n):
            self.optimiser.zero_grad()
            loss = self.loss(batch)
            loss.backward()
            self.optimiser.step()
            value = float(loss.detach())
            self.iterations += 1
        with torch.no_grad():
            self.net.theta.copy_(self.theta)
        return value

    # -- acting and storage ---------------------------------------------------------------
    def controller(self) -> SoftmaxPolicy:
        """The greedy policy (most probable action) of a snapshot of the network."""
        return SoftmaxPolicy(self.net.copy(), self.task.actions)

    def exploring_controller(self, exploration: float, rng: np.random.Generator) -> SoftmaxPolicy:
        """Samples actions from the softmax policy with ``rng`` (``exploration`` is unused)."""
        return SoftmaxPolicy(self.net.copy(), self.task.actions, rng)

    def networks(self) -> dict[str, MLP]:
        return {"policy": self.net}

    def load_networks(self, networks: dict[str, MLP]) -> None:
        """Continue from a stored policy network (the optimiser's moments start afresh)."""
        self.net = networks["policy"]
        self._new_optimiser()

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, MLP]) -> SoftmaxPolicy:
        return SoftmaxPolicy(networks["policy"], task.actions)
