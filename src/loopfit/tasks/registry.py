"""Named task registry: ``make_task("cartpole-regulator")`` builds a fresh task by name.

A task family registers its factories with :func:`register_task` in its module under
``loopfit.tasks``; :func:`discover_tasks` (run when ``loopfit.tasks`` is imported) imports every
module of the package, so a new family needs no edit elsewhere.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from pathlib import Path

from loopfit.tasks.base import Task

_REGISTRY: dict[str, Callable[[], Task]] = {}


def register_task(name: str) -> Callable[[Callable[[], Task]], Callable[[], Task]]:
    """Decorator that registers a zero-argument task factory under ``name``."""

    def decorate(factory: Callable[[], Task]) -> Callable[[], Task]:
        if name in _REGISTRY:
            raise ValueError(f"task {name!r} is registered twice")
        _REGISTRY[name] = factory
        return factory

    return decorate


def task_names() -> list[str]:
    return sorted(_REGISTRY)


def make_task(name: str) -> Task:
    """Build the registered task ``name``; unknown names raise with the list of valid ones."""
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown task {name!r}; valid: {', '.join(task_names())}") from None
    return factory()


def judging_task(task: Task) -> Task:
    """The task ``task``'s policies are judged on: the registered task it names as
    ``judged_on`` (a variant's base task), else ``task`` itself."""
    return task if task.judged_on is None else make_task(task.judged_on)


def discover_tasks() -> None:
    """Import every module of ``loopfit.tasks``, so that each family's factories register."""
    package = __name__.rpartition(".")[0]
    for module in pkgutil.iter_modules([str(Path(__file__).parent)]):
        importlib.import_module(f"{package}.{module.name}")
