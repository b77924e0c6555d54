"""The batch learners by name, each with its settings dataclass, found in ``loopfit.learn``.

A learner registers itself by being defined: every module of ``loopfit.learn`` is imported on
first use, and every concrete :class:`~loopfit.learn.base.BatchLearner` subclass that sets its
own ``name`` and is built as ``cls(task, config, seed)`` (``config`` annotated with its settings
dataclass, e.g. ``config: NFQConfig | None = None``) is a learner under that name. Adding a
learner is adding its module; this one needs no edit.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import typing
from collections.abc import Iterator, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from loopfit.learn.base import BatchLearner
from loopfit.learn.fitting import AdamConfig, adam_seed
from loopfit.tasks.base import Task

_CONSTRUCTOR = ["task", "config", "seed"]
"""The parameters :func:`make_learner` builds a learner with."""


def _subclasses(cls: type) -> Iterator[type]:
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def _config_class(cls: type[BatchLearner]) -> type | None:
    """The settings dataclass of a learner built as ``cls(task, config, seed)``, else None."""
    if list(inspect.signature(cls.__init__).parameters)[1:] != _CONSTRUCTOR:
        return None  # built otherwise (FittedQEvaluation takes the policy it evaluates)
    hint = typing.get_type_hints(cls.__init__).get("config")
    options = typing.get_args(hint) or (hint,)
    found = [c for c in options if isinstance(c, type) and dataclasses.is_dataclass(c)]
    return found[0] if len(found) == 1 else None


def _discover() -> dict[str, tuple[str, str, str]]:
    package = __name__.rpartition(".")[0]
    for module in pkgutil.iter_modules([str(Path(__file__).parent)]):
        importlib.import_module(f"{package}.{module.name}")
    found: dict[str, tuple[str, str, str]] = {}
    for cls in _subclasses(BatchLearner):
        if not cls.__module__.startswith(f"{package}.") or "name" not in vars(cls):
            continue
        config = _config_class(cls)
        if inspect.isabstract(cls) or config is None:
            continue
        if cls.name in found:
            raise ValueError(f"two learners are named {cls.name!r}: {found[cls.name]} and {cls}")
        found[cls.name] = (cls.__module__, cls.__qualname__, config.__name__)
    return dict(sorted(found.items()))


class _Learners(Mapping[str, tuple[str, str, str]]):
    """learner name -> (module, learner class, settings class), discovered on first use."""

    def __init__(self) -> None:
        self._found: dict[str, tuple[str, str, str]] | None = None

    def _entries(self) -> dict[str, tuple[str, str, str]]:
        if self._found is None:
            self._found = _discover()
        return self._found

    def __getitem__(self, name: str) -> tuple[str, str, str]:
        return self._entries()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries())

    def __len__(self) -> int:
        return len(self._entries())


LEARNERS: Mapping[str, tuple[str, str, str]] = _Learners()
"""learner name -> (module, learner class, settings class), sorted by name."""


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

    ``options`` is ``None`` (the defaults), a mapping of the settings' fields (nested settings
    dataclasses, the Rprop settings say, from nested mappings; tuples from lists) or the
    settings dataclass itself. Unknown keys are a one-line error naming the key, the learner
    and the valid keys.
    """
    config_class = _entry(name)[1]
    if options is None:
        return config_class()
    if isinstance(options, config_class):
        return options
    if dataclasses.is_dataclass(options) or not isinstance(options, Mapping):
        raise TypeError(
            f"the settings of learner {name!r} must be a {config_class.__name__} or a mapping "
            f"of its fields, got {type(options).__name__}"
        )
    return build_dataclass(config_class, dict(options), learner=name)


def make_learner(name: str, task: Task, options: Any = None, seed: int = 0) -> BatchLearner:
    """A fresh learner ``name`` for ``task`` with settings ``options`` (dict or dataclass).

    ``seed`` is the run seed; the settings' sub-seeds left unset are derived from it
    (:func:`with_run_seed`).
    """
    settings = with_run_seed(learner_config(name, options), seed)
    return learner_class(name)(task, settings, seed=seed)


def with_run_seed(settings: Any, seed: int) -> Any:
    """``settings`` with every sub-seed left unset (``None``) derived from the run ``seed``.

    The only one today is :attr:`AdamConfig.seed <loopfit.learn.fitting.AdamConfig.seed>`,
    Adam's minibatch shuffling (:func:`~loopfit.learn.fitting.adam_seed`), wherever an
    ``AdamConfig`` sits in the settings. The network weights (the learner's own
    ``torch.Generator`` seeded with ``seed``) and the episodes (``default_rng([seed, k])``)
    take the run seed directly.
    """
    if isinstance(settings, AdamConfig):
        return settings if settings.seed is not None else replace(settings, seed=adam_seed(seed))
    if not dataclasses.is_dataclass(settings) or isinstance(settings, type):
        return settings
    changed = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        seeded = with_run_seed(value, seed)
        if seeded is not value:
            changed[f.name] = seeded
    return replace(settings, **changed) if changed else settings


def build_dataclass(
    cls: type, data: dict[str, Any], learner: str | None = None, at: str = ""
) -> Any:
    """``cls(**data)`` with nested dataclasses built from dicts and tuples from lists.

    An unknown key is an error naming it (dotted from the settings' top, ``rprop.epoch``),
    the ``learner`` and the valid keys.
    """
    valid = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(data) - set(valid)
    if unknown:
        names = sorted(f"{at}{key}" for key in unknown)
        whose = "" if learner is None else f" of learner {learner!r}"
        raise ValueError(
            f"unknown {cls.__name__} option(s) {names}{whose}; valid: {', '.join(sorted(valid))}"
        )
    hints = typing.get_type_hints(cls)
    values = {}
    for key, value in data.items():
        hint = hints.get(key)
        if dataclasses.is_dataclass(hint) and isinstance(value, dict):
            value = build_dataclass(hint, value, learner, f"{at}{key}.")  # type: ignore[arg-type]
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
