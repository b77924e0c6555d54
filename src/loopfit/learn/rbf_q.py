"""Q-learning with a linear Q on random Fourier (RBF) features (Ali, cart-pole dissertation, sect.
3.3, appendix).

The dissertation's "Q-learning with value function approximation" for the cart-pole: scikit-learn's
``RBFSampler`` (its defaults: 100 components, kernel gamma 1.0) fitted on states of random-policy
episodes, a linear model on its features with zero initial weights, epsilon-greedy exploration
with epsilon 0.1, and one semi-gradient TD(0) step per control cycle with step size
ALPHA = 0.1 (its GAMMA, the discount, is 0.99; here the task's unless ``gamma`` is set). The
classic scikit-learn mountain-car example (Britz, after Sutton & Barto ch. 9.5) concatenates
several samplers of different kernel widths (gamma 5, 2, 1, 0.5, 100 components each) on
standardised states; ``kernel_gammas`` and ``scale_inputs`` give either.

The feature map of an observation o (d,) is

    z = (o - mean) / scale                              (StandardScaler, when scale_inputs)
    phi(o) = sqrt(2 / D) cos(z W + b)                   (W (d, D), b (D,), D = K n)

where W and b are the ``random_weights_`` and ``random_offset_`` of K fitted RBFSamplers of n
components each, side by side. Each sampler alone gives sqrt(2 / n) cos(.), scikit-learn's
transform; the extra 1 / sqrt(K) keeps |phi|^2 near 1 whatever K, so the learning rate is the
fraction of the TD error corrected per step as in the dissertation (with one sampler, phi is exactly
``RBFSampler.transform``). The map is evaluated from the fitted arrays with numpy rather than
through ``transform``, whose input validation costs ~0.3 ms a call. The random weights are drawn by
scikit-learn; the arrays are stored in the run directory, so the greedy controller is rebuilt
from the file alone (no pickle).

Q holds expected discounted cost: Q(o, a_k) = w_k . phi(o) with one weight vector per
action (the dissertation feeds the action into the sampler instead: (s, a) features and
one weight vector), and the greedy action is argmin_k. The TD(0) target of a cycle (o, a, c, o') is
the NFQ family's (:func:`loopfit.learn.base.bootstrapped_targets`): C- (``task.failure_cost``) on
failure, c on reaching the goal under TG, c + gamma min_b Q(o', b) otherwise, truncation at the time
limit included. The step is w_a <- w_a + alpha (target - w_a . phi(o)) phi(o).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopfit.control.base import DiscreteController, RandomController
from loopfit.data.transitions import Transitions
from loopfit.learn.base import bootstrapped_targets, epsilon_greedy
from loopfit.learn.models import ArrayModel
from loopfit.learn.online import OnlineLearner
from loopfit.learn.schedules import Schedule, make_schedule
from loopfit.loop import Step, run_episodes
from loopfit.tasks.base import Task

MODEL_KIND = "rbf-q"


@dataclass(frozen=True)
class RBFQConfig:
    """Settings of Q-learning on RBF features; defaults follow the code of the dissertation.

    n_components
        Random Fourier components per sampler (the dissertation: RBFSampler's default 100).
    kernel_gammas
        The RBF kernel's gamma, exp(-gamma |z - z'|^2), of each sampler (on standardised
        observations when ``scale_inputs``); several give concatenated samplers of different
        widths, e.g. (5.0, 2.0, 1.0, 0.5) as in the scikit-learn mountain-car example.
    scale_inputs
        Standardise observations with a StandardScaler fitted on the same states as the samplers.
        Off by default, as in the dissertation (why: docs/design-notes.md).
    fit_episodes
        Random-policy episodes from the task's training starts whose visited states the scaler and
        samplers are fitted on (the dissertation: 10000 episodes of CartPole-v0; 100 give ~2000
        states on the cart-pole).
    fit_low, fit_high
        Instead, draw ``fit_samples`` observations uniformly from this box (one bound per
        observation component); empty: the random-policy states.
    fit_samples
        Observations drawn from the box.
    learning_rate
        Step size alpha of the TD update by episode: a number or a schedule
        (:mod:`loopfit.learn.schedules`; the dissertation: 0.1).
    epsilon
        Probability of a random action by episode, a number or a schedule (the
        dissertation: 0.1).
    gamma
        Discount; ``None`` takes the task's (the dissertation's code: 0.99).
    """

    n_components: int = 100
    kernel_gammas: tuple[float, ...] = (1.0,)
    scale_inputs: bool = False
    fit_episodes: int = 100
    fit_low: tuple[float, ...] = ()
    fit_high: tuple[float, ...] = ()
    fit_samples: int = 10000
    learning_rate: Schedule | float | dict[str, Any] = 0.1
    epsilon: Schedule | float | dict[str, Any] = 0.1
    gamma: float | None = None

    def __post_init__(self) -> None:
        for name in ("kernel_gammas", "fit_low", "fit_high"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        object.__setattr__(self, "learning_rate", make_schedule(self.learning_rate))
        object.__setattr__(self, "epsilon", make_schedule(self.epsilon))
        if self.n_components < 1 or not self.kernel_gammas:
            raise ValueError(
                f"need n_components >= 1 and at least one kernel gamma, got "
                f"{self.n_components!r}, {self.kernel_gammas!r}"
            )
        if not all(g > 0 and math.isfinite(g) for g in self.kernel_gammas):
            raise ValueError(f"kernel_gammas must be positive, got {self.kernel_gammas!r}")
        if len(self.fit_low) != len(self.fit_high) or not all(
            lo < hi for lo, hi in zip(self.fit_low, self.fit_high, strict=True)
        ):
            raise ValueError(
                "fit_low and fit_high must have the same length with low < high, got "
                f"{self.fit_low!r}, {self.fit_high!r}"
            )
        if self.fit_episodes < 1 or self.fit_samples < 2:
            raise ValueError(
                f"need fit_episodes >= 1 and fit_samples >= 2, got {self.fit_episodes!r}, "
                f"{self.fit_samples!r}"
            )
        if self.gamma is not None and not 0.0 < self.gamma <= 1.0:
            raise ValueError(
                f"gamma must lie in (0, 1] (or be None: the task's), got {self.gamma!r}"
            )


@dataclass(frozen=True)
class RBFFeatures:
    """The feature map phi(o) = sqrt(2 / D) cos(((o - mean) / scale) W + b) (module doc).

    ``mean`` and ``scale`` (d,) are a StandardScaler's (0 and 1 without scaling); ``weights``
    (d, D) and ``offsets`` (D,) the RBFSamplers' random weights and offsets side by side.
    """

    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray
    offsets: np.ndarray

    @property
    def size(self) -> int:
        return len(self.offsets)

    @classmethod
    def fit(
        cls,
        observations: np.ndarray,
        kernel_gammas: tuple[float, ...],
        n_components: int,
        scale_inputs: bool,
        rng: np.random.Generator,
    ) -> RBFFeatures:
        """Fit a StandardScaler and one RBFSampler per kernel gamma on ``observations``.

        Each sampler's ``random_state`` is an integer drawn from ``rng``.
        """
        from sklearn.kernel_approximation import RBFSampler
        from sklearn.preprocessing import StandardScaler

        obs = np.asarray(observations, dtype=np.float64)
        if scale_inputs:
            scaler = StandardScaler().fit(obs)
            mean, scale = scaler.mean_, scaler.scale_  # scale_ is 1 where a column is constant
            z = scaler.transform(obs)
        else:
            mean, scale, z = np.zeros(obs.shape[1]), np.ones(obs.shape[1]), obs
        samplers = [
            RBFSampler(
                gamma=g, n_components=n_components, random_state=int(rng.integers(2**31 - 1))
            ).fit(z)
            for g in kernel_gammas
        ]
        return cls(
            np.array(mean, dtype=np.float64),
            np.array(scale, dtype=np.float64),
            np.hstack([s.random_weights_ for s in samplers]).astype(np.float64),
            np.hstack([s.random_offset_ for s in samplers]).astype(np.float64),
        )

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """Features (B, D) of observations (B, d)."""
        z = (np.asarray(observations, dtype=np.float64) - self.mean) / self.scale
        projection = z @ self.weights
        projection += self.offsets
        np.cos(projection, out=projection)
        projection *= math.sqrt(2.0 / self.size)
        return projection


class RBFQController(DiscreteController):
    """argmin_k Q(o, a_k) with Q(o, a_k) = w_k . phi(o); ties go to the lowest index.

    ``weights`` (K, D) is used as given, not copied: the exploring controller of
    :class:`RBFQLearning` acts on the weights its TD updates change in place.
    """

    def __init__(self, features: RBFFeatures, weights: np.ndarray, actions: np.ndarray) -> None:
        super().__init__(actions)
        if weights.shape != (len(self.actions), features.size):
            raise ValueError(
                f"Q weights of shape {weights.shape} do not fit {len(self.actions)} actions x "
                f"{features.size} features"
            )
        self.features, self.weights = features, weights

    def q_values(self, observations: np.ndarray) -> np.ndarray:
        """Q(o, a_k) for every action, shape (B, K)."""
        return self.features(observations) @ self.weights.T

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        return self.q_values(observations).argmin(axis=1)


class RBFQLearning(OnlineLearner):
    """Semi-gradient Q-learning, TD(0), on RBF features (module doc).

    The scaler and samplers are fitted at construction (on random-policy states or a box, drawn from
    Generators seeded by ``seed``); the weights start at 0. :meth:`observe` takes one TD step per
    control cycle; the rows of a batched cycle (several episodes run together) take it together,
    their errors all computed with the weights before the cycle (with one episode per round, the
    dissertation's sequential update). :meth:`iterate` only counts the round's episodes for the
    schedules and returns the mean squared TD error of the round.

    Exploration is epsilon-greedy with the ``epsilon`` schedule at the current episode count;
    ``exploring_controller`` ignores its ``exploration`` argument (``LearnConfig.epsilon``).
    """

    name = "rbfq"

    def __init__(self, task: Task, config: RBFQConfig | None = None, seed: int = 0) -> None:
        self.config = cfg = config or RBFQConfig()
        self.task = task if cfg.gamma is None else dataclasses.replace(task, gamma=cfg.gamma)
        self.rng = np.random.default_rng(seed)
        self.features = RBFFeatures.fit(
            self.fitting_observations(),
            cfg.kernel_gammas,
            cfg.n_components,
            cfg.scale_inputs,
            self.rng,
        )
        self.weights = np.zeros((task.n_actions, self.features.size))
        self.iterations = 0
        self.episodes = 0  # episodes learned from (the schedules' t)
        self._observed: set[int] = set()
        self._td_squares, self._td_count = 0.0, 0

    def fitting_observations(self) -> np.ndarray:
        """The observations the scaler and samplers are fitted on (see the settings)."""
        cfg, task = self.config, self.task
        if cfg.fit_low:
            low, high = np.array(cfg.fit_low), np.array(cfg.fit_high)
            return self.rng.uniform(low, high, size=(cfg.fit_samples, len(low)))
        starts = task.sample_train_starts(self.rng, cfg.fit_episodes)
        rollout = run_episodes(
            task, RandomController(task.actions, self.rng), starts, task.train_cycles, rng=self.rng
        )
        data = rollout.transitions
        assert data is not None
        return task.observation(np.concatenate([starts, data.next_state]))

    # -- learning -------------------------------------------------------------------------
    def td_update(self, step: Step) -> np.ndarray:
        """One semi-gradient TD(0) step on the rows of ``step``; returns the TD errors (B',)."""
        if step.action_index is None or np.any(step.action_index < 0):
            raise ValueError("RBF Q-learning needs the actions of the task's action set")
        phi = self.features(step.observation)
        q_next = self.features(step.next_observation) @ self.weights.T
        # the rule of the NFQ family: it reads only cost, failure and terminal, which a Step has
        target = bootstrapped_targets(self.task, step, q_next.min(axis=1))  # type: ignore[arg-type]
        index = np.asarray(step.action_index)
        delta = target - np.einsum("bd,bd->b", phi, self.weights[index])
        alpha = self.config.learning_rate(self.episodes)  # type: ignore[operator]
        np.add.at(self.weights, index, alpha * delta[:, None] * phi)  # in place: see controller
        return delta

    def observe(self, step: Step) -> None:
        """Learn from one control cycle (:meth:`td_update`)."""
        delta = self.td_update(step)
        self._observed.update(int(e) for e in step.episode)
        self._td_squares += float(delta @ delta)
        self._td_count += len(delta)

    def iterate(self, transitions: Transitions, n: int = 1) -> float:
        """End a round: count its episodes; return its mean squared TD error (0.0: none)."""
        self.episodes += len(self._observed)
        self.iterations += 1
        mse = self._td_squares / self._td_count if self._td_count else 0.0
        self._observed, self._td_squares, self._td_count = set(), 0.0, 0
        return mse

    # -- acting and storage ---------------------------------------------------------------
    def controller(self) -> RBFQController:
        """The greedy policy of a snapshot of the weights."""
        return RBFQController(self.features, self.weights.copy(), self.task.actions)

    def exploring_controller(
        self, exploration: float, rng: np.random.Generator
    ) -> DiscreteController:
        """Epsilon-greedy on the live weights, epsilon from the schedule (not ``exploration``)."""
        epsilon = self.config.epsilon(self.episodes)  # type: ignore[operator]
        greedy = RBFQController(self.features, self.weights, self.task.actions)
        return epsilon_greedy(greedy, epsilon, rng)

    def networks(self) -> dict[str, ArrayModel]:
        f = self.features
        arrays = {
            "q_weights": self.weights,
            "input_mean": f.mean,
            "input_scale": f.scale,
            "sampler_weights": f.weights,
            "sampler_offsets": f.offsets,
        }
        settings = {
            "kernel_gammas": list(self.config.kernel_gammas),
            "n_components": self.config.n_components,
            "episodes": self.episodes,
        }
        return {"q": ArrayModel(MODEL_KIND, {k: v.copy() for k, v in arrays.items()}, settings)}

    def load_networks(self, networks: dict[str, ArrayModel]) -> None:
        """Continue from stored features and weights (and the schedules' episode count)."""
        model = networks["q"]
        self.features, self.weights = _unpack(model)
        self.episodes = int(model.settings.get("episodes", 0))

    @classmethod
    def controller_from_networks(
        cls, task: Task, networks: dict[str, ArrayModel]
    ) -> RBFQController:
        features, weights = _unpack(networks["q"])
        return RBFQController(features, weights, task.actions)


def _unpack(model: ArrayModel) -> tuple[RBFFeatures, np.ndarray]:
    if not isinstance(model, ArrayModel) or model.kind != MODEL_KIND:
        raise ValueError(f"expected a stored {MODEL_KIND!r} model, got {model!r:.80}")
    a = model.arrays
    features = RBFFeatures(
        a["input_mean"], a["input_scale"], a["sampler_weights"], a["sampler_offsets"]
    )
    return features, np.array(a["q_weights"], dtype=np.float64)
