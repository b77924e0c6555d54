"""NFQCA: Neural Fitted Q Iteration with Continuous Actions (Hafner & Riedmiller 2011).

R. Hafner, M. Riedmiller, "Reinforcement learning in feedback control", Machine Learning 84:
137-169, 2011; Riedmiller, Neural RL for Control (lecture slides) applies it to the magnetic
levitation and the double cart-pole. NFQCA keeps NFQ's batch scheme (Riedmiller et al. 2009,
sect. 3.2, fig. 2) with two networks:

* the critic Q(o, a), an MLP with the continuous plant input as an input and a sigmoid output
  (path costs lie in [0, C-]);
* the actor pi(o), an MLP whose tanh outputs are mapped affinely onto the admissible inputs
  (``task.input_bounds``; without them the span of the action set).

One iteration on transitions (s, a, s') with immediate cost c:

1. critic targets by NFQ's rules with the actor in place of the minimum over actions:
   failure -> C-; goal-terminal under TG -> c; otherwise (NoTG steps, truncations)
   -> c + gamma * Q(s', pi(s'));
2. the critic is fitted to them by full-batch Rprop (:class:`RpropFitter`), inputs normalised
   from the data;
3. the actor is fitted with the critic frozen: full-batch Rprop on pi's parameters minimising
   the mean of Q(s, pi(s)), the gradient flowing through the critic's action input.

Options as in NFQ: hint-to-goal (hint states with a grid of actions across the input bounds),
Qmin, clipping targets. Exploration: Gaussian noise on the actor's output, clipped to the
bounds, or uniform random inputs with probability epsilon (the slides' epsilon-greedy 0.15).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import get_args

import numpy as np
import torch

from loopfit.control.base import Controller
from loopfit.data.transitions import Transitions
from loopfit.learn.base import (
    BatchLearner,
    bootstrapped_targets,
    collapsed_share,
    hint_patterns,
)
from loopfit.learn.fitting import RpropConfig, RpropFitter
from loopfit.learn.network import MLP, Activation, MLPSpec
from loopfit.progress import track
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class NFQCAConfig:
    """Settings of :class:`NFQCA`; defaults after Hafner & Riedmiller 2011.

    critic_hidden, actor_hidden
        Hidden layer sizes of Q(o, a) and pi(o); (20, 20) each. (The slides use a 5-15-20-1
        critic and a 4-15-1 actor on the maglev.) An empty ``actor_hidden`` makes the actor
        a saturated linear state feedback, pi(o) = tanh(W o + b) scaled to the input bounds
        (the structure of a saturated LQR, its gains chosen by the critic).
    hidden_activation
        Activation of the hidden units of both networks (sigmoid, as in NFQ).
    critic_rprop, actor_rprop
        Full-batch Rprop settings and epochs per iteration: 300 for the critic, 100 for the
        actor. The actor has no compiled kernel of its own: its ``kernel="compiled"`` has
        trials in lockstep fit their actors as one computation (:func:`fit_actors`, equal
        to their fits alone to float32 rounding); the default fits each alone, so a lockstep
        trial equals its run alone to the bit.
    hint_to_goal_repeat
        Repeats of each hint pattern with target 0 (NFQ 2005: 100); 0, the default, switches
        hint-to-goal off (a tanh^2 cost is zero only at the set-point).
    hint_actions
        Hint actions per input dimension, evenly over the input bounds with the end points;
        ``hint_actions ** m`` grid points for m inputs.
    qmin
        Subtract the smallest target of the pattern set from all targets (Qmin, against the
        drift of Q under NoTG).
    clip_targets
        Clip targets to [0, failure cost], the range of a sigmoid output.
    init_range
        Initial weights of both networks from U[-init_range, init_range] (NFQ 2005: 0.5).
    saturation_penalty, saturation_limit
        The actor's loss gains ``saturation_penalty * mean(max(abs(z) - artanh(limit), 0)^2)``
        over its output pre-activations z, keeping abs(tanh(z)) near ``saturation_limit``
        (0.99: 99.5 % of the input range reachable) or below; 0 turns it off. loopfit's
        addition, not in Hafner & Riedmiller 2011.
    action_penalty
        The actor's loss gains ``action_penalty * mean(y^2)`` over its outputs y = tanh(z) in
        [-1, 1], the distance of its inputs from the centre of the input box in half-ranges: a
        known, noise-free pull towards the centre (behind an integrating input: towards no
        change of the input) where the critic is too flat to tell the actions apart; 0, the
        default, turns it off. loopfit's addition, not in Hafner & Riedmiller 2011.
    smoothness_penalty, smoothness_std
        The actor's loss gains ``smoothness_penalty * mean(|y(z) - y(z + e)|^2)`` with e drawn
        from N(0, smoothness_std^2) per observation and fit, in the actor's normalised input
        units (standard deviations of the fitted observations): the spatial smoothness term of
        CAPS (Mysore, Mabsout, Mancuso & Saenko 2021, "Regularizing action policies for smooth
        control with reinforcement learning", ICRA, eq. 4), which keeps the actor from growing
        steep where the critic's fit errors would make it switch; 0, the default, turns it off.
    exploration
        Default exploration of :meth:`NFQCA.exploring_controller`: the Gaussian noise's
        standard deviation as a fraction of the input half-range (high - low) / 2, or the
        probability of a uniform input; 0 is greedy.
    exploration_noise
        ``"gaussian"`` (noise on the policy output) or ``"uniform"`` (with probability
        ``exploration`` a uniform input from the bounds: the slides' epsilon-greedy, 0.15).
    reinitialise
        Fresh critic weights before every critic fit (NFQ's ``reinitialise``); the actor is
        always kept, its fit starts from the current policy. Off by default (the setting of the
        recorded online benchmarks); on is the setting for offline fitting.

    Why the saturation guard and fresh critic weights: docs/design-notes.md.
    """

    critic_hidden: tuple[int, ...] = (20, 20)
    actor_hidden: tuple[int, ...] = (20, 20)
    hidden_activation: str = "sigmoid"
    critic_rprop: RpropConfig = field(default_factory=RpropConfig)
    actor_rprop: RpropConfig = field(default_factory=lambda: RpropConfig(epochs=100))
    hint_to_goal_repeat: int = 0
    hint_actions: int = 5
    qmin: bool = False
    clip_targets: bool = False
    init_range: float = 0.5
    saturation_penalty: float = 0.1
    saturation_limit: float = 0.99
    action_penalty: float = 0.0
    smoothness_penalty: float = 0.0
    smoothness_std: float = 0.05
    exploration: float = 0.1
    exploration_noise: str = "gaussian"
    reinitialise: bool = False

    def __post_init__(self) -> None:
        for label, least in (("critic_hidden", 1), ("actor_hidden", 0)):
            sizes = tuple(getattr(self, label))
            if len(sizes) < least or not all(_is_int(h) and h >= 1 for h in sizes):
                raise ValueError(
                    f"{label} must be a {'non-empty ' if least else ''}sequence of integers "
                    f">= 1, got {getattr(self, label)!r}"
                )
            object.__setattr__(self, label, tuple(int(h) for h in sizes))
        if self.hidden_activation not in get_args(Activation):
            raise ValueError(
                f"hidden_activation must be one of {', '.join(get_args(Activation))}, "
                f"got {self.hidden_activation!r}"
            )
        for label in ("critic_rprop", "actor_rprop"):
            if not isinstance(getattr(self, label), RpropConfig):
                raise ValueError(
                    f"{label} must be an RpropConfig, got {type(getattr(self, label)).__name__}"
                )
        if not _is_int(self.hint_to_goal_repeat) or self.hint_to_goal_repeat < 0:
            raise ValueError(
                f"hint_to_goal_repeat must be an integer >= 0 (0: off), "
                f"got {self.hint_to_goal_repeat!r}"
            )
        if not _is_int(self.hint_actions) or self.hint_actions < 1:
            raise ValueError(f"hint_actions must be an integer >= 1, got {self.hint_actions!r}")
        if not (np.isfinite(self.init_range) and self.init_range > 0):
            raise ValueError(f"init_range must be a positive number, got {self.init_range!r}")
        if not (np.isfinite(self.saturation_penalty) and self.saturation_penalty >= 0):
            raise ValueError(
                f"saturation_penalty must be a number >= 0 (0: off), "
                f"got {self.saturation_penalty!r}"
            )
        if not (np.isfinite(self.action_penalty) and self.action_penalty >= 0):
            raise ValueError(
                f"action_penalty must be a number >= 0 (0: off), got {self.action_penalty!r}"
            )
        if not (np.isfinite(self.smoothness_penalty) and self.smoothness_penalty >= 0):
            raise ValueError(
                f"smoothness_penalty must be a number >= 0 (0: off), "
                f"got {self.smoothness_penalty!r}"
            )
        if not (np.isfinite(self.smoothness_std) and self.smoothness_std > 0):
            raise ValueError(
                f"smoothness_std must be a positive number (in standard deviations of the "
                f"observations), got {self.smoothness_std!r}"
            )
        if not 0 < self.saturation_limit < 1:
            raise ValueError(
                f"saturation_limit must lie in (0, 1) (a level of the tanh output), "
                f"got {self.saturation_limit!r}"
            )
        if not (np.isfinite(self.exploration) and self.exploration >= 0):
            raise ValueError(
                f"exploration must be a number >= 0 (a fraction of the input half-range), "
                f"got {self.exploration!r}"
            )
        if self.exploration_noise not in ("gaussian", "uniform"):
            raise ValueError(
                f"exploration_noise must be 'gaussian' or 'uniform', got {self.exploration_noise!r}"
            )
        if self.exploration_noise == "uniform" and self.exploration > 1:
            raise ValueError(
                f"uniform exploration is a probability in [0, 1], got {self.exploration!r}"
            )


def _is_int(value: object) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


@dataclass(frozen=True)
class CriticPatterns:
    """Inputs (N, d + m) = (observation, plant input) and targets (N,) of one critic fit."""

    inputs: np.ndarray
    targets: np.ndarray


@dataclass(frozen=True)
class ActorFitResult:
    """Mean critic value Q(o, pi(o)) over the fitted observations before and after a fit."""

    initial_value: float
    final_value: float
    epochs: int


# -- the bounded action map ---------------------------------------------------------------
def action_bounds(task: Task) -> tuple[np.ndarray, np.ndarray]:
    """(low, high), each (m,), of the inputs a continuous controller may apply on ``task``.

    ``task.input_bounds`` if the task has them, else the span of its discrete action set. The
    bounds must be finite with low < high in every dimension (the actor's tanh output is mapped
    onto them), one per plant input.
    """
    if task.input_bounds is not None:
        low = np.asarray(task.input_bounds.low, dtype=np.float64)
        high = np.asarray(task.input_bounds.high, dtype=np.float64)
    else:
        low, high = task.actions.min(0), task.actions.max(0)
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
        raise ValueError(
            f"task {task.name!r}: NFQCA needs finite input bounds with low < high, "
            f"got low {low.tolist()}, high {high.tolist()}"
        )
    if len(low) != task.plant.input_dim:
        raise ValueError(
            f"task {task.name!r}: input bounds have {len(low)} dims, "
            f"the plant has {task.plant.input_dim} inputs"
        )
    return low, high


def _activate(name: str, z: torch.Tensor) -> torch.Tensor:
    """The activation ``name`` out of place, so that autograd can differentiate through it."""
    if name == "sigmoid":
        return torch.sigmoid(z)
    if name == "tanh":
        return torch.tanh(z)
    if name == "relu":
        return torch.relu(z)
    return z


def differentiable_forward(
    net: MLP, z: torch.Tensor, theta: torch.Tensor | None = None, output_activation: bool = True
) -> torch.Tensor:
    """Outputs (B, outputs) of ``net`` for normalised inputs ``z`` (B, inputs), with autograd.

    ``theta`` (default: the network's own parameters) may be a leaf that requires gradients;
    :meth:`MLP.forward_normalised` runs without autograd and in place, this does neither.
    With ``output_activation`` False the output layer's pre-activations are returned.
    """
    layers, activations = net.layers(theta), net.spec.activations()
    h = z
    for i, ((W, b), act) in enumerate(zip(layers, activations, strict=True)):
        h = torch.addmm(b, h, W.T)
        if output_activation or i < len(layers) - 1:
            h = _activate(act, h)
    return h


def critic_values(critic: MLP, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Q(o, a) (B,) of a critic whose input is the observation (B, d) beside the input (B, m)."""
    inputs = np.concatenate([observations, np.reshape(actions, (len(observations), -1))], 1)
    return critic.predict(inputs)[:, 0].astype(np.float64)


class BoundedMap:
    """u = low + (y + 1) / 2 (high - low): a tanh output y in [-1, 1] onto the input box.

    Shared by the actors of NFQCA and DDPG: ``inputs_t`` differentiably (torch, for the actor's
    gradient through the critic), ``inputs`` for acting (numpy, clipped to the box).
    """

    def __init__(self, low: np.ndarray, high: np.ndarray) -> None:
        self.low = np.asarray(low, dtype=np.float64).reshape(-1)
        self.high = np.asarray(high, dtype=np.float64).reshape(-1)
        self.low_t = torch.as_tensor(self.low, dtype=torch.float32)
        self.half_range_t = torch.as_tensor((self.high - self.low) / 2, dtype=torch.float32)

    def inputs_t(self, y: torch.Tensor) -> torch.Tensor:
        return self.low_t + (y + 1.0) * self.half_range_t

    def inputs(self, y: np.ndarray) -> np.ndarray:
        u = self.low + (np.asarray(y, dtype=np.float64) + 1.0) * (self.high - self.low) / 2
        return np.clip(u, self.low, self.high)  # float32 rounding must not leave the box


# -- controllers ----------------------------------------------------------------------------
class PolicyController(Controller):
    """The deterministic NFQCA policy: the actor's tanh outputs mapped onto [low, high]."""

    def __init__(self, actor: MLP, low: np.ndarray, high: np.ndarray) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        if actor.spec.outputs != len(low) or len(low) != len(high):
            raise ValueError(
                f"the actor has {actor.spec.outputs} output(s) for bounds of "
                f"{len(low)} and {len(high)} input(s)"
            )
        if not np.all(low < high):
            raise ValueError(f"need low < high, got {low.tolist()}, {high.tolist()}")
        self.actor = actor
        self._map = BoundedMap(low, high)
        self.low, self.high = self._map.low, self._map.high

    def act(self, observations: np.ndarray) -> np.ndarray:
        return self._map.inputs(self.actor.predict(observations))


class GaussianExploration(Controller):
    """The policy's input plus N(0, std^2) per input and cycle, clipped to the bounds.

    ``std`` = ``exploration`` * (high - low) / 2: the noise is a fraction of the half-range, so
    exploration 1 spreads about as widely as the whole input range.
    """

    def __init__(
        self, policy: PolicyController, exploration: float, rng: np.random.Generator
    ) -> None:
        if not (np.isfinite(exploration) and exploration >= 0):
            raise ValueError(f"exploration must be a number >= 0, got {exploration!r}")
        self.policy, self.rng = policy, rng
        self.std = float(exploration) * (policy.high - policy.low) / 2

    def act(self, observations: np.ndarray) -> np.ndarray:
        u = self.policy.act(observations)
        u = u + self.rng.normal(size=u.shape) * self.std
        return np.clip(u, self.policy.low, self.policy.high)


class UniformExploration(Controller):
    """With probability ``epsilon`` per episode and cycle a uniform input in the bounds, else
    the policy's: epsilon-greedy for a continuous policy, as in the lecture slides."""

    def __init__(self, policy: PolicyController, epsilon: float, rng: np.random.Generator) -> None:
        if not 0.0 <= epsilon <= 1.0:
            raise ValueError(f"epsilon must lie in [0, 1], got {epsilon!r}")
        self.policy, self.epsilon, self.rng = policy, float(epsilon), rng

    def act(self, observations: np.ndarray) -> np.ndarray:
        u = self.policy.act(observations)
        explore = self.rng.random(len(u)) < self.epsilon
        u[explore] = self.rng.uniform(self.policy.low, self.policy.high, size=u[explore].shape)
        return u


# -- the learner ----------------------------------------------------------------------------
class NFQCA(BatchLearner):
    """NFQCA on a task with continuous plant inputs in a box (see the module docstring)."""

    name = "nfqca"
    continuous_actions = True

    def __init__(self, task: Task, config: NFQCAConfig | None = None, seed: int = 0) -> None:
        self.task = task
        self.config = cfg = config or NFQCAConfig()
        self.low, self.high = action_bounds(task)
        self._map = BoundedMap(self.low, self.high)
        self.obs_dim = task.observation(task.test_start_states(1)).shape[1]
        self.action_dim = task.plant.input_dim
        common = dict(hidden_activation=cfg.hidden_activation, init_range=cfg.init_range)
        self.critic_spec = MLPSpec(
            inputs=self.obs_dim + self.action_dim,
            hidden=cfg.critic_hidden,
            outputs=1,
            output_activation="sigmoid",
            **common,  # type: ignore[arg-type]
        )
        self.actor_spec = MLPSpec(
            inputs=self.obs_dim,
            hidden=cfg.actor_hidden,
            outputs=self.action_dim,
            output_activation="tanh",
            **common,  # type: ignore[arg-type]
        )
        self.generator = torch.Generator().manual_seed(int(seed))
        self.critic = MLP(self.critic_spec, self.generator)
        self.actor = MLP(self.actor_spec, self.generator)
        self.fitter = RpropFitter(cfg.critic_rprop)
        self.iterations = 0
        self.last_actor_fit: ActorFitResult | None = None
        #: share of the last critic pattern set's costly transitions whose Q(s', pi(s')) lies
        #: below 1 % of their cost (:func:`loopfit.learn.base.collapsed_share`, as NFQ's)
        self.collapsed_share = 0.0

    # -- evaluating the networks ------------------------------------------------------------
    def policy(self, observations: np.ndarray) -> np.ndarray:
        """pi(o): plant inputs (B, m) of the current actor, inside the bounds."""
        return self._map.inputs(self.actor.predict(observations))

    def q_values(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Q(o, a) (B,) of the current critic for observations (B, d) and inputs (B, m)."""
        return critic_values(self.critic, observations, actions)

    # -- the critic's pattern set -----------------------------------------------------------
    def critic_targets(self, transitions: Transitions) -> np.ndarray:
        """Critic targets (N,) of every transition under the current networks (module doc)."""
        task = self.task
        next_obs = task.observation(transitions.next_state)
        value = self.q_values(next_obs, self.policy(next_obs))
        self.collapsed_share = collapsed_share(transitions, value)
        return bootstrapped_targets(task, transitions, value)

    def hint_actions(self) -> np.ndarray:
        """The grid (hint_actions ** m, m) of hint actions spread over the input bounds."""
        axes = [
            np.linspace(lo, hi, self.config.hint_actions)
            if self.config.hint_actions > 1
            else np.array([(lo + hi) / 2])
            for lo, hi in zip(self.low, self.high, strict=True)
        ]
        return np.array(list(itertools.product(*axes)), dtype=np.float64)

    def pattern_set(self, transitions: Transitions) -> CriticPatterns:
        """The critic's inputs and targets: transitions, Qmin, hint-to-goal, clipping."""
        task, cfg = self.task, self.config
        targets = self.critic_targets(transitions)
        if cfg.qmin:
            targets = targets - targets.min()
        inputs = np.concatenate([task.observation(transitions.state), transitions.action], 1)
        pairs = hint_patterns(task, self.hint_actions(), cfg.hint_to_goal_repeat)
        if pairs is not None:
            inputs = np.concatenate([inputs, pairs])
            targets = np.concatenate([targets, np.zeros(len(pairs))])
        if cfg.clip_targets:
            targets = np.clip(targets, 0.0, task.failure_cost)
        return CriticPatterns(inputs, targets)

    # -- the actor's fit --------------------------------------------------------------------
    def fit_actor(self, observations: np.ndarray) -> ActorFitResult:
        """Fit pi to minimise the mean Q(o, pi(o)) over ``observations`` (B, d), critic fixed.

        Full-batch Rprop (``config.actor_rprop``, CLS^2 settings, ``torch.optim.Rprop`` without
        weight backtracking) on the actor's flat parameters; the gradient is backpropagated
        through the frozen critic's action input. The actor's input scaling is first set from
        ``observations`` (keeping its function). The loss adds the saturation, action and
        smoothness penalties (see :class:`NFQCAConfig`) and, with ``weight_decay``,
        weight_decay / 2 |w|^2. The fit is :func:`fit_actors` of this learner alone.
        """
        return fit_actors([self], [observations])[0]

    # -- learning ---------------------------------------------------------------------------
    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Run ``n`` NFQCA iterations on ``transitions``; returns the last critic fit's MSE."""
        mse = float("nan")
        for _ in range(n):
            patterns = self.critic_patterns(transitions)
            mse = self.fitter.fit(self.critic, patterns.inputs, patterns.targets).final_mse
            self.actor_fitted(self.fit_actors_of([self], [self.actor_observations(transitions)]))
        return mse

    def critic_patterns(self, transitions: Transitions) -> CriticPatterns:
        """The first step of an iteration: the critic's pattern set under the current networks,
        the critic prepared for its fit (fresh weights with ``reinitialise``, the patterns'
        input scaling). Anyone may then fit :attr:`critic` to it with :attr:`fitter` (alone,
        or beside other learners' critics, :mod:`loopfit.experiment.lockstep`)."""
        if len(transitions) == 0:
            raise ValueError("NFQCA needs at least one transition")
        patterns = self.pattern_set(transitions)
        if self.config.reinitialise:
            self.critic.reset_parameters(self.generator)
        self.critic.set_input_scaling(patterns.inputs.mean(0), patterns.inputs.std(0))
        return patterns

    def actor_observations(self, transitions: Transitions) -> np.ndarray:
        """The observations (N, d) the actor is fitted on: those of every stored state."""
        return self.task.observation(transitions.state)

    def actor_fitted(self, results: Sequence[ActorFitResult]) -> None:
        """The last step of an iteration: take the actor's fit (one result) and count it."""
        (self.last_actor_fit,) = results
        self.iterations += 1

    @staticmethod
    def fit_actors_of(
        learners: Sequence[NFQCA], observations: Sequence[np.ndarray]
    ) -> list[ActorFitResult]:
        """Every learner's actor fit on its observations: all in one :func:`fit_actors` when
        their actor Rprop asks for the batched kernel (``actor_rprop.kernel="compiled"``),
        else each by its own :meth:`fit_actor`."""
        if all(learner.config.actor_rprop.kernel == "compiled" for learner in learners):
            return fit_actors(learners, observations)
        return [learner.fit_actor(o) for learner, o in zip(learners, observations, strict=True)]

    def controller(self) -> PolicyController:
        """The deterministic policy of the current actor (a snapshot: later learning leaves it)."""
        return PolicyController(self.actor.copy(), self.low, self.high)

    def exploring_controller(
        self, exploration: float | None = None, rng: np.random.Generator | None = None
    ) -> Controller:
        """The policy plus clipped Gaussian noise of std ``exploration`` * (high - low) / 2, or
        (``exploration_noise="uniform"``) a uniform input with probability ``exploration``.

        ``exploration`` defaults to ``config.exploration``; 0 gives the greedy policy. ``rng``
        draws the noise (required unless the policy is greedy).
        """
        exploration = self.config.exploration if exploration is None else exploration
        greedy = self.controller()
        if exploration == 0:
            return greedy
        if rng is None:
            raise ValueError("an exploring controller needs a Generator (rng) for its noise")
        if self.config.exploration_noise == "uniform":
            return UniformExploration(greedy, exploration, rng)
        return GaussianExploration(greedy, exploration, rng)

    def networks(self) -> dict[str, MLP]:
        return {"critic": self.critic, "actor": self.actor}

    def load_networks(self, networks: dict[str, MLP]) -> None:
        for key, spec in (("critic", self.critic_spec), ("actor", self.actor_spec)):
            if key not in networks:
                raise ValueError(f"NFQCA needs a {key!r} network, got {sorted(networks)}")
            if networks[key].spec != spec:
                raise ValueError(
                    f"the stored {key} network {networks[key].spec.topology} does not match "
                    f"this learner's {spec.topology} ({spec})"
                )
        self.critic, self.actor = networks["critic"], networks["actor"]

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, MLP]) -> PolicyController:
        if "actor" not in networks:
            raise ValueError(
                f"an NFQCA controller needs an 'actor' network, got {sorted(networks)}"
            )
        return PolicyController(networks["actor"], *action_bounds(task))


class _FrozenCritic:
    """The constants of Q(o, a) for fixed observations (B, d), as a function of the inputs a.

    The observation part of the critic's first layer, W1_o (o - mean_o) / std_o + b1, does not
    change while the actor is fitted and is computed once; only the action part is recomputed
    every epoch. The critic's parameters are constants (no gradient).
    """

    def __init__(self, critic: MLP, observations: torch.Tensor) -> None:
        d = observations.shape[1]
        layers = [(W.detach().clone(), b.detach().clone()) for W, b in critic.layers()]
        W1, b1 = layers[0]
        z_obs = (observations - critic.input_mean[:d]) / critic.input_std[:d]
        self.pre_obs = torch.addmm(b1, z_obs, W1[:, :d].T)  # (B, H1)
        self.W_act = W1[:, d:].T.contiguous()  # (m, H1)
        self.act_mean, self.act_std = critic.input_mean[d:], critic.input_std[d:]
        self.rest = [(W.T.contiguous(), b) for W, b in layers[1:]]
        self.activations = critic.spec.activations()


def fit_actors(
    learners: Sequence[NFQCA], observations: Sequence[np.ndarray]
) -> list[ActorFitResult]:
    """:meth:`NFQCA.fit_actor` of K learners on their own observations, as one computation.

    The K actors' parameters form one (K, P) Rprop leaf (Rprop is elementwise, so every weight
    keeps its own step size); the actors and their frozen critics run as batched products over
    the trials (``torch.baddbmm``), each trial's observations padded to the longest and its
    losses averaged over its own rows, so that the sum of the K losses has each actor's own
    gradient. Each actor ends as its own ``fit_actor`` leaves it to float32 rounding (the
    batched products round differently from ``addmm``). All learners need one actor and
    critic topology and one ``actor_rprop``, saturation guard and activation.
    """
    learners = list(learners)
    if len(learners) != len(observations):
        raise ValueError(
            f"fit_actors needs one observation set per learner, got {len(learners)} learners "
            f"and {len(observations)} sets"
        )
    if not learners:
        return []
    first = learners[0]
    key = _actor_fit_form(first)
    for learner in learners[1:]:
        if _actor_fit_form(learner) != key:
            raise ValueError(
                "fit_actors needs learners with one actor and critic topology, activation, "
                "actor_rprop and saturation guard; got differing ones"
            )
    cfg, penalty = first.config.actor_rprop, first.config.saturation_penalty
    action_penalty = first.config.action_penalty
    smoothness = first.config.smoothness_penalty
    z_limit = float(np.arctanh(first.config.saturation_limit))
    K, counts = len(learners), [len(o) for o in observations]
    N = max(counts)
    d = first.obs_dim
    z_actor = torch.zeros(K, N, d)
    mask = torch.zeros(K, N)
    critics = []
    for k, (learner, obs) in enumerate(zip(learners, observations, strict=True)):
        obs = np.asarray(obs, dtype=np.float64)
        learner.actor.set_input_scaling(obs.mean(0), obs.std(0), keep_function=True)
        obs_t = torch.as_tensor(obs, dtype=torch.float32)
        z_actor[k, : len(obs)] = learner.actor.normalise(obs_t)
        mask[k, : len(obs)] = 1.0
        critics.append(_FrozenCritic(learner.critic, obs_t))
    count = torch.as_tensor(counts, dtype=torch.float32)
    critic = _StackedFrozenCritics(critics, N)
    z_perturbed = None
    if smoothness:
        noise = [
            torch.randn(N, d, generator=learner.generator) * learner.config.smoothness_std
            for learner in learners
        ]
        z_perturbed = z_actor + torch.stack(noise)
    low = torch.stack([learner._map.low_t for learner in learners])[:, None, :]  # (K, 1, m)
    half = torch.stack([learner._map.half_range_t for learner in learners])[:, None, :]
    sizes = first.actor_spec.topology
    activations = first.actor_spec.activations()
    param = torch.nn.Parameter(torch.stack([learner.actor.theta for learner in learners]))
    optimizer = cfg.optimizer(param)

    def pre_activations(z: torch.Tensor) -> torch.Tensor:
        h, offset = z, 0
        for layer, (i, o) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
            W = param[:, offset : offset + o * i].view(K, o, i)
            b = param[:, offset + o * i : offset + o * i + o]
            offset += o * i + o
            h = torch.baddbmm(b[:, None, :], h, W.transpose(1, 2))
            if layer < len(sizes) - 2:
                h = _activate(activations[layer], h)
        return h

    def values_and_excess() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        h = pre_activations(z_actor)
        y = torch.tanh(h)
        values = (critic(low + (y + 1.0) * half) * mask).sum(1) / count  # (K,)
        excess = torch.relu(h.abs() - z_limit) * mask[:, :, None]
        return values, excess, y * mask[:, :, None]

    with torch.no_grad():
        initial = values_and_excess()[0].tolist()
    m = first.action_dim
    for _ in track(range(cfg.epochs), "fitting the actors (epochs)"):
        optimizer.zero_grad(set_to_none=False)
        values, excess, outputs = values_and_excess()
        loss = values
        if penalty:
            loss = loss + penalty * excess.square().sum((1, 2)) / (count * m)
        if action_penalty:
            loss = loss + action_penalty * outputs.square().sum((1, 2)) / (count * m)
        if z_perturbed is not None:
            moved = (torch.tanh(pre_activations(z_perturbed)) * mask[:, :, None]) - outputs
            loss = loss + smoothness * moved.square().sum((1, 2)) / (count * m)
        if cfg.weight_decay:
            loss = loss + 0.5 * cfg.weight_decay * param.square().sum(1)
        loss.sum().backward()
        optimizer.step()
    with torch.no_grad():
        final = values_and_excess()[0].tolist()
        for k, learner in enumerate(learners):
            learner.actor.theta.copy_(param[k])
    return [ActorFitResult(a, b, cfg.epochs) for a, b in zip(initial, final, strict=True)]


def actor_fit_key(learner: NFQCA) -> tuple:
    """Learners with equal keys fit their actors together (:meth:`NFQCA.fit_actors_of`): with
    the batched kernel (``actor_rprop.kernel="compiled"``) those of one :func:`fit_actors`
    form, else each only its own."""
    if learner.config.actor_rprop.kernel != "compiled":
        return ("own", id(learner))
    return ("batched", *_actor_fit_form(learner))


def _actor_fit_form(learner: NFQCA) -> tuple:
    """What actor fits must share to run as one :func:`fit_actors` computation."""
    c = learner.config
    return (
        learner.actor_spec,
        learner.critic_spec,
        c.actor_rprop,
        c.saturation_penalty,
        c.saturation_limit,
        c.action_penalty,
        c.smoothness_penalty,
        c.smoothness_std,
    )


class _StackedFrozenCritics:
    """K :class:`_FrozenCritic` of one topology as one differentiable function of the inputs
    (K, N, m), each on its own (padded) observations: Q values (K, N)."""

    def __init__(self, critics: Sequence[_FrozenCritic], n_rows: int) -> None:
        K, H1 = len(critics), critics[0].pre_obs.shape[1]
        self.pre_obs = torch.zeros(K, n_rows, H1)
        for k, c in enumerate(critics):
            self.pre_obs[k, : len(c.pre_obs)] = c.pre_obs
        self.W_act = torch.stack([c.W_act for c in critics])  # (K, m, H1)
        self.act_mean = torch.stack([c.act_mean for c in critics])[:, None, :]
        self.act_std = torch.stack([c.act_std for c in critics])[:, None, :]
        self.rest = [
            (
                torch.stack([c.rest[i][0] for c in critics]),
                torch.stack([c.rest[i][1] for c in critics])[:, None, :],
            )
            for i in range(len(critics[0].rest))
        ]
        self.activations = critics[0].activations

    def __call__(self, actions: torch.Tensor) -> torch.Tensor:
        z_act = (actions - self.act_mean) / self.act_std
        h = _activate(self.activations[0], self.pre_obs + torch.bmm(z_act, self.W_act))
        for (Wt, b), act in zip(self.rest, self.activations[1:], strict=True):
            h = _activate(act, torch.baddbmm(b, h, Wt))
        return h[:, :, 0]
