"""The genetic algorithm is reproducible and improves a PID; the Pareto variant runs."""

import numpy as np
import pytest

from loopfit.control.pid import PIDChannel
from loopfit.learn.pid_tuning import (
    GAConfig,
    PIDSetup,
    genetic_algorithm,
    tune_pid,
    tune_pid_pareto,
)
from loopfit.tasks import make_task

# the robot observes (e, v) with e = p_d - p; the PID drives e to 0 with the commanded speed
SETUP = PIDSetup((PIDChannel(0, setpoint=0.0),), u_min=-1.0, u_max=1.0, scale=(-5.0, -1.0, -0.5))
SMALL = GAConfig(population=12, generations=8)


def _tune(seed):
    task = make_task("mobile-robot-positioning")
    return tune_pid(
        task, SETUP, "e", starts=task.test_start_states(4), cycles=120, config=SMALL, seed=seed,
        init_low=0.0, init_high=0.05,
    )  # fmt: skip


def test_ga_is_reproducible_and_improves_the_pid():
    (a, gains_a), (b, gains_b) = _tune(3), _tune(3)
    np.testing.assert_array_equal(gains_a, gains_b)
    np.testing.assert_array_equal(a.history_best, b.history_best)
    assert a.history_best[-1] < 0.8 * a.history_best[0]  # the fitness improved
    assert np.all(np.diff(a.history_best) <= 1e-15)  # elitism: the best never gets worse
    assert gains_a.shape == (1, 3)


def test_ga_minimises_a_quadratic_and_keeps_elites():
    target = np.array([0.3, -0.2])
    result = genetic_algorithm(
        lambda pop: np.sum((pop - target) ** 2, axis=1),
        np.random.default_rng(0).uniform(-1, 1, (50, 2)),
        GAConfig(generations=40),
        seed=1,
    )
    np.testing.assert_allclose(result.best, target, atol=0.05)
    assert GAConfig().elites == 3


def test_ga_rejects_a_wrong_population():
    with pytest.raises(ValueError, match=r"shape \(50, G\)"):
        genetic_algorithm(lambda p: p[:, 0], np.zeros((10, 2)))


def test_pareto_front_trades_objectives():
    pytest.importorskip("optuna")
    task = make_task("mobile-robot-positioning")
    start = task.test_start_states(1)
    front = tune_pid_pareto(task, SETUP, "e", 0.0, start, 120, trials=30, seed=0, low=0.0, high=0.4)
    assert front and all(len(f["gains"]) == 1 for f in front)
    assert all(f["settling_time_s"] >= 0 and f["overshoot_percent"] >= 0 for f in front)
