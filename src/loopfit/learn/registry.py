"""The batch learners by name, each with its settings dataclass, imported on first use."""

from __future__ import annotations

import dataclasses
import importlib
import typing
from typing import Any

from loopfit.learn.base import BatchLearner
from loopfit.tasks.base import Task

#: learner name -> (module, learner class, settings class)
LEARNERS: dict[str, tuple[str, str, str]] = {
    "nfq": ("loopfit.learn.nfq", "NFQ", "NFQConfig"),
    "nfqca": ("loopfit.learn.nfqca", "NFQCA", "NFQCAConfig"),
    "nfvi": ("loopfit.learn.value_iteration", "NFVI", "NFVIConfig"),
    "nfpi": ("loopfit.learn.policy_iteration", "NFPI", "NFPIConfig"),
    "qlearning": ("loopfit.learn.tabular", "QLearning", "TabularConfig"),
    "sarsa": ("loopfit.learn.tabular", "SARSA", "TabularConfig"),
    "reinforce": ("loopfit.learn.reinforce", "REINFORCE", "REINFORCEConfig"),
    "rbfq": ("loopfit.learn.rbf_q", "RBFQLearning", "RBFQConfig"),
    "ddpg": ("loopfit.learn.ddpg", "DDPG", "DDPGConfig"),
}


def _entry(name: str) -> tuple[Any, Any]:
    if name not in LEARNERS:
        raise ValueError(f"unknown learner {name!r}; valid: {', '.join(LEARNERS)}")
    module, learner, config = LEARNERS[name]
    loaded = importlib.import_module(module)
    return getattr(loaded, learner), getattr(loaded, config)


def learner_class(name: str) -> type[BatchLearner]:
    """The class of the learner registered as ``name``."""
    return _entry(name)[0]


def learner_config(name: str, options: dict[str, Any] | Any | None = None) -> Any:
    """The settings of learner ``name`` from a (nested) dict of options, validated.

    Unknown keys are an error naming the valid ones; nested settings dataclasses (the Rprop
    settings, say) are built from nested dicts, tuples from lists.
    """
    config_class = _entry(name)[1]
    if options is None:
        return config_class()
    if isinstance(options, config_class):
        return options
    return build_dataclass(config_class, dict(options))


def make_learner(name: str, task: Task, options: Any = None, seed: int = 0) -> BatchLearner:
    """A fresh learner ``name`` for ``task`` with settings ``options`` (dict or dataclass)."""
    return learner_class(name)(task, learner_config(name, options), seed=seed)


def build_dataclass(cls: type, data: dict[str, Any]) -> Any:
    """``cls(**data)`` with nested dataclasses built from dicts and tuples from lists."""
    valid = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(data) - set(valid)
    if unknown:
        raise ValueError(
            f"unknown {cls.__name__} option(s) {sorted(unknown)}; valid: {', '.join(sorted(valid))}"
        )
    hints = typing.get_type_hints(cls)
    values = {}
    for key, value in data.items():
        hint = hints.get(key)
        if dataclasses.is_dataclass(hint) and isinstance(value, dict):
            value = build_dataclass(hint, value)  # type: ignore[arg-type]
        elif isinstance(value, list):
            value = tuple(value)
        values[key] = value
    return cls(**values)


def to_plain(config: Any) -> dict[str, Any]:
    """A settings dataclass as plain YAML-friendly data (tuples as lists)."""

    def plain(value: Any) -> Any:
        if isinstance(value, tuple | list):
            return [plain(v) for v in value]
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        return value

    return plain(dataclasses.asdict(config))
