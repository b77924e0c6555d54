"""Tuning controller gains: the genetic algorithm of the quadrotor altitude thesis, and a
multi-objective variant.

The genetic algorithm of the thesis, sect. 4.3.2 (after its refs. [42], [43]): a
population of 50 gain vectors over 60 generations; each child is made from a parent picked by
tournament, with probability 0.6 a *single arithmetic recombination* with a second parent (one
randomly chosen gene becomes the mean of the parents' genes, Eiben & Smith 2015 sect. 4.4.2) and
with probability 0.4 a *mutation* adding N(0, 0.05) to one randomly chosen gene; the best 5 % (3 of
50, rounded up) pass unchanged to the next generation (elitism). Fitness is minimised. The thesis
does not name its parent selection; a tournament of 3 is our choice.

Genes are gains divided by a per-gene ``scale``, so that sigma 0.05 means the same for a gain
near 1 (the thesis's normalised PID) and for one near 100 (a PID that outputs pwm directly).

:func:`pid_fitness` evaluates a whole population in one batched closed-loop run (per-episode
PID gains), with the thesis's fitness: the mean squared error of one variable over all cycles of
all evaluation cases; after a failure the failed state's error is held for the rest of the
episode, so failing early is never cheap.

:func:`tune_pid_pareto` trades settling time, overshoot and steady-state error with Optuna's
NSGA-II sampler (the thesis's future work) instead of a hand-written NSGA-II.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from loopfit import loop
from loopfit.control.pid import PIDSetup
from loopfit.metrics import response_metrics
from loopfit.tasks.base import Task

Fitness = Callable[[np.ndarray], np.ndarray]
"""Maps a population of genomes (P, G) to fitness values (P,), lower is better."""


@dataclass(frozen=True)
class GAConfig:
    """Settings of the genetic algorithm; defaults from the thesis, sect.
    4.3.2."""

    population: int = 50
    generations: int = 60
    mutation_sigma: float = 0.05
    p_mutation: float = 0.4
    p_crossover: float = 0.6
    elite_fraction: float = 0.05
    tournament: int = 3

    def __post_init__(self) -> None:
        if self.population < 2 or self.generations < 1 or self.tournament < 1:
            raise ValueError(
                "need population >= 2, generations >= 1 and tournament >= 1, got "
                f"{self.population}, {self.generations}, {self.tournament}"
            )
        for name in ("p_mutation", "p_crossover", "elite_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)!r}")
        if not self.mutation_sigma > 0:
            raise ValueError(f"mutation_sigma must be positive, got {self.mutation_sigma!r}")

    @property
    def elites(self) -> int:
        return int(np.ceil(self.elite_fraction * self.population))


@dataclass(frozen=True)
class GAResult:
    """The best genome, its fitness, and the best and mean fitness of every generation."""

    best: np.ndarray
    best_fitness: float
    history_best: np.ndarray
    history_mean: np.ndarray
    population: np.ndarray = field(repr=False)


def genetic_algorithm(
    fitness: Fitness,
    initial: np.ndarray,
    config: GAConfig | None = None,
    seed: int = 0,
) -> GAResult:
    """Minimise ``fitness`` from an initial population (P, G) (see the module doc).

    Reproducible: the same ``seed`` and fitness give the same result.
    """
    cfg = config or GAConfig()
    rng = np.random.default_rng(seed)
    pop = np.array(initial, dtype=np.float64)
    if pop.ndim != 2 or len(pop) != cfg.population:
        raise ValueError(
            f"initial population must have shape ({cfg.population}, G), got {pop.shape}"
        )
    genes = pop.shape[1]
    scores = np.asarray(fitness(pop), dtype=np.float64)
    best_hist, mean_hist = [scores.min()], [scores.mean()]
    for _ in range(cfg.generations):
        order = np.argsort(scores, kind="stable")
        children = [pop[i].copy() for i in order[: cfg.elites]]
        while len(children) < cfg.population:
            child = pop[_tournament(rng, scores, cfg.tournament)].copy()
            if rng.random() < cfg.p_crossover:
                other = pop[_tournament(rng, scores, cfg.tournament)]
                g = rng.integers(genes)
                child[g] = 0.5 * (child[g] + other[g])
            if rng.random() < cfg.p_mutation:
                child[rng.integers(genes)] += rng.normal(0.0, cfg.mutation_sigma)
            children.append(child)
        pop = np.array(children)
        scores = np.asarray(fitness(pop), dtype=np.float64)
        best_hist.append(scores.min())
        mean_hist.append(scores.mean())
    i = int(np.argmin(scores))
    return GAResult(pop[i].copy(), float(scores[i]), np.array(best_hist), np.array(mean_hist), pop)


def _tournament(rng: np.random.Generator, scores: np.ndarray, size: int) -> int:
    entrants = rng.integers(0, len(scores), size=size)
    return int(entrants[np.argmin(scores[entrants])])


def pid_fitness(
    task: Task,
    setup: PIDSetup,
    starts: np.ndarray,
    cycles: int,
    variable: str,
    target: float = 0.0,
) -> Fitness:
    """The thesis's fitness: mean squared error of ``variable`` over the evaluation cases.

    All genomes x all ``starts`` run as one batch of P * S episodes of ``cycles`` cycles.
    """
    index = task.plant.state_index(variable)
    S = len(starts)

    def fitness(genomes: np.ndarray) -> np.ndarray:
        P = len(genomes)
        gains = np.repeat(setup.gains(genomes), S, axis=0)  # episode p*S + s
        rollout = loop.run_episodes(
            task,
            setup.controller(gains, task.plant.dt_s),
            np.tile(starts, (P, 1)),
            cycles,
            record_transitions=False,
            record_trajectories=True,
        )
        y = rollout.trajectories.states[:, 1:, index]  # type: ignore[union-attr]
        last = rollout.stats.length
        held = y[np.arange(len(y)), last - 1]  # the final (or failed) state's value
        y = np.where(np.isnan(y), held[:, None], y)
        mse = np.mean((y - target) ** 2, axis=1)
        return mse.reshape(P, S).mean(axis=1)

    return fitness


def tune_pid(
    task: Task,
    setup: PIDSetup,
    variable: str,
    starts: np.ndarray | None = None,
    cycles: int | None = None,
    target: float = 0.0,
    config: GAConfig | None = None,
    seed: int = 0,
    init_low: Sequence[float] | float = -1.0,
    init_high: Sequence[float] | float = 1.0,
) -> tuple[GAResult, np.ndarray]:
    """GA-tune a PID on ``task``; returns the GA result and the best gains (C, 3)."""
    cfg = config or GAConfig()
    starts = task.test_start_states() if starts is None else starts
    cycles = task.test_cycles if cycles is None else cycles
    rng = np.random.default_rng([seed, 1])
    genes = 3 * len(setup.channels)
    initial = rng.uniform(init_low, init_high, size=(cfg.population, genes))
    result = genetic_algorithm(
        pid_fitness(task, setup, starts, cycles, variable, target), initial, cfg, seed
    )
    return result, setup.gains(result.best[None])[0]


def tune_pid_pareto(
    task: Task,
    setup: PIDSetup,
    variable: str,
    target: float,
    starts: np.ndarray,
    cycles: int,
    trials: int = 200,
    seed: int = 0,
    low: float = -1.0,
    high: float = 1.0,
) -> list[dict[str, Any]]:
    """Pareto front of (settling time, overshoot, |steady-state error|) with Optuna NSGA-II.

    Returns the non-dominated trials as dicts of gains and objective values (means over the
    evaluation cases; a case that fails or never settles counts its whole duration).
    """
    import optuna

    genes = 3 * len(setup.channels)
    index = task.plant.state_index(variable)
    horizon = cycles * task.plant.dt_s

    def objectives(trial: optuna.Trial) -> tuple[float, float, float]:
        genome = np.array([trial.suggest_float(f"g{i}", low, high) for i in range(genes)])
        gains = setup.gains(genome[None])[0]
        rollout = loop.run_episodes(
            task,
            setup.controller(gains, task.plant.dt_s),
            starts,
            cycles,
            record_transitions=False,
            record_trajectories=True,
        )
        traj = rollout.trajectories
        assert traj is not None
        settle, over, steady = [], [], []
        for k, length in enumerate(traj.lengths):
            m = response_metrics(
                traj.time_s[: length + 1], traj.states[k, : length + 1, index], target,
                traj.actions[k, :length],
            )  # fmt: skip
            failed = bool(rollout.stats.failed[k])
            settle.append(horizon if failed or np.isnan(m.settling_time_s) else m.settling_time_s)
            over.append(
                100.0
                if failed
                else (m.overshoot_percent if np.isfinite(m.overshoot_percent) else 0.0)
            )
            steady.append(abs(m.steady_state_error))
        return float(np.mean(settle)), float(np.mean(over)), float(np.mean(steady))

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        directions=["minimize"] * 3, sampler=optuna.samplers.NSGAIISampler(seed=seed)
    )
    study.optimize(objectives, n_trials=trials)
    front = []
    for trial in study.best_trials:
        genome = np.array([trial.params[f"g{i}"] for i in range(genes)])
        front.append(
            {
                "gains": setup.gains(genome[None])[0].tolist(),
                "settling_time_s": trial.values[0],
                "overshoot_percent": trial.values[1],
                "steady_state_error": trial.values[2],
            }
        )
    return front
