"""Learning configurations as data: a frozen dataclass holding the learner's typed settings,
round-tripping through YAML."""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from loopfit.experiment.controllers import ControllerSpec
from loopfit.learn.registry import LEARNERS, learner_class, learner_config, to_plain
from loopfit.tasks.base import Task
from loopfit.tasks.registry import make_task


@dataclass(frozen=True)
class LearnConfig:
    """One learning run with iterative collection.

    The loop of Riedmiller 2005 and Riedmiller et al. 2009, sect. 3.2: after each round of
    ``episodes_per_round`` training episodes (1: Riedmiller 2005's iterative greedy collection),
    ``iterations_per_episode`` learner iterations run on all transitions so far, then the greedy
    policy is evaluated on the task's test set.

    learner
        ``nfq`` (default), ``nfqca`` (continuous actions), ``nfvi`` (fitted value iteration with
        the plant model) or ``nfpi`` (fitted policy iteration); see :mod:`loopfit.learn`. The
        online baselines ``qlearning``, ``sarsa``, ``rbfq``, ``reinforce`` and ``ddpg``
        (:mod:`loopfit.learn.online`, docs/online.md) learn during every episode with their own
        exploration; ``epsilon`` and ``greedy_per_round`` then mean what each one documents.
    settings
        That learner's own settings, the dataclass the learner registry names for it
        (:data:`loopfit.learn.registry.LEARNERS`: ``NFQConfig``, ``NFQCAConfig``,
        ``NFVIConfig``, ...); ``None`` gives its defaults, a (nested) mapping of its fields is
        built into it, e.g. ``{"critic_hidden": [20, 20]}``.

    episodes
        Training episodes to collect.
    iterations_per_episode
        NFQ iterations after each episode (k). 3 by default: each iteration is one Bellman
        backup, and with gamma 0.95 one per episode leaves the initial network's values in
        the targets for a hundred episodes (docs/benchmarks.md).
    seed
        The run seed. Every stochastic piece takes it or a seed derived from it: the network's
        initial weights (the learner's ``torch.Generator`` seeded with ``seed``), episode k's
        training start, exploration and noise (``numpy.random.default_rng([seed, k])``),
        Adam's minibatch shuffling when the settings leave ``adam.seed`` unset
        (:func:`loopfit.learn.fitting.adam_seed`, a ``SeedSequence`` child of ``seed``),
        and Fitted Q Evaluation in an offline run (``seed``).
    epsilon
        Exploration strength during collection (0: purely greedy): the probability of a random
        action for the discrete learners, the standard deviation of the Gaussian noise on the
        policy output as a fraction of half the input range for NFQCA.
    episodes_per_round, greedy_per_round
        Batch sampling (Riedmiller et al. 2009, case study III): collect ``episodes_per_round``
        episodes with the same policy before relearning, the first ``greedy_per_round`` of them
        greedily (for judging the policy) and the rest with exploration ``epsilon`` (for diversity).
    growing_starts, growing_starts_from
        Growing start-state sets (Riedmiller, Neural RL for Control (lecture slides)): over the
        first ``growing_starts`` episodes the training start box grows linearly from the fraction
        ``growing_starts_from`` of its size around the goal centre (the box centre when the goal
        lies outside it) to the full box.
    evaluate_every
        Evaluate the greedy policy after every n-th episode (1: the protocol of Riedmiller 2005).
    gamma
        Discount factor; ``None`` keeps the task's own.
    train_cycles
        Length of a training episode in control cycles; ``None`` keeps the task's own. The
        lecture slides choose it per task (N); longer episodes show slow drifts that short ones end
        before. The test set's length (``test_cycles``) is never changed.
    prior, prior_episodes
        Collect the first ``prior_episodes`` episodes with a designed controller instead of the
        greedy policy (the lecture slides: "from a prior controller"); ``prior`` is a controller
        spec of ``loopfit compare`` (``lqr``, ``pid``, ``pid:FILE.json``, ``run:DIR``), mapped onto
        the task's action set.
    initial_data
        Stored transitions (a .parquet or a run folder) to start from, relabelled for this
        task (the lecture slides: swing-up data reused for balancing); new episodes follow them.
    stop_eval_on_failure
        Stop a test-set evaluation at its first failure: a policy that fails once cannot
        succeed, so its remaining cycles are not run (its figures are then marked incomplete).
    """

    task: str = "cartpole-regulator"
    episodes: int = 500
    seed: int = 0
    iterations_per_episode: int = 3
    epsilon: float = 0.0
    evaluate_every: int = 1
    gamma: float | None = None
    train_cycles: int | None = None
    stop_eval_on_failure: bool = True
    prior: str | None = None
    prior_episodes: int = 0
    initial_data: str | None = None
    episodes_per_round: int = 1
    greedy_per_round: int = 0
    growing_starts: int = 0
    growing_starts_from: float = 0.1
    learner: str = "nfq"
    settings: Any = None

    def __post_init__(self) -> None:
        for name in ("episodes", "iterations_per_episode", "evaluate_every", "episodes_per_round"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.gamma is not None and not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must lie in (0, 1], got {self.gamma!r}")
        if self.train_cycles is not None and (
            not isinstance(self.train_cycles, int) or self.train_cycles < 1
        ):
            raise ValueError(
                f"train_cycles must be an integer >= 1 or None, got {self.train_cycles!r}"
            )
        if self.prior_episodes < 0 or (self.prior_episodes > 0) != (self.prior is not None):
            raise ValueError(
                "give prior and prior_episodes >= 1 together (or neither), got "
                f"{self.prior!r}, {self.prior_episodes!r}"
            )
        if self.prior is not None:
            ControllerSpec.parse(self.prior)  # an unknown spec fails here, naming the valid ones
        if not 0.0 <= self.epsilon <= 1.0:
            raise ValueError(f"epsilon must lie in [0, 1], got {self.epsilon!r}")
        if not 0 <= self.greedy_per_round <= self.episodes_per_round:
            raise ValueError(
                f"greedy_per_round must lie in [0, episodes_per_round={self.episodes_per_round}],"
                f" got {self.greedy_per_round!r}"
            )
        if self.growing_starts < 0 or not 0.0 < self.growing_starts_from <= 1.0:
            raise ValueError(
                "need growing_starts >= 0 and growing_starts_from in (0, 1], got "
                f"{self.growing_starts!r}, {self.growing_starts_from!r}"
            )
        if self.learner not in LEARNERS:
            raise ValueError(f"unknown learner {self.learner!r}; valid: {', '.join(LEARNERS)}")
        # the learner's typed settings; unknown or invalid ones fail here, naming the valid ones
        object.__setattr__(self, "settings", learner_config(self.learner, self.settings))
        _warn_of_unused_exploration(self.learner, self.settings, self.epsilon)

    def learner_settings(self) -> Any:
        """The settings dataclass of the configured learner (:attr:`settings`)."""
        return self.settings

    def make_task(self, task: Task | None = None) -> Task:
        """The configured task (or ``task``, built by the caller), with the discount factor
        and the training episode length overridden where ``gamma`` and ``train_cycles`` are
        set."""
        task = make_task(self.task) if task is None else task
        overrides = {"gamma": self.gamma, "train_cycles": self.train_cycles}
        return dataclasses.replace(task, **{k: v for k, v in overrides.items() if v is not None})

    def as_dict(self) -> dict[str, Any]:
        """The configuration as plain YAML-friendly data, the settings under ``settings``."""
        return to_plain(self)

    to_dict = as_dict

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LearnConfig:
        """The configuration of a mapping (:meth:`as_dict`'s, or the earlier format whose
        learner settings sit under ``nfq:`` or ``options:``, :func:`upgraded`). An unknown key
        is an error naming it and the valid ones."""
        data = upgraded(data)
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            valid_keys = ", ".join(sorted(valid))
            raise ValueError(
                f"unknown LearnConfig option(s) {sorted(unknown)}; valid: {valid_keys}"
            )
        return cls(**data)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump(self.to_dict(), sort_keys=False))

    @classmethod
    def load(cls, path: str | Path) -> LearnConfig:
        return cls.from_dict(yaml.safe_load(Path(path).read_text()) or {})


def setting_differences(
    requested: Mapping[str, Any], stored: Mapping[str, Any], prefix: str = ""
) -> list[str]:
    """Every setting ``requested`` names whose value differs from ``stored``'s, as
    ``"name: value (the run's: value)"``; nested mappings (``settings``) key by key, dotted."""
    found = []
    for key, value in requested.items():
        name, other = f"{prefix}{key}", stored.get(key)
        if isinstance(value, Mapping) and isinstance(other, Mapping):
            found += setting_differences(value, other, f"{name}.")
        elif _plain(value) != _plain(other):
            found.append(f"{name}: {_plain(value)!r} (the run's: {_plain(other)!r})")
    return found


def _plain(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def resumed_config(stored: LearnConfig, requested: LearnConfig, done: int) -> LearnConfig:
    """The configuration a resumed run goes on with: ``stored``, with ``requested``'s
    episodes. Every other setting defines the run and must be equal; fewer episodes than the
    ``done`` ones are refused. The errors name each setting with both values."""
    wanted = {k: v for k, v in requested.as_dict().items() if k != "episodes"}
    changed = setting_differences(wanted, stored.as_dict())
    if changed:
        raise ValueError(
            "a resumed run keeps the settings it was started with; only episodes may change: "
            + "; ".join(changed)
        )
    if requested.episodes < done:
        raise ValueError(
            f"episodes {requested.episodes} is fewer than the {done} the run has done; "
            "give more to continue it"
        )
    return dataclasses.replace(stored, episodes=requested.episodes)


def merged_settings(base: dict[str, Any], update: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``update``'s values, nested dicts (``settings: {rprop: ...}``) merged key by
    key."""
    merged = dict(base)
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merged_settings(merged[key], value)
        else:
            merged[key] = value
    return merged


def upgraded(data: Mapping[str, Any]) -> dict[str, Any]:
    """A LearnConfig mapping in today's format: learner settings under ``settings``.

    Run directories and configuration files written before typed settings hold NFQ's settings
    under ``nfq:`` and every other learner's under ``options:`` (and often both keys, the unused
    one at its defaults): the one the learner used moves under ``settings`` (merged below any
    ``settings`` given too), the other is dropped. A mapping without either key is returned as
    is (as a copy).
    """
    data = dict(data)
    nfq, options = data.pop("nfq", None), data.pop("options", None)
    if nfq is None and options is None:
        return data
    learner = data.get("learner", "nfq")
    if learner == "nfq" and options:
        raise ValueError(
            "the nfq learner's settings go under `settings` (formerly `nfq`), not `options`"
        )
    legacy = (nfq if learner == "nfq" else options) or {}
    data["settings"] = merged_settings(dict(legacy), dict(data.get("settings") or {}))
    return data


def _warn_of_unused_exploration(learner: str, settings: Any, epsilon: float) -> None:
    """Warn when a batch learner's own ``exploration`` setting (NFQCA's) is changed: the
    learning loop explores with ``epsilon``, the setting is only ``exploring_controller``'s
    default."""
    if learner_class(learner).online or not hasattr(settings, "exploration"):
        return
    if settings.exploration != learner_config(learner).exploration:
        warnings.warn(
            f"{type(settings).__name__}'s `exploration` setting is only the default of "
            "exploring_controller(); the learning loop explores with `epsilon` (--epsilon), "
            f"here {epsilon!r}",
            UserWarning,
            stacklevel=4,
        )
