"""Controller spec strings: a designed or learned controller named by a short string.

The command line (``loopfit compare``, ``loopfit collect``, ``loopfit learn --prior``) and the
configurations name controllers by these strings, parsed here, in one place:

* ``lqr``: discrete LQR on the plant linearised at its operating point, saturated;
* ``linear``: the linear cart-pole controller of Riedmiller 2005 ("Neural fitted Q iteration",
  ECML);
* ``analytic``: the task's analytical nonlinear controller (where it has one);
* ``pid``: the task's recorded PID preset (:mod:`loopfit.control.presets`); ``pid:FILE.json``
  a PID saved by :func:`loopfit.control.presets.save_pid`;
* ``run:DIR`` (or ``run:DIR:best``, ``run:DIR:latest``): the greedy policy of a
  ``loopfit learn`` run directory, its best policy by default;
* for collecting data only (:func:`loopfit.experiment.collect.collect`): ``random`` (uniform
  over the task's actions) and ``uniform`` (uniform over its input bounds, continuous).

:func:`loopfit.experiment.compare.resolve_controller` turns a spec into a controller for a task.
"""

from __future__ import annotations

from dataclasses import dataclass

SPECS_HELP = "lqr, linear, analytic, pid, pid:FILE.json, run:DIR[:best|latest]"
"""The spec strings of designed and learned controllers, as the error messages list them."""

COLLECTION_SPECS_HELP = f"random, uniform, {SPECS_HELP}"
"""The spec strings a collection of data takes (:func:`loopfit.experiment.collect.collect`)."""

_PLAIN = ("lqr", "linear", "analytic")
_COLLECTION = ("random", "uniform")
_WHICH = ("best", "latest")


@dataclass(frozen=True)
class ControllerSpec:
    """A parsed controller spec (module doc).

    kind
        ``lqr``, ``linear``, ``analytic``, ``pid``, ``run``, or for collection ``random``,
        ``uniform``.
    path
        The file of ``pid:FILE.json`` or the folder of ``run:DIR``; ``None`` otherwise.
    which
        The policy of a run: ``best`` (the default; the latest while there is no best) or
        ``latest``.
    """

    kind: str
    path: str | None = None
    which: str = "best"

    @classmethod
    def parse(cls, text: str, collection: bool = False) -> ControllerSpec:
        """The spec of ``text``; with ``collection``, ``random`` and ``uniform`` are valid too.
        An unknown spec is an error naming the valid ones."""
        kind, _, argument = text.strip().partition(":")
        valid = COLLECTION_SPECS_HELP if collection else SPECS_HELP
        if kind in _PLAIN or (collection and kind in _COLLECTION):
            if not argument:
                return cls(kind)
        elif kind == "pid":
            return cls(kind, argument or None)
        elif kind == "run" and argument:
            path, _, which = argument.partition(":")
            if which and which not in _WHICH:
                raise ValueError(
                    f"controller {text!r}: a run's policy is best or latest, got {which!r}"
                )
            return cls(kind, path, which or "best")
        raise ValueError(f"unknown controller {text!r}; valid: {valid}")

    def __str__(self) -> str:
        if self.kind == "run":
            return f"run:{self.path}" + ("" if self.which == "best" else f":{self.which}")
        return self.kind if self.path is None else f"{self.kind}:{self.path}"
