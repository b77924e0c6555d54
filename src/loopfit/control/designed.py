"""Designed controllers by kind: the constructors that task profiles name.

A task's profile lists the kinds of its designed controllers
(:attr:`loopfit.tasks.profile.TaskProfile.designed`); each controller module registers the
kinds it provides beside its class with :func:`register_designed`, and
:func:`designed_controller` builds one for a task. ``lqr=True`` marks a kind that is the task's
LQR (what ``loopfit compare --controllers lqr`` runs).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from loopfit.control.base import Controller
from loopfit.tasks.base import Task

Build = Callable[[Task], Controller]


@dataclass(frozen=True)
class DesignedKind:
    """A registered kind: its label in comparison tables and how to build it for a task."""

    kind: str
    label: str
    build: Build
    lqr: bool = False


_KINDS: dict[str, DesignedKind] = {}


def register_designed(kind: str, label: str, *, lqr: bool = False) -> Callable[[Build], Build]:
    """Decorator that registers ``build(task) -> Controller`` as designed controller ``kind``."""

    def decorate(build: Build) -> Build:
        if kind in _KINDS:
            raise ValueError(f"designed controller kind {kind!r} is registered twice")
        _KINDS[kind] = DesignedKind(kind, label, build, lqr)
        return build

    return decorate


def designed_kind(kind: str) -> DesignedKind:
    """The registered kind ``kind``; unknown kinds raise with the list of known ones."""
    try:
        return _KINDS[kind]
    except KeyError:
        raise KeyError(
            f"unknown designed controller kind {kind!r}; known: {', '.join(sorted(_KINDS))}"
        ) from None


def designed_controller(task: Task, kind: str) -> tuple[str, Controller]:
    """(label, controller) of designed controller ``kind`` for ``task``, as its profile says."""
    if kind not in task.profile.designed:
        listed = ", ".join(task.profile.designed) or "none"
        raise ValueError(
            f"task {task.name!r} has no designed controller {kind!r}; its profile lists: {listed}"
        )
    entry = designed_kind(kind)
    return entry.label, entry.build(task)
