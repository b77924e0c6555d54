"""Discretising observations into the cells of a table (tabular Q-learning and SARSA).

A :class:`StateDiscretiser` maps a batch of observations (B, d) to integer cells (B,): one
bucket per observation variable, combined into a flat index in C order (the last variable
varies fastest, as indexing a NumPy array of shape ``buckets`` with the bucket tuple does), and
back to the per-variable buckets with :meth:`StateDiscretiser.unravel`. Three modes
(:class:`DiscretiserSettings`):

``"bounds"`` (Ali, cart-pole dissertation, appendix I: ``discretize_state``)
    Variable i with ``buckets[i]`` buckets between ``lower[i]`` and ``upper[i]`` (in the variable's
    own units) lands in bucket ``round((buckets[i] - 1) * (o - lower[i]) / (upper[i] - lower[i]))``,
    clipped into [0, buckets[i] - 1], so values beyond the bounds fall into the edge buckets. The
    rounding is round-half-to-even, as Python's ``round`` in the dissertation's code. The
    dissertation writes ``o + |lower|``, the same for ``lower <= 0``; loopfit writes ``o - lower``
    so that a positive lower bound means what it says. With 1 bucket a variable is left out (its
    bounds are not used). The two end buckets are half as wide as the inner ones (the rounding's
    centres lie at the bounds).
``"edges"``
    Explicit inner bin edges per variable, strictly increasing: with edges e_1 < ... < e_k a
    variable has k + 1 buckets, bucket j covering [e_j, e_{j+1}) (values below e_1 in bucket
    0, from e_k on in bucket k); no edges: 1 bucket (the variable is left out).
``"onehot"``
    One-hot (or any categorical score) observations of ``categories`` columns, the cell being
    the column of the largest entry (argmax): Gymnasium's Discrete observations as loopfit's
    Gymnasium tasks encode them (``gym/Taxi``: 500 states). An integer-coded categorical
    variable is ``"edges"`` with edges 0.5, 1.5, ...
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

#: the discretisation modes (module doc)
MODES = ("bounds", "edges", "onehot")


@dataclass(frozen=True)
class DiscretiserSettings:
    """What a :class:`StateDiscretiser` does (module doc); validated, YAML/JSON-friendly.

    mode
        ``"bounds"``, ``"edges"`` or ``"onehot"``.
    buckets, lower, upper
        ``"bounds"``: buckets per observation variable (>= 1) and the bounds in the variable's
        units (finite, lower < upper where buckets > 1).
    edges
        ``"edges"``: the inner bin edges of each variable, strictly increasing.
    categories
        ``"onehot"``: the number of columns (categories) of the one-hot observation.

    The fields another mode uses are ignored (reset to their defaults).
    """

    mode: str = "bounds"
    buckets: tuple[int, ...] = ()
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    edges: tuple[tuple[float, ...], ...] = ()
    categories: int = 0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(
                f"discretiser mode must be one of {', '.join(MODES)}; got {self.mode!r}"
            )
        set_ = object.__setattr__
        # the other modes' fields are not used: reset them, so equal settings compare equal
        for name, unused in (("buckets", ()), ("lower", ()), ("upper", ()), ("edges", ())):
            if self.mode != ("edges" if name == "edges" else "bounds"):
                set_(self, name, unused)
        if self.mode != "onehot":
            set_(self, "categories", 0)
        if self.mode == "bounds":
            buckets = _int_tuple("buckets", self.buckets)
            lower, upper = _float_tuple("lower", self.lower), _float_tuple("upper", self.upper)
            if not buckets:
                raise ValueError("a 'bounds' discretiser needs buckets for at least one variable")
            if len(lower) != len(buckets) or len(upper) != len(buckets):
                raise ValueError(
                    f"buckets, lower and upper need one entry per observation variable; got "
                    f"{len(buckets)} buckets, {len(lower)} lower and {len(upper)} upper bounds"
                )
            for i, (b, lo, hi) in enumerate(zip(buckets, lower, upper, strict=True)):
                if b < 1:
                    raise ValueError(f"buckets[{i}] must be >= 1 (1: leave it out), got {b}")
                if b > 1 and not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                    raise ValueError(
                        f"variable {i} with {b} buckets needs finite bounds lower < upper, "
                        f"got lower {lo!r}, upper {hi!r}"
                    )
            set_(self, "buckets", buckets)
            set_(self, "lower", lower)
            set_(self, "upper", upper)
        elif self.mode == "edges":
            if isinstance(self.edges, str) or not len(self.edges):
                raise ValueError(
                    "an 'edges' discretiser needs a list of inner bin edges per variable "
                    f"(e.g. [[-0.1, 0.1], [0.0]]), got {self.edges!r}"
                )
            edges = tuple(_float_tuple(f"edges[{i}]", e) for i, e in enumerate(self.edges))
            for i, e in enumerate(edges):
                if not all(math.isfinite(v) for v in e) or any(
                    b <= a for a, b in zip(e, e[1:], strict=False)
                ):
                    raise ValueError(
                        f"edges[{i}] must be finite and strictly increasing, got {list(e)}"
                    )
            set_(self, "edges", edges)
        else:
            if not isinstance(self.categories, int | np.integer) or self.categories < 2:
                raise ValueError(
                    f"a 'onehot' discretiser needs categories >= 2 (the observation's columns), "
                    f"got {self.categories!r}"
                )
            set_(self, "categories", int(self.categories))

    @property
    def shape(self) -> tuple[int, ...]:
        """Buckets per variable (``(categories,)`` for one-hot observations)."""
        if self.mode == "bounds":
            return self.buckets
        if self.mode == "edges":
            return tuple(len(e) + 1 for e in self.edges)
        return (self.categories,)

    @property
    def n_inputs(self) -> int:
        """The observation width d the discretiser expects."""
        return self.categories if self.mode == "onehot" else len(self.shape)

    def to_dict(self) -> dict[str, Any]:
        """JSON/YAML form (lists), read back by :meth:`from_dict`."""
        data = asdict(self)
        return {k: _lists(v) for k, v in data.items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DiscretiserSettings:
        valid = {"mode", "buckets", "lower", "upper", "edges", "categories"}
        unknown = set(data) - valid
        if unknown:
            raise ValueError(
                f"unknown discretiser setting(s) {sorted(unknown)}; "
                f"valid: {', '.join(sorted(valid))}"
            )
        return cls(**data)


class StateDiscretiser:
    """Observations (B, d) -> table cells (B,) and back to buckets (module doc)."""

    def __init__(self, settings: DiscretiserSettings) -> None:
        self.settings = settings
        self.shape = settings.shape
        self.n_inputs = settings.n_inputs
        self.n_cells = int(np.prod(self.shape))
        if settings.mode == "bounds":
            used = np.array(self.shape) > 1  # 1 bucket: left out, its bounds unused
            self._lower = np.where(used, np.array(settings.lower), 0.0)
            self._span = np.where(used, np.array(settings.upper) - self._lower, 1.0)
            self._top = np.array(self.shape) - 1

    # -- convenience constructors ----------------------------------------------------------
    @classmethod
    def from_bounds(
        cls, buckets: tuple[int, ...], lower: tuple[float, ...], upper: tuple[float, ...]
    ) -> StateDiscretiser:
        return cls(DiscretiserSettings("bounds", tuple(buckets), tuple(lower), tuple(upper)))

    @classmethod
    def from_edges(cls, edges: tuple[tuple[float, ...], ...]) -> StateDiscretiser:
        return cls(DiscretiserSettings("edges", edges=tuple(tuple(e) for e in edges)))

    @classmethod
    def onehot(cls, categories: int) -> StateDiscretiser:
        return cls(DiscretiserSettings("onehot", categories=categories))

    # -- mapping ---------------------------------------------------------------------------
    def buckets(self, observations: np.ndarray) -> np.ndarray:
        """Bucket of every variable, (B, len(shape)) int64 (one column for one-hot)."""
        obs = self._check(observations)
        mode = self.settings.mode
        if mode == "onehot":
            return obs.argmax(axis=1)[:, None]
        if mode == "edges":
            return np.stack(
                [
                    np.searchsorted(e, obs[:, i], side="right")
                    for i, e in enumerate(self.settings.edges)
                ],
                axis=1,
            ).astype(np.int64)
        # the dissertation's order of operations: (buckets - 1) * ((o - lower) / (upper - lower))
        scaled = np.rint(self._top * ((obs - self._lower) / self._span))
        return np.clip(scaled, 0, self._top).astype(np.int64)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """Flat cell index (B,) in [0, n_cells)."""
        buckets = self.buckets(observations)
        if buckets.shape[1] == 1:
            return buckets[:, 0]
        return np.ravel_multi_index(tuple(buckets.T), self.shape)

    def unravel(self, cells: np.ndarray) -> np.ndarray:
        """Per-variable buckets (B, len(shape)) of flat cells (B,)."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1)
        if np.any((cells < 0) | (cells >= self.n_cells)):
            raise ValueError(f"cells must lie in [0, {self.n_cells}), got {cells.tolist()}")
        return np.stack(np.unravel_index(cells, self.shape), axis=1)

    def _check(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] != self.n_inputs:
            raise ValueError(
                f"the discretiser ({self.settings.mode}, {self.n_inputs} observation columns) "
                f"needs observations of shape (B, {self.n_inputs}), got {obs.shape}"
            )
        if not np.all(np.isfinite(obs)):
            row = int(np.flatnonzero(~np.all(np.isfinite(obs), axis=1))[0])
            raise ValueError(f"observation {row} is not finite: {obs[row].tolist()}")
        return obs

    def __repr__(self) -> str:
        return f"StateDiscretiser({self.settings.mode}, shape={self.shape}, cells={self.n_cells})"


def _int_tuple(name: str, values: Any) -> tuple[int, ...]:
    try:
        items = tuple(values)
    except TypeError:
        raise ValueError(f"{name} must be a list of integers, got {values!r}") from None
    if not all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in items):
        raise ValueError(f"{name} must be a list of integers, got {list(items)}")
    return tuple(int(v) for v in items)


def _float_tuple(name: str, values: Any) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of numbers, got {values!r}") from None


def _lists(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_lists(v) for v in value]
    return value
