"""Regions of state space as boxes per state dimension (CLS^2's xinit/xplus/xminus/xwork).

Each dimension has a lower and an upper bound; ``-inf``/``inf`` leave it unbounded. Bounds are
inclusive: ``low <= x <= high``. Dimensions named in ``angles`` hold angles in rad that are not
wrapped by the plant (a pole that turned over once has theta near 2 pi); membership wraps them
to [-pi, pi) first, so "upright" is one interval around 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """An axis-aligned box ``low <= x <= high`` in an n-dimensional state space.

    ``angles``: indices of dimensions compared after wrapping to [-pi, pi) (module doc); their
    bounds must lie in [-pi, pi].
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    angles: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        low = tuple(float(v) for v in self.low)
        high = tuple(float(v) for v in self.high)
        if len(low) != len(high):
            raise ValueError(f"Box bounds differ in length: low {low}, high {high}")
        for i, (lo, hi) in enumerate(zip(low, high, strict=True)):
            if np.isnan(lo) or np.isnan(hi) or lo > hi:
                raise ValueError(f"Box dimension {i}: need low <= high, got [{lo}, {hi}]")
        angles = tuple(int(i) for i in self.angles)
        for i in angles:
            if not 0 <= i < len(low):
                raise ValueError(f"Box angle dimension {i} is not one of 0..{len(low) - 1}")
            if low[i] < -np.pi or high[i] > np.pi:
                raise ValueError(
                    f"Box angle dimension {i}: bounds must lie in [-pi, pi], "
                    f"got [{low[i]}, {high[i]}]"
                )
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "angles", angles)

    @classmethod
    def from_bounds(
        cls,
        names: Sequence[str],
        bounds: Mapping[str, tuple[float, float] | float],
        angles: Sequence[str] = (),
    ) -> Box:
        """Build a box over the named state variables; unnamed ones are unbounded.

        A bound given as one number ``b`` means the symmetric interval ``[-b, b]``; the
        variables named in ``angles`` are wrapped before comparing (class doc).
        """
        unknown = (set(bounds) | set(angles)) - set(names)
        if unknown:
            raise KeyError(
                f"unknown state variable(s) {sorted(unknown)}; valid: {', '.join(names)}"
            )
        low, high = [], []
        for name in names:
            b = bounds.get(name, (-np.inf, np.inf))
            lo, hi = (-abs(b), abs(b)) if np.isscalar(b) else b
            low.append(lo)
            high.append(hi)
        return cls(tuple(low), tuple(high), tuple(list(names).index(a) for a in angles))

    @property
    def dim(self) -> int:
        return len(self.low)

    @property
    def is_bounded(self) -> bool:
        return bool(np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high)))

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask (B,) of the states of a batch ``x`` (B, n) inside the box.

        Only the bounded dimensions are compared (this runs every control cycle).
        """
        x = np.asarray(x)
        if x.shape[-1] != self.dim:
            raise ValueError(f"states have {x.shape[-1]} dimensions, the box has {self.dim}")
        inside = np.ones(x.shape[:-1], dtype=bool)
        for i, lo, hi in self._checks:
            column = x[..., i]
            if i in self.angles:
                column = np.mod(column + np.pi, 2.0 * np.pi) - np.pi
            if lo > -np.inf:
                inside &= column >= lo
            if hi < np.inf:
                inside &= column <= hi
        return inside

    @property
    def _checks(self) -> tuple[tuple[int, float, float], ...]:
        checks = self.__dict__.get("_checks_cache")
        if checks is None:
            checks = tuple(
                (i, lo, hi)
                for i, (lo, hi) in enumerate(zip(self.low, self.high, strict=True))
                if np.isfinite(lo) or np.isfinite(hi)
            )
            object.__setattr__(self, "_checks_cache", checks)
        return checks

    @property
    def _low(self) -> np.ndarray:
        return np.asarray(self.low)

    @property
    def _high(self) -> np.ndarray:
        return np.asarray(self.high)

    def centre(self) -> np.ndarray:
        """Centre of the box; unbounded dimensions contribute 0 (or their one finite bound)."""
        c = np.zeros(self.dim)
        for i, (lo, hi) in enumerate(zip(self.low, self.high, strict=True)):
            if np.isfinite(lo) and np.isfinite(hi):
                c[i] = 0.5 * (lo + hi)
            elif np.isfinite(lo) or np.isfinite(hi):
                c[i] = min(max(0.0, lo), hi)
        return c

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` states drawn uniformly from the box; every dimension must be bounded."""
        if not self.is_bounded:
            raise ValueError(f"cannot sample from an unbounded box {self}")
        return rng.uniform(self._low, self._high, size=(n, self.dim))
