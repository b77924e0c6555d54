"""Noise models for a task's input and observation (``Task.input_noise``, ``observation_noise``).

Each is a frozen dataclass called as ``noise(values, rng)`` on a batch (B, k); the scale is given
per column or as one number for all columns. Randomness comes only from the Generator passed in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


def _as_scale(value: float | tuple[float, ...], label: str) -> tuple[float, ...]:
    scale = tuple(float(v) for v in np.atleast_1d(value))
    if not scale or not all(np.isfinite(v) and v >= 0 for v in scale):
        raise ValueError(f"{label} must be finite and >= 0, got {value!r}")
    return scale


@dataclass(frozen=True)
class UniformNoise:
    """Adds U[-amplitude, +amplitude] per column (the pole's +-10 N input noise, NFQ 2005)."""

    amplitude: float | tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _as_scale(self.amplitude, "amplitude"))

    def __call__(self, values: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        a = np.asarray(self.amplitude)
        return values + rng.uniform(-1.0, 1.0, size=np.shape(values)) * a


@dataclass(frozen=True)
class GaussianNoise:
    """Adds N(0, std^2) per column (measurement noise)."""

    std: float | tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "std", _as_scale(self.std, "std"))

    def __call__(self, values: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return values + rng.standard_normal(np.shape(values)) * np.asarray(self.std)


@dataclass(frozen=True)
class NoiseSum:
    """Applies each of ``parts`` in turn: the sum of independent perturbations (a task's own
    measurement noise plus the sensor noise of a robustness test)."""

    parts: tuple[Callable[[np.ndarray, np.random.Generator], np.ndarray], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", tuple(self.parts))
        if not self.parts or not all(callable(p) for p in self.parts):
            raise ValueError(f"NoiseSum needs one or more noise callables, got {self.parts!r}")

    def __call__(self, values: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for part in self.parts:
            values = part(values, rng)
        return values
