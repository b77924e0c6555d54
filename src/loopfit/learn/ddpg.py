"""DDPG: Deep Deterministic Policy Gradient (Lillicrap et al. 2016), with costs, online.

Lillicrap, T. P., Hunt, J. J., Pritzel, A., Heess, N., Erez, T., Tassa, Y., Silver, D. & Wierstra,
D. (2016), "Continuous control with deep reinforcement learning", ICLR, arXiv:1509.02971 (algorithm
1; hyper-parameters in sect. 7); the quadrotor altitude thesis, sect. 3.3 (Pendulum-v0) and sect.
4.3.1 (quadrotor altitude, "precision training"). DDPG learns the same two networks as NFQCA
(:mod:`loopfit.learn.nfqca`), but online, with stochastic gradients:

* the critic Q(o, a), an MLP (ReLU hidden units, linear output) estimating the expected
  discounted *cost* of applying the plant input a in observation o and following the actor;
  o and a are concatenated at the input (Lillicrap et al. feed a into the second layer);
* the actor mu(o), an MLP (ReLU hidden units, tanh outputs) mapped affinely onto the box of
  admissible inputs (``task.input_bounds``, :class:`~loopfit.learn.nfqca.BoundedMap`), which
  *minimises* the critic;
* slowly tracking target copies Q' and mu' of both, theta' <- tau theta + (1 - tau) theta'.

Every control cycle of an exploring episode (:meth:`DDPG.observe`) stores the transitions in
a replay buffer and, once the buffer holds ``warmup_steps`` transitions, takes
``updates_per_step`` gradient steps per stored transition, each on a minibatch drawn uniformly
from the buffer:

1. targets y by loopfit's rules (:func:`~loopfit.learn.base.bootstrapped_targets`): failure ->
   the task's failure cost C-; goal-terminal (TG) -> c; otherwise, time-limit truncations
   included -> c + gamma Q'(s', mu'(s'));
2. one Adam step on the critic's mean squared error (1/N) sum (y_i - Q(o_i, a_i))^2, with an
   optional L2 penalty on the critic's parameters (Adam's ``weight_decay``);
3. one Adam step on the actor's loss (1/N) sum Q(o_i, mu(o_i)), the deterministic policy
   gradient dQ/da dmu/dtheta (Silver et al. 2014) flowing through the fixed critic;
4. soft updates of both target networks (:func:`soft_update_`).

Exploration adds an Ornstein-Uhlenbeck (or Gaussian) process (:mod:`loopfit.learn.noise`), in
units of the half-range of the input bounds, to the actor's output and clips to the bounds.

*Precision training* (the thesis, sect. 4.3.1): once triggered, exploration stops
(the exploring controller is the greedy actor), :meth:`DDPG.observe` stores nothing and takes no
steps, and every :meth:`DDPG.iterate` call (once per collection round of
:func:`loopfit.experiment.learn`, before its evaluation) runs ``precision_steps`` gradient steps per
iteration on the replay buffer. The thesis entered it by hand when the evaluation return was high
enough; here it is entered after ``precision_after_episodes`` episodes, or when the learner's own
evaluation of its greedy actor on the task's test set (the same set and rollout as learn()'s
evaluation, run by :meth:`DDPG.iterate` after each round until the level is reached) has a mean
episode cost (:attr:`Evaluation.mean_cost`, the sum of immediate costs per test episode) at or below
``precision_cost``, or by calling :meth:`DDPG.enter_precision_training`. It does not stop learn()
from running its episodes: they run greedily and are still written to the run's transitions.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import get_args

import numpy as np
import torch

from loopfit.control.base import Controller
from loopfit.data.transitions import Transitions
from loopfit.learn.base import bootstrapped_targets
from loopfit.learn.models import Model
from loopfit.learn.network import MLP, Activation, MLPSpec
from loopfit.learn.nfqca import BoundedMap, PolicyController, action_bounds, critic_values
from loopfit.learn.noise import NoiseConfig, NoiseProcess
from loopfit.learn.online import OnlineLearner
from loopfit.loop import Step
from loopfit.metrics import evaluate
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class DDPGConfig:
    """Settings of DDPG; defaults after Lillicrap et al. (2016) sect. 7 and the thesis, sect. 3.3.3.

    actor_hidden, critic_hidden
        Hidden layer sizes (400, 300) of mu(o) and Q(o, a).
    hidden_activation
        Activation of the hidden units of both networks (ReLU).
    actor_lr, critic_lr
        Adam learning rates, 1e-4 and 1e-3.
    critic_weight_decay
        L2 penalty on the critic's parameters (weights and biases), as Adam's ``weight_decay``:
        the thesis uses 1e-3 on the pendulum (Lillicrap et al.: 1e-2) and drops
        it for the quadrotor, whose gamma 0.99999 allows values up to c_max / (1 - gamma); 0 is off.
    batch_size
        Minibatch size of every gradient step (64).
    tau
        Soft target update rate, theta' <- tau theta + (1 - tau) theta' (0.001).
    gamma
        Discount factor; ``None`` keeps the task's (the thesis: 0.99, better
        0.999 on the pendulum).
    buffer_size
        Replay buffer capacity in transitions (1e6); the oldest are overwritten.
    warmup_steps
        Transitions stored before the first gradient step (at least ``batch_size``; ours: the
        input scaling below needs more than one minibatch to be representative).
    updates_per_step
        Gradient steps per stored transition (1, as algorithm 1; with B episodes running at
        once B times that per control cycle); 0 learns only in precision training.
    final_init
        Output layers start from U[-final_init, final_init] (3e-3), hidden layers from
        U[-1/sqrt(f), 1/sqrt(f)] with f the layer's fan-in (Lillicrap et al. sect. 7).
    normalise_inputs
        When learning starts, set both networks' input scaling to the mean and standard deviation
        of the buffer's observations (and the critic's of its inputs too), as loopfit's other
        learners do (Lillicrap et al. use batch normalisation for this). The actor that explored
        during the warm-up is then re-read on normalised inputs.
    noise
        Exploration noise (:class:`~loopfit.learn.noise.NoiseConfig`), in units of the half-range
        (high - low) / 2 of the input bounds: OU with theta 0.15, sigma 0.2, dt the task's cycle.
    precision_after_episodes, precision_cost, precision_steps
        Precision training (module docstring): entered after this many episodes, or when the greedy
        actor's mean test-episode cost is at or below ``precision_cost`` (``None``: never); then
        ``precision_steps`` (10, the thesis) gradient steps per iteration,
        between evaluations.
    """

    actor_hidden: tuple[int, ...] = (400, 300)
    critic_hidden: tuple[int, ...] = (400, 300)
    hidden_activation: str = "relu"
    actor_lr: float = 1e-4
    critic_lr: float = 1e-3
    critic_weight_decay: float = 1e-3
    batch_size: int = 64
    tau: float = 1e-3
    gamma: float | None = None
    buffer_size: int = 1_000_000
    warmup_steps: int = 1000
    updates_per_step: int = 1
    final_init: float = 3e-3
    normalise_inputs: bool = True
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    precision_after_episodes: int | None = None
    precision_cost: float | None = None
    precision_steps: int = 10

    def __post_init__(self) -> None:
        for label in ("actor_hidden", "critic_hidden"):
            sizes = getattr(self, label)
            if isinstance(sizes, int | np.integer):
                sizes = (sizes,)
            sizes = tuple(sizes)
            if not sizes or not all(_is_int(h) and h >= 1 for h in sizes):
                raise ValueError(
                    f"{label} must be a non-empty sequence of integers >= 1, got {sizes!r}"
                )
            object.__setattr__(self, label, tuple(int(h) for h in sizes))
        if self.hidden_activation not in get_args(Activation):
            raise ValueError(
                f"hidden_activation must be one of {', '.join(get_args(Activation))}, "
                f"got {self.hidden_activation!r}"
            )
        for label in ("actor_lr", "critic_lr", "final_init"):
            value = getattr(self, label)
            if not (_is_number(value) and value > 0):
                raise ValueError(f"{label} must be a positive number, got {value!r}")
        if not (_is_number(self.critic_weight_decay) and self.critic_weight_decay >= 0):
            raise ValueError(
                f"critic_weight_decay must be a number >= 0 (0: off), "
                f"got {self.critic_weight_decay!r}"
            )
        if not (_is_number(self.tau) and 0 < self.tau <= 1):
            raise ValueError(f"tau must lie in (0, 1], got {self.tau!r}")
        if self.gamma is not None and not (_is_number(self.gamma) and 0 < self.gamma <= 1):
            raise ValueError(
                f"gamma must lie in (0, 1] or be None (the task's), got {self.gamma!r}"
            )
        for label, low in (
            ("batch_size", 1),
            ("buffer_size", 1),
            ("warmup_steps", 0),
            ("updates_per_step", 0),
            ("precision_steps", 1),
        ):
            value = getattr(self, label)
            if not (_is_int(value) and value >= low):
                raise ValueError(f"{label} must be an integer >= {low}, got {value!r}")
        if self.buffer_size < self.batch_size:
            raise ValueError(
                f"buffer_size ({self.buffer_size}) must hold at least one minibatch "
                f"(batch_size {self.batch_size})"
            )
        if not isinstance(self.noise, NoiseConfig):
            raise ValueError(f"noise must be a NoiseConfig, got {type(self.noise).__name__}")
        episodes = self.precision_after_episodes
        if episodes is not None and not (_is_int(episodes) and episodes >= 0):
            raise ValueError(
                f"precision_after_episodes must be an integer >= 0 or None, got {episodes!r}"
            )
        if self.precision_cost is not None and not _is_number(self.precision_cost):
            raise ValueError(
                f"precision_cost must be a number (a mean test-episode cost) or None, "
                f"got {self.precision_cost!r}"
            )


def _is_int(value: object) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def _is_number(value: object) -> bool:
    return (
        isinstance(value, int | float | np.number)
        and not isinstance(value, bool)
        and math.isfinite(value)  # type: ignore[arg-type]
    )


# -- the replay buffer ----------------------------------------------------------------------
@dataclass(frozen=True)
class ReplayBatch:
    """A minibatch of stored transitions (N rows each).

    ``cost``, ``failure`` and ``terminal`` are what :func:`bootstrapped_targets` reads of a
    :class:`~loopfit.data.transitions.Transitions`; a truncated transition is neither terminal
    nor a failure (it bootstraps), so truncation needs no column of its own.
    """

    observation: np.ndarray  # (N, d) float32
    action: np.ndarray  # (N, m) float32, the plant inputs applied
    cost: np.ndarray  # (N,) float64
    next_observation: np.ndarray  # (N, d) float32
    failure: np.ndarray  # (N,) bool
    terminal: np.ndarray  # (N,) bool

    def __len__(self) -> int:
        return len(self.cost)


class ReplayBuffer:
    """A ring buffer of ``capacity`` transitions in preallocated numpy arrays.

    Rows are written in order; once full, each new row overwrites the oldest one. ``size`` is
    the number of rows held, ``added`` the number ever added.
    """

    def __init__(self, capacity: int, obs_dim: int, action_dim: int) -> None:
        if capacity < 1:
            raise ValueError(f"the replay buffer needs a capacity >= 1, got {capacity!r}")
        self.capacity = int(capacity)
        self.observation = np.zeros((capacity, obs_dim), np.float32)
        self.action = np.zeros((capacity, action_dim), np.float32)
        self.cost = np.zeros(capacity, np.float64)
        self.next_observation = np.zeros((capacity, obs_dim), np.float32)
        self.failure = np.zeros(capacity, bool)
        self.terminal = np.zeros(capacity, bool)
        self.size = 0
        self.added = 0

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        observation: np.ndarray,
        action: np.ndarray,
        cost: np.ndarray,
        next_observation: np.ndarray,
        failure: np.ndarray,
        terminal: np.ndarray,
    ) -> None:
        """Store B transitions (B rows of each argument), overwriting the oldest when full."""
        columns = (observation, action, cost, next_observation, failure, terminal)
        n = len(cost)
        start = self.added
        if n > self.capacity:  # only the newest capacity rows can be kept
            columns = tuple(c[n - self.capacity :] for c in columns)
            start, n = start + n - self.capacity, self.capacity
        rows = (start + np.arange(n)) % self.capacity
        for name, value in zip(
            ("observation", "action", "cost", "next_observation", "failure", "terminal"),
            columns,
            strict=True,
        ):
            target = getattr(self, name)
            target[rows] = np.asarray(value).reshape((n, *target.shape[1:]))
        self.added += len(cost)
        self.size = min(self.size + len(cost), self.capacity)

    def sample(self, rng: np.random.Generator, n: int) -> ReplayBatch:
        """``n`` rows drawn uniformly with replacement from the stored ones."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return self.rows(rng.integers(0, self.size, size=n))

    def rows(self, index: np.ndarray) -> ReplayBatch:
        """The stored rows ``index`` (positions in the arrays) as a batch."""
        return ReplayBatch(
            self.observation[index],
            self.action[index],
            self.cost[index],
            self.next_observation[index],
            self.failure[index],
            self.terminal[index],
        )


# -- networks ---------------------------------------------------------------------------------
def soft_update_(target: MLP, source: MLP, tau: float) -> None:
    """theta' <- tau theta + (1 - tau) theta' in place (Lillicrap et al. 2016, algorithm 1).

    ``target`` and ``source`` must have the same spec and the same input scaling (the target
    tracks the parameters, not the scaling).
    """
    if target.spec != source.spec:
        raise ValueError(
            f"a target network {target.spec.topology} must match its source {source.spec.topology}"
        )
    if not (
        torch.equal(target.input_mean, source.input_mean)
        and torch.equal(target.input_std, source.input_std)
    ):
        raise ValueError("a target network must use its source's input scaling")
    with torch.no_grad():
        target.theta.lerp_(source.theta, float(tau))


def fan_in_init_(net: MLP, generator: torch.Generator, final_range: float) -> None:
    """Lillicrap et al.'s initialisation, in place: hidden layers' weights and biases from
    U[-1/sqrt(f), 1/sqrt(f)] (f: the layer's fan-in), the output layer's from
    U[-final_range, final_range], so that the first outputs are near zero."""
    layers = net.layers()
    with torch.no_grad():
        for i, (W, b) in enumerate(layers):
            r = final_range if i == len(layers) - 1 else 1.0 / math.sqrt(W.shape[1])
            for p in (W, b):
                p.copy_((torch.rand(p.shape, generator=generator) * 2 - 1) * r)


# -- the exploring controller -----------------------------------------------------------------
class NoisyPolicy(Controller):
    """u = clip(policy(o) + n * (high - low) / 2, low, high), n from a noise process per episode.

    The noise process keeps one state per running episode: :meth:`reset` (called by
    :func:`loopfit.loop.run_episodes` at the start) restarts it, :meth:`select` drops the
    ended episodes.
    """

    def __init__(self, policy: PolicyController, noise: NoiseProcess) -> None:
        if noise.dim != len(policy.low):
            raise ValueError(
                f"the noise has {noise.dim} component(s) for {len(policy.low)} plant input(s)"
            )
        self.policy, self.noise = policy, noise
        self.half_range = (policy.high - policy.low) / 2

    def reset(self, n_episodes: int) -> None:
        self.policy.reset(n_episodes)
        self.noise.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.policy.select(keep)
        self.noise.select(keep)

    def act(self, observations: np.ndarray) -> np.ndarray:
        u = self.policy.act(observations)
        u = u + self.noise.sample(len(u)) * self.half_range
        return np.clip(u, self.policy.low, self.policy.high)


# -- the learner ------------------------------------------------------------------------------
class DDPG(OnlineLearner):
    """DDPG on a task with continuous plant inputs in a box (see the module docstring).

    It ignores ``LearnConfig.epsilon``: its exploration is ``config.noise``.
    """

    name = "ddpg"
    continuous_actions = True

    def __init__(self, task: Task, config: DDPGConfig | None = None, seed: int = 0) -> None:
        self.config = cfg = config or DDPGConfig()
        self.task = task if cfg.gamma is None else dataclasses.replace(task, gamma=cfg.gamma)
        self.low, self.high = action_bounds(task)
        self._map = BoundedMap(self.low, self.high)
        self.obs_dim = task.observation(task.test_start_states(1)).shape[1]
        self.action_dim = task.plant.input_dim
        activation = cfg.hidden_activation
        self.actor_spec = MLPSpec(
            inputs=self.obs_dim,
            hidden=cfg.actor_hidden,
            outputs=self.action_dim,
            hidden_activation=activation,  # type: ignore[arg-type]
            output_activation="tanh",
        )
        self.critic_spec = MLPSpec(
            inputs=self.obs_dim + self.action_dim,
            hidden=cfg.critic_hidden,
            outputs=1,
            hidden_activation=activation,  # type: ignore[arg-type]
            output_activation="linear",
        )
        self.generator = torch.Generator().manual_seed(int(seed))
        self.rng = np.random.default_rng(seed)  # minibatches
        self.actor, self.critic = MLP(self.actor_spec), MLP(self.critic_spec)
        fan_in_init_(self.actor, self.generator, cfg.final_init)
        fan_in_init_(self.critic, self.generator, cfg.final_init)
        self.target_actor, self.target_critic = self.actor.copy(), self.critic.copy()
        self._make_optimisers()
        self.buffer = ReplayBuffer(cfg.buffer_size, self.obs_dim, self.action_dim)
        self.learning = False  # set once the warm-up is over
        self._scale_inputs = cfg.normalise_inputs  # done once, when learning starts
        self.precision = False
        self.iterations = 0
        self.updates = 0
        self.episodes_seen = 0
        self.last_critic_loss = float("nan")
        self.last_actor_value = float("nan")

    def _make_optimisers(self) -> None:
        cfg = self.config
        # Parameters sharing storage with the MLPs' flat theta: the MLPs stay plain tensors
        self._actor_param = torch.nn.Parameter(self.actor.theta)
        self._critic_param = torch.nn.Parameter(self.critic.theta)
        self.actor_optimiser = torch.optim.Adam([self._actor_param], lr=cfg.actor_lr)
        self.critic_optimiser = torch.optim.Adam(
            [self._critic_param], lr=cfg.critic_lr, weight_decay=cfg.critic_weight_decay
        )

    # -- evaluating the networks --------------------------------------------------------------
    def policy(self, observations: np.ndarray) -> np.ndarray:
        """mu(o): plant inputs (B, m) of the current actor, inside the bounds."""
        return self._map.inputs(self.actor.predict(observations))

    def q_values(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Q(o, a) (B,): the critic's expected discounted cost of inputs (B, m) in (B, d)."""
        return critic_values(self.critic, observations, actions)

    def critic_targets(self, batch: ReplayBatch) -> np.ndarray:
        """Targets y (N,) of the target networks: C- / c / c + gamma Q'(s', mu'(s'))."""
        next_obs = torch.from_numpy(batch.next_observation)
        with torch.no_grad():
            next_u = self._map.inputs_t(self.target_actor.forward(next_obs))
            next_q = self.target_critic.forward(torch.cat([next_obs, next_u], 1))[:, 0]
        # bootstrapped_targets reads only cost, terminal and failure of its transitions
        return bootstrapped_targets(self.task, batch, next_q.numpy())  # type: ignore[arg-type]

    # -- learning -----------------------------------------------------------------------------
    def update(self) -> float:
        """One DDPG gradient step on a minibatch from the buffer; returns the critic's MSE."""
        cfg = self.config
        batch = self.buffer.sample(self.rng, cfg.batch_size)
        obs, action = torch.from_numpy(batch.observation), torch.from_numpy(batch.action)
        targets = torch.as_tensor(self.critic_targets(batch), dtype=torch.float32)

        self.critic_optimiser.zero_grad(set_to_none=False)
        q = self.critic.forward(torch.cat([obs, action], 1), self._critic_param)[:, 0]
        critic_loss = (q - targets).square().mean()
        critic_loss.backward()
        self.critic_optimiser.step()

        self.actor_optimiser.zero_grad(set_to_none=False)
        u = self._map.inputs_t(self.actor.forward(obs, self._actor_param))
        value = self.critic.forward(torch.cat([obs, u], 1))[:, 0].mean()  # critic fixed
        value.backward()
        self.actor_optimiser.step()

        soft_update_(self.target_critic, self.critic, cfg.tau)
        soft_update_(self.target_actor, self.actor, cfg.tau)
        self.updates += 1
        self.last_critic_loss = float(critic_loss.detach())
        self.last_actor_value = float(value.detach())
        return self.last_critic_loss

    def _start_learning(self) -> None:
        """After the warm-up: input scaling from the buffer, targets = copies (module doc)."""
        if self._scale_inputs:
            n = len(self.buffer)
            obs = self.buffer.observation[:n].astype(np.float64)
            inputs = np.concatenate([obs, self.buffer.action[:n]], 1)
            self.actor.set_input_scaling(obs.mean(0), obs.std(0), keep_function=False)
            self.critic.set_input_scaling(inputs.mean(0), inputs.std(0), keep_function=False)
            self.target_actor, self.target_critic = self.actor.copy(), self.critic.copy()
            self._scale_inputs = False
        self.learning = True

    def observe(self, step: Step) -> None:
        """Store the cycle's transitions and take the gradient steps (nothing in precision
        training)."""
        self.episodes_seen = max(self.episodes_seen, int(np.max(step.episode)) + 1)
        if self.precision:
            return
        self.buffer.add(
            step.observation,
            step.action,
            step.cost,
            step.next_observation,
            step.failure,
            step.terminal,
        )
        cfg = self.config
        if not self.learning and len(self.buffer) >= max(cfg.warmup_steps, cfg.batch_size):
            self._start_learning()
        if self.learning:
            for _ in range(cfg.updates_per_step * len(step.cost)):
                self.update()

    def enter_precision_training(self) -> None:
        """Stop exploring and storing; from now on :meth:`iterate` trains from the buffer."""
        self.precision = True

    def precision_due(self) -> bool:
        """Whether the configured trigger of precision training has been reached (module doc)."""
        cfg = self.config
        episodes = cfg.precision_after_episodes
        if episodes is not None and self.episodes_seen >= episodes:
            return True
        if cfg.precision_cost is not None and self.learning:
            return evaluate(self.task, self.controller()).mean_cost <= cfg.precision_cost
        return False

    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Once per collection round: enter precision training when due, and in precision
        training run ``precision_steps`` gradient steps per iteration (``n`` iterations) on the
        replay buffer. Outside it the learning happens in :meth:`observe`; ``transitions`` (all
        the run's) are not used. Returns the last critic MSE (NaN before the first step)."""
        if not self.precision and self.precision_due():
            self.enter_precision_training()
        if self.precision and len(self.buffer) >= self.config.batch_size:
            if not self.learning:
                self._start_learning()
            for _ in range(self.config.precision_steps * n):
                self.update()
        self.iterations += n
        return self.last_critic_loss

    # -- controllers ----------------------------------------------------------------------------
    def controller(self) -> PolicyController:
        """The deterministic policy of the current actor (a snapshot: later learning leaves it)."""
        return PolicyController(self.actor.copy(), self.low, self.high)

    def exploring_controller(
        self, exploration: float | None = None, rng: np.random.Generator | None = None
    ) -> Controller:
        """The *live* actor (it learns during the episode) plus ``config.noise`` scaled by the
        half input range, clipped to the bounds; the greedy policy in precision training.

        ``exploration`` is ignored (DDPG's noise is its own setting); ``rng`` draws the noise.
        """
        if exploration:
            warnings.warn(
                "DDPG ignores the exploration strength (LearnConfig.epsilon / --epsilon); "
                "set its noise with the `noise` option (e.g. --set noise.sigma=0.3)",
                stacklevel=2,
            )
        if self.precision:
            return self.controller()
        if rng is None:
            raise ValueError("an exploring controller needs a Generator (rng) for its noise")
        noise = self.config.noise.make(self.action_dim, rng, self.task.plant.dt_s)
        return NoisyPolicy(PolicyController(self.actor, self.low, self.high), noise)

    # -- storage ----------------------------------------------------------------------------------
    def networks(self) -> dict[str, Model]:
        """Actor (the main network: the controller), critic and their targets."""
        return {
            "actor": self.actor,
            "critic": self.critic,
            "target_actor": self.target_actor,
            "target_critic": self.target_critic,
        }

    def load_networks(self, networks: dict[str, Model]) -> None:
        """Continue from stored networks (targets default to copies); the replay buffer and the
        Adam moments are not stored, so a resumed run warms up its buffer again."""
        specs = {"actor": self.actor_spec, "critic": self.critic_spec}
        specs |= {"target_actor": self.actor_spec, "target_critic": self.critic_spec}
        loaded: dict[str, MLP] = {}
        for key, spec in specs.items():
            net = networks.get(key)
            if net is None and key.startswith("target_"):
                net = loaded[key.removeprefix("target_")].copy()
            if not isinstance(net, MLP):
                raise ValueError(f"DDPG needs a {key!r} network, got {sorted(networks)}")
            if net.spec != spec:
                raise ValueError(
                    f"the stored {key} network {net.spec.topology} does not match "
                    f"this learner's {spec.topology} ({spec})"
                )
            loaded[key] = net
        self.actor, self.critic = loaded["actor"], loaded["critic"]
        self.target_actor, self.target_critic = loaded["target_actor"], loaded["target_critic"]
        self._make_optimisers()
        self.learning = False  # warm up the (empty) buffer again
        self._scale_inputs = False  # the stored networks keep their input scaling

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, Model]) -> PolicyController:
        actor = networks.get("actor")
        if not isinstance(actor, MLP):
            raise ValueError(f"a DDPG controller needs an 'actor' network, got {sorted(networks)}")
        return PolicyController(actor, *action_bounds(task))
