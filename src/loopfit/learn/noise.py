"""Exploration noise for continuous-action online learners, batched over running episodes.

DDPG (Lillicrap et al. 2016, sect. 3 and 7; the quadrotor altitude thesis, sect. 3.3.1) explores by
adding a noise process N to the actor's output, a_t = mu(s_t) + N_t. Two processes are offered:

* :class:`OrnsteinUhlenbeckNoise`, temporally correlated noise (Uhlenbeck & Ornstein 1930),
  discretised with the Euler-Maruyama step of the control cycle dt:

      x_{k+1} = x_k + theta (mu - x_k) dt + sigma sqrt(dt) eps_k,   eps_k ~ N(0, 1).

  It reverts to ``mu`` with time constant 1 / theta (seconds when dt is in seconds) and has the
  stationary variance sigma^2 / (2 theta) in continuous time (sigma^2 / (theta (2 - theta dt))
  exactly for the discrete recursion). Lillicrap et al. and the thesis use theta
  0.15, sigma 0.2 (dt 0.05 s on the pendulum): a stationary standard deviation of 0.37.
* :class:`GaussianNoise`, independent N(mu, sigma^2) per cycle (what NFQCA and later work such
  as TD3 use).

Both keep one state row per running episode: :meth:`reset` starts B episodes (the process at
its mean), :meth:`select` drops the ended ones, :meth:`sample` advances one control cycle. The
values are dimensionless; the learner scales them (DDPG: by the half-range of the input
bounds). Randomness comes from an explicit :class:`numpy.random.Generator`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal

import numpy as np

NoiseKind = Literal["ou", "gaussian"]


class NoiseProcess(ABC):
    """Noise of ``dim`` components for each of B running episodes (module docstring)."""

    def __init__(self, dim: int, rng: np.random.Generator) -> None:
        if not (isinstance(dim, int | np.integer) and dim >= 1):
            raise ValueError(f"dim must be an integer >= 1, got {dim!r}")
        self.dim, self.rng = int(dim), rng
        self.state: np.ndarray | None = None  # (B, dim) after reset

    def reset(self, n_episodes: int) -> None:
        """Start ``n_episodes`` new episodes (the process at its initial value)."""
        self.state = self.initial_state(int(n_episodes))

    def select(self, keep: np.ndarray) -> None:
        """Keep only the episodes where the boolean mask ``keep`` (B,) is True."""
        if self.state is not None:
            self.state = self.state[np.asarray(keep, dtype=bool)]

    def sample(self, n_episodes: int) -> np.ndarray:
        """The noise (B, dim) of the next control cycle of the B = ``n_episodes`` episodes.

        A process that was never reset is reset to B episodes first (using it outside
        :func:`loopfit.loop.run_episodes`); one that holds another number of episodes is an
        error, since rows would no longer belong to the same episode.
        """
        if self.state is None:
            self.reset(n_episodes)
        assert self.state is not None
        if len(self.state) != n_episodes:
            raise ValueError(
                f"the noise process holds {len(self.state)} episode(s), asked for {n_episodes}; "
                "call reset(B) at the start and select(keep) when episodes end"
            )
        self.state = self.step(self.state)
        return self.state.copy()

    @abstractmethod
    def initial_state(self, n_episodes: int) -> np.ndarray:
        """The state (B, dim) at the start of B episodes."""

    @abstractmethod
    def step(self, state: np.ndarray) -> np.ndarray:
        """The next state (B, dim), drawn from ``self.rng``."""


class OrnsteinUhlenbeckNoise(NoiseProcess):
    """x_{k+1} = x_k + theta (mu - x_k) dt + sigma sqrt(dt) N(0, 1), x_0 = mu per episode.

    ``theta`` in 1/s, ``dt`` in s (the control cycle), ``sigma`` in units of the noise per
    sqrt(s); Lillicrap et al. (2016) use theta 0.15, sigma 0.2. Needs theta dt < 1 (the
    recursion would overshoot its mean otherwise).
    """

    def __init__(
        self,
        dim: int,
        rng: np.random.Generator,
        theta: float = 0.15,
        sigma: float = 0.2,
        dt: float = 0.05,
        mu: float = 0.0,
    ) -> None:
        super().__init__(dim, rng)
        if not (math.isfinite(theta) and theta > 0):
            raise ValueError(f"OU theta must be a positive number (1/s), got {theta!r}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"OU dt must be a positive number of seconds, got {dt!r}")
        if theta * dt >= 1:
            raise ValueError(f"OU needs theta * dt < 1, got theta {theta!r} * dt {dt!r}")
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"OU sigma must be a number >= 0, got {sigma!r}")
        if not math.isfinite(mu):
            raise ValueError(f"OU mu must be finite, got {mu!r}")
        self.theta, self.sigma, self.dt, self.mu = float(theta), float(sigma), float(dt), float(mu)

    @property
    def stationary_std(self) -> float:
        """sigma / sqrt(2 theta): the continuous-time process's stationary standard deviation."""
        return self.sigma / math.sqrt(2 * self.theta)

    def initial_state(self, n_episodes: int) -> np.ndarray:
        return np.full((n_episodes, self.dim), self.mu)

    def step(self, state: np.ndarray) -> np.ndarray:
        drift = self.theta * (self.mu - state) * self.dt
        return state + drift + self.sigma * math.sqrt(self.dt) * self.rng.normal(size=state.shape)


class GaussianNoise(NoiseProcess):
    """Independent N(mu, sigma^2) in every cycle and component; nothing carries over."""

    def __init__(
        self, dim: int, rng: np.random.Generator, sigma: float = 0.1, mu: float = 0.0
    ) -> None:
        super().__init__(dim, rng)
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"Gaussian sigma must be a number >= 0, got {sigma!r}")
        if not math.isfinite(mu):
            raise ValueError(f"Gaussian mu must be finite, got {mu!r}")
        self.sigma, self.mu = float(sigma), float(mu)

    def initial_state(self, n_episodes: int) -> np.ndarray:
        return np.full((n_episodes, self.dim), self.mu)

    def step(self, state: np.ndarray) -> np.ndarray:
        return self.mu + self.sigma * self.rng.normal(size=state.shape)


@dataclass(frozen=True)
class NoiseConfig:
    """Which exploration noise and its parameters (dimensionless, as the learner scales it).

    kind
        ``"ou"`` (:class:`OrnsteinUhlenbeckNoise`) or ``"gaussian"`` (:class:`GaussianNoise`).
    sigma
        OU: the diffusion sigma (per sqrt(s)); Gaussian: the standard deviation.
    theta
        OU mean reversion rate in 1/s (Lillicrap et al. 2016: 0.15); unused by Gaussian noise.
    dt
        OU time step in s; ``None`` takes the task's control cycle (the thesis:
        0.05 s, the pendulum's). Unused by Gaussian noise.
    mu
        Mean the process reverts to (0: unbiased exploration).
    """

    kind: NoiseKind = "ou"
    sigma: float = 0.2
    theta: float = 0.15
    dt: float | None = None
    mu: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("ou", "gaussian"):
            raise ValueError(f"noise kind must be 'ou' or 'gaussian', got {self.kind!r}")
        # the processes check their parameters; building one here reports bad values early
        self.make(1, np.random.default_rng(0), 0.05 if self.dt is None else self.dt)

    def make(self, dim: int, rng: np.random.Generator, dt_s: float) -> NoiseProcess:
        """The configured process of ``dim`` components; ``dt_s`` is used when ``dt`` is None."""
        if self.kind == "gaussian":
            return GaussianNoise(dim, rng, sigma=self.sigma, mu=self.mu)
        dt = dt_s if self.dt is None else self.dt
        return OrnsteinUhlenbeckNoise(
            dim, rng, theta=self.theta, sigma=self.sigma, dt=dt, mu=self.mu
        )
