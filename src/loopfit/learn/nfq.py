"""Neural Fitted Q Iteration (Riedmiller 2005), the heart of loopfit.

Each NFQ iteration builds a pattern set from all transitions by one step of dynamic programming
and fits the Q network to it by full-batch Rprop (Riedmiller et al. 2009, sect. 3.2, fig. 2).
For a transition (s, a, s') with immediate cost c:

* s' in S- (failure):              target = C- (1.0)
* s' in S+ under TG (goal-terminal): target = c
* otherwise (NoTG, and truncation): target = c + gamma * min_b Q(s', b)

Truncation at the time limit is not terminal: the target bootstraps through it. Options: the
hint-to-goal heuristic (patterns (s+, a) with target 0 for hint states in S+, repeated), the Qmin
heuristic (subtract the smallest target), keeping or re-initialising the weights between
iterations, clipping targets to the output range, and the later variants of
:class:`NFQConfig` (one output per action, Adam, double-Q, averaged fitted Q, advantage
learning, ensembles, restarts, the path-cost bound).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields

import numpy as np
import torch

from loopfit.control.base import Controller, DiscreteController, StackedDiscreteController
from loopfit.data.transitions import Transitions
from loopfit.learn._kernels import ACTIVATION_CODES, stacked_greedy
from loopfit.learn.base import (
    BatchLearner,
    bootstrapped_targets,
    collapsed_share,
    epsilon_greedy,
    hint_patterns,
)
from loopfit.learn.fitting import (
    AdamConfig,
    AdamFitter,
    FitResult,
    RpropConfig,
    RpropFitter,
)
from loopfit.learn.network import MLP, MLPSpec, activate_
from loopfit.learn.returns import path_cost_bounds
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class NFQConfig:
    """Settings of :class:`NFQ`; the defaults are NFQ 2005's (and the CLS^2 demo configurations).

    hidden
        Hidden layer sizes; (5, 5) is the paper's 5-5-5-1 network for the cart-pole.
    rprop, adam
        Fitting settings, a :class:`~loopfit.learn.fitting.RpropConfig` /
        :class:`~loopfit.learn.fitting.AdamConfig` or a mapping of its fields (as in YAML).
        Rprop runs 300 full-batch epochs per NFQ iteration by default.
    optimiser
        ``"rprop"`` (full batch, NFQ 2005) or ``"adam"`` (minibatch, NFQ2.0).
    hint_to_goal_repeat
        Repeats of each hint pattern (goal state, action) with target 0 (NFQ 2005: 100);
        0 switches hint-to-goal off.
    qmin
        Subtract the smallest target of the pattern set from all targets (the Qmin heuristic
        of Riedmiller, Neural RL for Control (lecture slides)).
    reinitialise
        Fresh weights before every iteration instead of continuing from the last ones.
    clip_targets
        Clip targets to [0, failure cost], the range of a sigmoid output.
    init_range
        Initial weights from U[-init_range, init_range] (NFQ 2005: 0.5).
    hidden_activation
        ``"sigmoid"`` (NFQ 2005), ``"tanh"``, ``"relu"`` or ``"linear"``.
    q_form
        ``"state_action"``: one network Q(o, a) with the action as an input (NFQ 2005);
        ``"per_action"``: Q(o) with one output per action (NFQ2.0, DQN), each output fitted
        only on the transitions that took its action.
    double_q
        Double-Q targets c + gamma Q_prev(s', argmin_b Q(s', b)): the current network picks
        the successor's action, the previous iteration's values it (van Hasselt et al. 2016).
    average
        Targets and greedy policy use the mean Q of the last ``average`` fits (Averaged-DQN,
        Anschel, Baram & Shimkin 2017); until that many exist the first stands in. 1: NFQ.
    ensemble
        Fit ``ensemble`` networks, each from its own initial weights, to every pattern set;
        targets and greedy policy use their mean Q (after Hans & Udluft 2010). 1: NFQ. Not
        combined with ``average``.
    advantage
        Advantage learning written for costs (Baird 1999; Bellemare et al. 2016): every target
        gains ``advantage * (Q(s, a) - min_b Q(s, b))`` under the current Q; the first
        iteration is plain NFQ. 0 <= advantage < 1; 0: NFQ. Needs actions in the action set.
    restarts
        Fit every network ``restarts`` times from fresh weights and keep the fit with the least
        final MSE on the pattern set (never chosen by a test). Needs ``reinitialise``. 1: NFQ.
    member_exploration
        Every training episode follows the greedy policy of one network of the mean (an
        ``ensemble`` member or an ``average``'d fit), drawn per episode: randomised value
        functions (Osband et al. 2016, bootstrapped DQN). The tested policy stays the mean.
        Needs ``ensemble`` or ``average`` above 1.
    path_cost_bound
        Cap the target of every transition of an episode that ended in a failure or at the
        goal by the discounted cost that episode paid from there on
        (:func:`loopfit.learn.returns.path_cost_bounds`; optimality tightening, He et al.
        2017, written for costs). Exact for deterministic plants, optimistic under noise;
        needs complete episodes, and truncated ones give no bound.

    What these variants did on the benchmarks: docs/design-notes.md.
    """

    hidden: tuple[int, ...] = (5, 5)
    rprop: RpropConfig = field(default_factory=RpropConfig)
    optimiser: str = "rprop"
    adam: AdamConfig = field(default_factory=AdamConfig)
    hint_to_goal_repeat: int = 100
    qmin: bool = False
    reinitialise: bool = False
    clip_targets: bool = False
    init_range: float = 0.5
    hidden_activation: str = "sigmoid"
    q_form: str = "state_action"
    double_q: bool = False
    average: int = 1
    advantage: float = 0.0
    ensemble: int = 1
    restarts: int = 1
    member_exploration: bool = False
    path_cost_bound: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        for name, settings in (("rprop", RpropConfig), ("adam", AdamConfig)):
            value = getattr(self, name)
            if isinstance(value, Mapping):
                valid = {f.name for f in fields(settings)}
                unknown = sorted(set(value) - valid)
                if unknown:
                    raise ValueError(
                        f"NFQConfig.{name}: unknown setting(s) {', '.join(map(repr, unknown))}; "
                        f"valid: {', '.join(sorted(valid))}"
                    )
                object.__setattr__(self, name, settings(**value))
            elif not isinstance(value, settings):
                raise TypeError(
                    f"NFQConfig.{name} must be a {settings.__name__} or a mapping of its "
                    f"fields, got {type(value).__name__}"
                )
        if self.q_form not in ("state_action", "per_action"):
            raise ValueError(f"q_form must be 'state_action' or 'per_action', got {self.q_form!r}")
        if self.optimiser not in ("rprop", "adam"):
            raise ValueError(f"optimiser must be 'rprop' or 'adam', got {self.optimiser!r}")
        if self.hint_to_goal_repeat < 0:
            raise ValueError(f"hint_to_goal_repeat must be >= 0, got {self.hint_to_goal_repeat}")
        for name in ("average", "ensemble", "restarts"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.restarts > 1 and not self.reinitialise:
            raise ValueError(
                f"restarts ({self.restarts}) needs reinitialise: true; from kept weights "
                "every restart would repeat the same fit"
            )
        if self.member_exploration and self.ensemble == 1 and self.average == 1:
            raise ValueError(
                "member_exploration needs several networks to draw from: set ensemble or "
                "average above 1"
            )
        if self.ensemble > 1 and self.average > 1:
            raise ValueError(
                f"ensemble ({self.ensemble}) and average ({self.average}) cannot be combined: "
                "choose a mean over networks fitted together or over successive fits"
            )
        if not 0.0 <= float(self.advantage) < 1.0:
            raise ValueError(f"advantage must be in [0, 1), got {self.advantage!r}")


@dataclass(frozen=True)
class PatternSet:
    """Inputs (N, d + m) = (observation, action) and targets (N,) of one NFQ iteration."""

    inputs: np.ndarray
    targets: np.ndarray


@dataclass(frozen=True)
class FitJob:
    """What one NFQ iteration fits (:meth:`NFQ.patterns`): every network of :attr:`nets` to
    the same pattern set. ``candidates`` holds, per network of the learner (``q``, then the
    ensemble's members), the networks fitted for it: itself, or one per restart."""

    patterns: PatternSet
    candidates: list[list[MLP]]

    @property
    def nets(self) -> list[MLP]:
        """The networks to fit, in order (fitted in place)."""
        return [net for group in self.candidates for net in group]

    @property
    def inputs(self) -> np.ndarray:
        return self.patterns.inputs

    @property
    def targets(self) -> np.ndarray:
        return self.patterns.targets


class NFQ(BatchLearner):
    """NFQ on a task with a discrete action set; the Q network takes (observation, action)."""

    name = "nfq"

    def __init__(self, task: Task, config: NFQConfig | None = None, seed: int = 0) -> None:
        self.task = task
        self.config = config or NFQConfig()
        obs_dim = task.observation(task.test_start_states(1)).shape[1]
        self.obs_dim, self.action_dim = obs_dim, task.plant.input_dim
        per_action = self.config.q_form == "per_action"
        self.spec = MLPSpec(
            inputs=obs_dim if per_action else obs_dim + self.action_dim,
            hidden=self.config.hidden,
            outputs=task.n_actions if per_action else 1,
            hidden_activation=self.config.hidden_activation,  # type: ignore[arg-type]
            output_activation="sigmoid",
            init_range=self.config.init_range,
        )
        self.generator = torch.Generator().manual_seed(int(seed))
        self.net = MLP(self.spec, self.generator)
        #: the ensemble's other networks, fitted beside ``net`` (:attr:`NFQConfig.ensemble`)
        self.members = [MLP(self.spec, self.generator) for _ in range(self.config.ensemble - 1)]
        self.fitter = (
            RpropFitter(self.config.rprop)
            if self.config.optimiser == "rprop"
            else AdamFitter(self.config.adam, run_seed=seed)
        )
        self.iterations = 0
        #: the last iteration's network(s) (double-Q)
        self.previous_nets: list[MLP] | None = None
        #: the ``average - 1`` fits before ``net``, newest first (averaged fitted Q)
        self.earlier_nets: list[MLP] = []
        #: share of the last pattern set's costly transitions with a collapsed successor value
        #: (:func:`loopfit.learn.base.collapsed_share`), near 1 for a collapsed network
        self.collapsed_share = 0.0

    # -- Q values -------------------------------------------------------------------------
    def q_values(self, observations: np.ndarray, nets: list[MLP] | None = None) -> np.ndarray:
        """Q(o, a_k) for every action, shape (B, K): the mean over ``nets``, or over the
        learner's policy networks (:meth:`averaged_nets`)."""
        nets = self.averaged_nets() if nets is None else nets
        return np.mean([q_all_actions(n, observations, self.task.actions) for n in nets], 0)

    def averaged_nets(self) -> list[MLP]:
        """The networks whose mean is the policy's Q: the current one, the ensemble's other
        members (:attr:`NFQConfig.ensemble`), earlier fits (:attr:`NFQConfig.average`)."""
        return [self.net, *self.members, *self.earlier_nets]

    # -- the pattern set ------------------------------------------------------------------
    def targets(self, transitions: Transitions) -> np.ndarray:
        """Q targets (N,) of every transition under the current network (see module doc)."""
        value = self.successor_values(self.task.observation(transitions.next_state))
        self.collapsed_share = collapsed_share(transitions, value)
        targets = bootstrapped_targets(self.task, transitions, value)
        if self.config.path_cost_bound:
            task = self.task
            bounds = path_cost_bounds(transitions, task.gamma, task.failure_cost)
            targets = np.minimum(targets, bounds)
        if self.config.advantage and self.iterations > 0:
            targets = targets + self.config.advantage * self.action_gaps(transitions)
        return targets

    def action_gaps(self, transitions: Transitions) -> np.ndarray:
        """Q(s, a) - min_b Q(s, b) (N,) of every transition's action under the current Q:
        0 for the greedy action, positive for the others (:attr:`NFQConfig.advantage`)."""
        index = _action_indices(transitions, "advantage learning")
        q = self.q_values(self.task.observation(transitions.state))
        return q[np.arange(len(q)), index] - q.min(axis=1)

    def successor_values(self, next_obs: np.ndarray) -> np.ndarray:
        """V(s') (N,) for the targets: min_b Q(s', b), or the double-Q value."""
        q_next = self.q_values(next_obs)
        if self.config.double_q and self.previous_nets is not None:
            chosen = q_next.argmin(axis=1)
            q_eval = self.q_values(next_obs, self.previous_nets)
            return q_eval[np.arange(len(chosen)), chosen]
        return q_next.min(axis=1)

    def pattern_set(self, transitions: Transitions) -> PatternSet:
        task, cfg = self.task, self.config
        targets = self.targets(transitions)
        if cfg.qmin:
            targets = targets - targets.min()
        if cfg.q_form == "per_action":
            return self._per_action_patterns(transitions, targets)
        inputs = np.concatenate([task.observation(transitions.state), transitions.action], 1)
        hint_inputs = hint_patterns(task, task.actions, cfg.hint_to_goal_repeat)
        if hint_inputs is not None:
            inputs = np.concatenate([inputs, hint_inputs])
            targets = np.concatenate([targets, np.zeros(len(hint_inputs))])
        if cfg.clip_targets:
            targets = np.clip(targets, 0.0, task.failure_cost)
        return PatternSet(inputs, targets)

    def _per_action_patterns(self, transitions: Transitions, targets: np.ndarray) -> PatternSet:
        """Inputs (N, d) and targets (N, K), NaN (no target) except for the action taken."""
        task, cfg = self.task, self.config
        index = _action_indices(transitions, "a per-action Q network")
        if cfg.clip_targets:
            targets = np.clip(targets, 0.0, task.failure_cost)
        inputs = task.observation(transitions.state)
        table = np.full((len(inputs), task.n_actions), np.nan)
        table[np.arange(len(inputs)), index] = targets
        hints = task.hint_states
        if cfg.hint_to_goal_repeat > 0 and hints is not None and len(hints):
            hint_obs = np.tile(
                task.observation(np.asarray(hints, dtype=np.float64)), (cfg.hint_to_goal_repeat, 1)
            )
            inputs = np.concatenate([inputs, hint_obs])
            table = np.concatenate([table, np.zeros((len(hint_obs), task.n_actions))])
        return PatternSet(inputs, table)

    # -- learning -------------------------------------------------------------------------
    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """Run ``n`` NFQ iterations on ``transitions``; returns the last iteration's final MSE
        (the mean over an ensemble's fits). Each is :meth:`patterns`, the fits of the job's
        networks one by one, then :meth:`fitted`."""
        mse = float("nan")
        for _ in range(n):
            job = self.patterns(transitions)
            results = [self.fitter.fit(net, job.inputs, job.targets) for net in job.nets]
            mse = self.fitted(job, results)
        return mse

    def patterns(self, transitions: Transitions) -> FitJob:
        """The first half of an NFQ iteration: the pattern set under the current network(s)
        and the networks to fit to it (:class:`FitJob`), ready for the fitter.

        The job's networks can be fitted by anyone (one by one, or with other learners'
        networks in one batched fit, :mod:`loopfit.experiment.lockstep`), in the job's order
        for a fitter with state (Adam's shuffling); :meth:`fitted` takes the results.
        """
        if len(transitions) == 0:
            raise ValueError("NFQ needs at least one transition")
        patterns = self.pattern_set(transitions)
        if self.config.double_q:
            self.previous_nets = [net.copy() for net in (self.net, *self.members)]
        if self.earlier_nets:  # fitted (or loaded) before: the current fit becomes earlier
            keep = self.config.average - 2
            self.earlier_nets = [self.net.copy(), *self.earlier_nets[:keep]]
        candidates = [self._candidates(net, patterns) for net in (self.net, *self.members)]
        return FitJob(patterns, candidates)

    def fitted(self, job: FitJob, results: Sequence[FitResult]) -> float:
        """The second half of an NFQ iteration: take the fits of ``job.nets`` (``results``, in
        that order), keeping each network's least-MSE restart; returns the mean final MSE."""
        if len(results) != len(job.nets):
            raise ValueError(f"{len(job.nets)} networks were to be fitted, got {len(results)}")
        mses, k = [], 0
        for net, candidates in zip((self.net, *self.members), job.candidates, strict=True):
            mses.append(self._keep_best(net, candidates, results[k : k + len(candidates)]))
            k += len(candidates)
        if not self.earlier_nets:  # the first fit stands in for the earlier ones
            self.earlier_nets = [self.net.copy() for _ in range(self.config.average - 1)]
        self.iterations += 1
        return float(np.mean(mses))

    def _fit(self, net: MLP, patterns: PatternSet) -> float:
        """Fit one network to the pattern set (from fresh weights with ``reinitialise``): the
        least-MSE of :attr:`NFQConfig.restarts` fits; returns its final MSE."""
        candidates = self._candidates(net, patterns)
        results = [self.fitter.fit(c, patterns.inputs, patterns.targets) for c in candidates]
        return self._keep_best(net, candidates, results)

    def _candidates(self, net: MLP, patterns: PatternSet) -> list[MLP]:
        """The networks to fit in place of ``net``: ``net`` itself, or one fresh copy per
        restart (:attr:`NFQConfig.restarts`), each with the pattern set's input scaling (and
        fresh weights with ``reinitialise``, drawn in restart order)."""
        mean, std = patterns.inputs.mean(0), patterns.inputs.std(0)  # once for every restart
        restarts = self.config.restarts
        candidates = [net] if restarts == 1 else [net.copy() for _ in range(restarts)]
        for candidate in candidates:
            if self.config.reinitialise:
                candidate.reset_parameters(self.generator)
            candidate.set_input_scaling(mean, std, keep_function=not self.config.reinitialise)
        return candidates

    @staticmethod
    def _keep_best(net: MLP, candidates: list[MLP], results: Sequence[FitResult]) -> float:
        """Make ``net`` the candidate fit with the least final MSE (the first of equals);
        returns that MSE."""
        best = 0
        for k, result in enumerate(results):
            if result.final_mse < results[best].final_mse:
                best = k
        if candidates[best] is not net:
            net.assign(candidates[best])
        return results[best].final_mse

    def controller(self) -> GreedyQController:
        """The greedy policy of the current network(s) (a snapshot: later learning leaves it)."""
        return GreedyQController([n.copy() for n in self.averaged_nets()], self.task.actions)

    def collecting_controller(self, rng: np.random.Generator) -> GreedyQController:
        """The greedy policy, or with :attr:`NFQConfig.member_exploration` the greedy policy
        of one network of :meth:`averaged_nets`, drawn with ``rng``."""
        if not self.config.member_exploration:
            return self.controller()
        nets = self.averaged_nets()
        return GreedyQController([nets[int(rng.integers(len(nets)))].copy()], self.task.actions)

    def exploring_controller(
        self, exploration: float, rng: np.random.Generator
    ) -> DiscreteController:
        """:meth:`collecting_controller`, epsilon-greedy with ``exploration`` as epsilon."""
        return epsilon_greedy(self.collecting_controller(rng), exploration, rng)

    def networks(self) -> dict[str, MLP]:
        """``q``, then ``q_member1`` ... of an ensemble and ``q_earlier1`` ... of an averaged Q
        (before the first fit: ``q``)."""
        earlier = self.earlier_nets or [self.net] * (self.config.average - 1)
        return {
            "q": self.net,
            **{f"q_member{k}": n for k, n in enumerate(self.members, 1)},
            **{f"q_earlier{k}": n for k, n in enumerate(earlier, 1)},
        }

    def load_networks(self, networks: dict[str, MLP]) -> None:
        self.net = networks["q"]
        self.members = _numbered(networks, "q_member")
        self.earlier_nets = _numbered(networks, "q_earlier")

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, MLP]) -> GreedyQController:
        nets = [networks["q"], *_numbered(networks, "q_member"), *_numbered(networks, "q_earlier")]
        return GreedyQController(nets, task.actions)


def _action_indices(transitions: Transitions, who: str) -> np.ndarray:
    """The index of every transition's action in the task's action set (N,); an error names
    ``who`` needs them when an action lies outside the set (index -1)."""
    index = transitions.action_index
    if np.any(index < 0):
        raise ValueError(
            f"{who} needs every transition's action in the task's action set "
            "(action_index -1 found)"
        )
    return index


def _numbered(networks: dict[str, MLP], prefix: str) -> list[MLP]:
    """The stored networks ``<prefix>1``, ``<prefix>2``, ... in the order of their numbers."""
    names = [n for n in networks if n.startswith(prefix)]
    names.sort(key=lambda name: int(name.removeprefix(prefix)))
    return [networks[n] for n in names]


def q_all_actions(net: MLP, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Q(o, a_k) for each of the K ``actions``: shape (B, K), for either network form."""
    return q_evaluator(net, actions)(observations).numpy().astype(np.float64)


def is_per_action(net: MLP, actions: np.ndarray) -> bool:
    """True for a network with one output per action (rather than the action as an input)."""
    return net.spec.outputs == len(actions) and net.spec.outputs > 1


def q_evaluator(net: MLP, actions: np.ndarray) -> StateActionQ | PerActionQ:
    return PerActionQ(net) if is_per_action(net, actions) else StateActionQ(net, actions)


class PerActionQ:
    """Q(o, .) of a network with one output per action: (B, K) for observations (B, d)."""

    def __init__(self, net: MLP) -> None:
        self.net = net

    @torch.no_grad()
    def __call__(self, observations: np.ndarray) -> torch.Tensor:
        obs = torch.as_tensor(np.asarray(observations, dtype=np.float32))
        if obs.ndim != 2 or obs.shape[1] != self.net.spec.inputs:
            raise ValueError(
                f"observations must have shape (B, {self.net.spec.inputs}), got {tuple(obs.shape)}"
            )
        return self.net.forward_normalised(self.net.normalise(obs))


class StateActionQ:
    """Q(o, a_k) for all K actions at once, with the first layer split and pre-folded.

    The first layer's pre-activation is W1 z + b1 with z = ((o, a) - mean) / std. Its
    observation part, with the input scaling folded into the weights, is computed once per
    observation; its action part is computed once per action set, here at construction. The
    evaluation of a policy on 1000 test starts x 3000 cycles runs this every cycle.
    """

    def __init__(self, net: MLP, actions: np.ndarray) -> None:
        d = net.spec.inputs - actions.shape[1]
        W1, b1 = net.layers()[0]
        mean, std = net.input_mean, net.input_std
        with torch.no_grad():
            self.W_obs = (W1[:, :d] / std[:d]).T.contiguous()  # (d, H)
            z_act = (torch.as_tensor(actions, dtype=torch.float32) - mean[d:]) / std[d:]
            bias = b1 - W1[:, :d] @ (mean[:d] / std[:d])
            self.pre_act = (z_act @ W1[:, d:].T + bias)[None, :, :]  # (1, K, H)
        self.rest = [(W.T.contiguous(), b) for W, b in net.layers()[1:]]
        self.activations = net.spec.activations()
        self.obs_dim, self.n_actions = d, len(actions)

    @torch.no_grad()
    def __call__(self, observations: np.ndarray) -> torch.Tensor:
        obs = torch.as_tensor(np.asarray(observations, dtype=np.float32))
        if obs.ndim != 2 or obs.shape[1] != self.obs_dim:
            raise ValueError(
                f"observations must have shape (B, {self.obs_dim}), got {tuple(obs.shape)}"
            )
        B = len(obs)
        h = (obs @ self.W_obs)[:, None, :] + self.pre_act  # (B, K, H)
        h = activate_(self.activations[0], h.reshape(B * self.n_actions, -1))
        for (Wt, b), act in zip(self.rest, self.activations[1:], strict=True):
            h = activate_(act, torch.addmm(b, h, Wt))
        return h.reshape(B, self.n_actions)


class AveragedQ:
    """The mean Q(o, .) of several networks (averaged fitted Q): (B, K)."""

    def __init__(self, nets: list[MLP], actions: np.ndarray) -> None:
        self.evaluators = [q_evaluator(n, actions) for n in nets]

    def __call__(self, observations: np.ndarray) -> torch.Tensor:
        return torch.stack([q(observations) for q in self.evaluators]).mean(0)


class GreedyQController(DiscreteController):
    """Chooses argmin_k Q(o, a_k) (costs are minimised); ties go to the lowest index.

    ``net`` is one Q network or a list of them whose mean Q is used (averaged fitted Q,
    :attr:`NFQConfig.average`); :attr:`net` is then the first, :attr:`nets` all of them.
    """

    def __init__(self, net: MLP | list[MLP], actions: np.ndarray) -> None:
        super().__init__(actions)
        self.nets = list(net) if isinstance(net, (list, tuple)) else [net]
        if not self.nets:
            raise ValueError("GreedyQController needs at least one Q network")
        self.net = self.nets[0]
        self._q = (
            q_evaluator(self.net, self.actions)
            if len(self.nets) == 1
            else AveragedQ(self.nets, self.actions)
        )

    def q_values(self, observations: np.ndarray) -> np.ndarray:
        return self._q(observations).numpy().astype(np.float64)

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        return self._q(observations).argmin(dim=1).numpy()

    @classmethod
    def stacked(cls, controllers: Sequence[Controller], sizes: Sequence[int]) -> Controller | None:
        """:class:`GreedyQStack` for K plain greedy-Q controllers of one network form (action
        as input, one topology, sigmoid or tanh layers, one action set); else ``None``."""
        if not all(type(c) is GreedyQController for c in controllers):
            return None
        first = controllers[0]
        assert isinstance(first, GreedyQController)
        for c in controllers:
            assert isinstance(c, GreedyQController)
            if (
                len(c.nets) != 1
                or not isinstance(c._q, StateActionQ)
                or c.net.spec.topology != first.net.spec.topology
                or c.net.spec.activations() != first.net.spec.activations()
                or not set(c.net.spec.activations()) <= {"sigmoid", "tanh"}
                or not np.array_equal(c.actions, first.actions)
            ):
                return None
        return GreedyQStack(list(controllers), sizes)  # type: ignore[arg-type]


class GreedyQStack(StackedDiscreteController):
    """K greedy-Q controllers over consecutive row blocks, their networks in one compiled pass.

    How K policies are evaluated at once (:func:`loopfit.metrics.evaluate_many`). The K
    networks' :class:`StateActionQ` constants (float32, as each uses them alone) run through
    :func:`loopfit.learn._kernels.stacked_greedy` in float64, which rounds differently from
    torch's float32 ``mm`` (as ``torch.bmm`` over stacked weights also does: about 10 % of the
    Q values differ in the last bit), so a near tie could flip an action. Each row is therefore
    certified: the kernel carries a forward error bound of the float32 evaluation through the
    layers (Higham 2002, sect. 3.1, with the activations' slopes at the row's own values, so
    saturated units pass no error on), and where some row's best action does not lead by
    more than :attr:`SAFETY` times the bounds, that block is recomputed by its own controller
    on exactly the rows it sees alone. The actions are thus those of the K controllers one by
    one, to the bit.
    """

    SAFETY = 2.0

    def __init__(self, controllers: Sequence[GreedyQController], sizes: Sequence[int]) -> None:
        super().__init__(controllers, sizes)
        qs = [c._q for c in controllers]
        if not all(isinstance(q, StateActionQ) for q in qs):
            raise ValueError("GreedyQStack needs networks with the action as an input")
        self.n_actions = qs[0].n_actions  # type: ignore[union-attr]
        self.activations = list(qs[0].activations)  # type: ignore[union-attr]
        f64 = np.float64
        self.W_obs = np.stack([q.W_obs.numpy() for q in qs]).astype(f64)  # type: ignore[union-attr]
        self.pre_act = np.stack([q.pre_act[0].numpy() for q in qs]).astype(f64)  # type: ignore[union-attr]
        later = [[(W.T.numpy(), b.numpy()) for W, b in q.rest] for q in qs]  # type: ignore[union-attr]
        widths = [self.W_obs.shape[2]] + [W.shape[0] for W, _ in later[0]]
        h_max = max(widths)
        K, L = len(qs), len(later[0])
        self.W = np.zeros((max(L, 1), K, h_max, h_max))
        self.b = np.zeros((max(L, 1), K, h_max))
        for k, layers in enumerate(later):
            for m, (W, b) in enumerate(layers):
                self.W[m, k, : W.shape[0], : W.shape[1]] = W
                self.b[m, k, : len(b)] = b
        self.W = self.W[:L]
        self.b = self.b[:L]
        self.widths = np.array(widths, np.int64)
        self.codes = np.array([ACTIVATION_CODES[a] for a in self.activations], np.int64)
        self.fallbacks = 0  # blocks recomputed one by one (a near tie), for benchmarks
        self.blocks_run = 0
        self._skip = np.zeros(len(self.controllers), np.int64)

    RETRY_CYCLES = 50

    def reset(self, n_episodes: int) -> None:
        super().reset(n_episodes)
        self._skip = np.zeros(len(self.controllers), np.int64)  # cycles to go one by one

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        """The blocks' greedy actions: compiled and certified, else per network (bit-exact).

        A block that needed its own network (a near tie, or an error bound grown with
        diverging states) goes straight to it for the next :attr:`RETRY_CYCLES` cycles.
        """
        blocks = self.blocks(observations)
        if not blocks:
            return np.zeros(0, np.int64)
        bounds = np.concatenate([[0], np.cumsum([len(rows) for _, rows in blocks])])
        index = np.empty(bounds[-1], np.int64)
        ks = np.array([k for k, _ in blocks], np.int64)
        fast = self._skip[ks] == 0
        self._skip[ks[~fast]] -= 1
        sure = np.zeros(len(blocks), np.bool_)
        if fast.any():
            obs = np.ascontiguousarray(observations, dtype=np.float64)
            j = np.flatnonzero(fast)
            certain = np.empty(len(j), np.bool_)
            stacked_greedy(
                obs, bounds[j], bounds[j + 1], ks[j], self.W_obs, self.pre_act, self.W, self.b,
                self.widths, self.codes, self.SAFETY, index, certain,
            )  # fmt: skip
            sure[j] = certain
            self.blocks_run += len(j)
        for j in np.flatnonzero(~sure):
            k, rows = blocks[j]
            index[bounds[j] : bounds[j + 1]] = self.controllers[k].act_index(rows)  # as alone
            if fast[j]:
                self.fallbacks += 1
                self._skip[k] = self.RETRY_CYCLES
        return index
