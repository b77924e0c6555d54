"""The arithmetic lower bound of a benchmark: FLOPs of the fits, plant steps of the tests."""

from __future__ import annotations

import csv

import pytest

from loopfit.bench.arithmetic import fit_flops, lower_bound, plant_step_seconds, trial_work
from loopfit.experiment import LearnConfig, learn
from loopfit.tasks import make_task


def test_a_5_5_5_1_fit_costs_280_flops_per_pattern_and_epoch():
    assert fit_flops((5, 5, 5, 1), 1, 1) == 280
    assert fit_flops((5, 5, 5, 1), 30_000, 300) == 280 * 30_000 * 300  # 2.52 GFLOP
    assert fit_flops((3, 1), 10, 2) == 2 * 3 * 2 * 10 * 2  # one layer: no deltas below it


def test_trial_work_counts_every_fit_on_the_data_of_its_round(tmp_path):
    config = LearnConfig.from_dict(
        {
            "task": "cartpole-regulator",
            "episodes": 3,
            "iterations_per_episode": 2,
            "nfq": {"rprop": {"epochs": 4}, "hint_to_goal_repeat": 10},
        }
    )
    learn(config, tmp_path / "run")
    work = trial_work(tmp_path / "run")
    with open(tmp_path / "run" / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    hints = 10 * 2  # one hint state x two actions, repeated
    expected = sum(2 * fit_flops((5, 5, 5, 1), int(r["cycles_total"]) + hints, 4) for r in rows)
    assert work["fit_flops"] == expected
    complete = sum(r["eval_complete"] == "True" for r in rows)
    assert work["complete_tests"] == complete
    assert work["test_state_cycles"] == complete * 1000 * 3000


def test_the_bound_divides_the_work_by_the_rates_over_the_cores():
    works = [
        {"fit_flops": 4e9, "test_state_cycles": 1e6},
        {"fit_flops": 2e9, "test_state_cycles": 0},
    ]
    bound = lower_bound(works, flop_s=1e9, step_s=1e-6, cores=2)
    assert bound["fits_s"] == pytest.approx(3.0) and bound["tests_s"] == pytest.approx(0.5)
    assert bound["bound_s"] == pytest.approx(3.5)


def test_a_plant_step_takes_a_positive_time_per_state():
    assert 0 < plant_step_seconds(make_task("cartpole-regulator"), batch=100, cycles=2) < 1e-3


def test_the_table_states_the_run_time_beside_its_bound():
    from loopfit.bench.nfq_tables import bound_line

    works = [{"fit_flops": 6e10, "test_state_cycles": 1e9}]
    bound = lower_bound(works, flop_s=6e10, step_s=1.4e-7, cores=2)
    line = bound_line(1800.0, bound)
    assert line.startswith("wall time 30 min 00 s; arithmetic lower bound on 2 cores 1 min 10 s")
    assert "60 GFLOP" in line and "1e+09 plant steps at 140 ns" in line
