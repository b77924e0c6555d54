"""Schedules for exploration rates and learning rates of the online learners, by episode.

``ConstantSchedule`` (the Taxi epsilon 0.1 or 0.2 of the quadrotor altitude thesis),
``ExponentialSchedule`` v(t) = max(floor, start e^(-t / T)) (the thesis: 0.2
e^(-t/5000)) and ``LogSchedule`` v(t) = max(floor, min(1, 1 - log10((t + 1) / decay))) (the
cart-pole code of Ali, cart-pole dissertation, appendix I: ``get_epsilon`` / ``get_learning_rate``
with decay 25 and floor 0.1). ``t`` counts episodes from 0. All are frozen dataclasses whose
``kind`` field names them, so that ``dataclasses.asdict`` of a learner's settings writes them to
YAML as ``{"kind": "exponential", "start": 0.2, "time_constant": 5000, "floor": 0.0}`` and
:func:`make_schedule` reads them back.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass(frozen=True)
class ConstantSchedule:
    """v(t) = value."""

    value: float
    kind: str = field(default="constant", init=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.value) and self.value >= 0):
            raise ValueError(f"ConstantSchedule value must be finite and >= 0, got {self.value!r}")

    def __call__(self, t: int) -> float:
        return self.value


@dataclass(frozen=True)
class ExponentialSchedule:
    """v(t) = max(floor, start * exp(-t / time_constant))."""

    start: float
    time_constant: float
    floor: float = 0.0
    kind: str = field(default="exponential", init=False)

    def __post_init__(self) -> None:
        if not (self.start >= 0 and self.time_constant > 0 and 0 <= self.floor <= self.start):
            raise ValueError(
                "ExponentialSchedule needs start >= 0, time_constant > 0, 0 <= floor <= start; "
                f"got {self.start!r}, {self.time_constant!r}, {self.floor!r}"
            )

    def __call__(self, t: int) -> float:
        return max(self.floor, self.start * math.exp(-t / self.time_constant))


@dataclass(frozen=True)
class LogSchedule:
    """v(t) = max(floor, min(1, 1 - log10((t + 1) / decay))) (Ali, cart-pole dissertation)."""

    decay: float = 25.0
    floor: float = 0.1
    kind: str = field(default="log", init=False)

    def __post_init__(self) -> None:
        if not (self.decay > 0 and 0 <= self.floor <= 1):
            raise ValueError(
                f"LogSchedule needs decay > 0 and floor in [0, 1], got {self.decay!r}, "
                f"{self.floor!r}"
            )

    def __call__(self, t: int) -> float:
        return max(self.floor, min(1.0, 1.0 - math.log10((t + 1) / self.decay)))


Schedule = ConstantSchedule | ExponentialSchedule | LogSchedule
SCHEDULES: dict[str, type] = {
    "constant": ConstantSchedule,
    "exponential": ExponentialSchedule,
    "log": LogSchedule,
}


def make_schedule(spec: Schedule | float | dict[str, Any]) -> Schedule:
    """A schedule from itself, a number (constant) or a dict with ``kind`` and its fields."""
    if isinstance(spec, ConstantSchedule | ExponentialSchedule | LogSchedule):
        return spec
    if isinstance(spec, int | float):
        return ConstantSchedule(float(spec))
    if isinstance(spec, dict):
        fields = dict(spec)
        kind = fields.pop("kind", None)
        if kind not in SCHEDULES:
            raise ValueError(f"unknown schedule kind {kind!r}; valid: {', '.join(SCHEDULES)}")
        try:
            return SCHEDULES[kind](**fields)
        except TypeError as error:
            raise ValueError(f"bad fields for a {kind} schedule: {error}") from None
    raise ValueError(f"a schedule is a number or a dict with 'kind', got {spec!r}")


def schedule_dict(schedule: Schedule) -> dict[str, Any]:
    """The YAML form of a schedule (inverse of :func:`make_schedule`)."""
    return asdict(schedule)
