"""The quality table: figures of designed and learned controllers, the best designed choice,
median and spread over trials, and the rendered table."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from loopfit.bench import quality
from loopfit.bench.nfq_tables import run_trials
from loopfit.bench.quality import (
    QUALITY_TASKS,
    best_designed,
    controllers_figures,
    generic_label,
    measure_task,
    physical_limit,
    quality_task,
    render,
    spread,
    trials_summary,
)
from loopfit.control.baselines import PID_LABEL, baseline_controllers
from loopfit.experiment.compare import compare
from loopfit.metrics import evaluate, total_variation
from loopfit.tasks import make_task, robustness_variants

ROOT = Path(__file__).resolve().parents[2]


def test_every_quality_task_names_a_task_and_a_state_variable_of_it():
    for q in QUALITY_TASKS:
        task = make_task(q.task)
        if q.variable is not None:
            assert q.variable in task.plant.state_names, q.task
    assert {"cartpole-regulator", "maglev-regulator", "quadrotor-altitude"} <= {
        q.task for q in QUALITY_TASKS if q.learned
    }
    with pytest.raises(KeyError, match="valid: cartpole-regulator"):
        quality_task("nope")
    with pytest.raises(ValueError, match="together"):
        quality.QualityTask("x", setting={"gamma": 0.9})


def test_the_learned_settings_are_the_ones_bench_configs_records():
    for q in QUALITY_TASKS:
        if q.learned:
            recorded = yaml.safe_load((ROOT / q.setting_file).read_text())
            assert recorded == {**q.setting, "episodes": q.episodes}, q.task
    configs = {p.name for p in (ROOT / "bench" / "configs").glob("quality-*.yaml")}
    assert configs == {Path(q.setting_file).name for q in QUALITY_TASKS if q.learned}


def test_figures_of_designed_controllers_are_evaluates_and_compares():
    """Two controllers in one batched loop per task variant, each as it runs alone."""
    task = make_task("cartpole-regulator")
    designed = baseline_controllers(task)
    controllers = {"LQR": designed["LQR"], PID_LABEL: designed[PID_LABEL]}  # the PID has state
    variants = {k: v for k, v in robustness_variants(task).items() if k[0] in "nd"}
    assert list(variants) == ["noise 1 %", "delay 1 cycle"]
    figures = controllers_figures(task, controllers, variants, "x", 0.0, starts=20)
    starts = task.test_start_states()[:20]
    for label, controller in controllers.items():
        f = figures[label]
        alone = evaluate(task, controller, starts)
        assert f.episodes == 20
        assert f.failures == alone.failures and f.ended_in_goal == alone.ended_in_goal
        assert f.mean_cycles_outside_goal == alone.mean_cycles_outside_goal
        for name, variant in variants.items():
            on_variant = evaluate(variant, controller, variant.test_start_states()[:20])
            assert f.robustness[name] == {
                "failures": on_variant.failures,
                "mean_cycles_outside_goal": on_variant.mean_cycles_outside_goal,
            }
    (row,) = compare(task, {"LQR": controllers["LQR"]}, starts, variable="x", target=0.0)
    lqr = figures["LQR"]
    assert lqr.rise_time_s == row.response["rise_time_s"]
    assert lqr.settling_time_s == row.response["settling_time_s"]
    assert lqr.failures == 0 and 0 < lqr.rise_time_s < lqr.settling_time_s
    tr = row.trajectories
    variation = [total_variation(tr.actions[k, :n]) for k, n in enumerate(tr.lengths)]
    assert lqr.input_total_variation == pytest.approx(np.mean(variation))
    assert figures[PID_LABEL].failures == evaluate(task, controllers[PID_LABEL], starts).failures


def test_a_task_without_a_step_has_no_response_figures():
    task = make_task("cstr-temperature")
    f = controllers_figures(task, {"LQR": baseline_controllers(task)["LQR"]}, starts=2)["LQR"]
    assert math.isnan(f.rise_time_s) and math.isnan(f.steady_state_error)
    assert f.input_total_variation >= 0 and f.robustness == {}
    data = f.as_dict()
    assert data["rise_time_s"] is None and quality.ControllerFigures.from_dict(data).episodes == 2


def _figures(failures, cycles, cost=1.0, **robust):
    return {
        "failures": failures,
        "mean_cycles_outside_goal": cycles,
        "mean_cost": cost,
        "robustness": robust,
    }


def test_the_best_designed_controller_fails_least_then_leaves_the_goal_least():
    figures = {"a": _figures(1, 10.0), "b": _figures(0, 80.0), "c": _figures(0, 50.0)}
    assert best_designed(figures) == "c"
    assert best_designed({"a": _figures(0, 5.0, 3.0), "b": _figures(0, 5.0, 2.0)}) == "b"
    assert best_designed({}) is None


def _entry(seed, failures, cycles, rise, tv, time_s, policy="best", **robust):
    figures = {
        "episodes": 20,
        "failures": failures,
        "ended_in_goal": 20 - failures,
        "mean_cycles_outside_goal": cycles,
        "mean_cost": cycles / 100,
        "steady_state_error": 0.01,
        "rise_time_s": rise,
        "settling_time_s": None,
        "input_total_variation": tv,
        "robustness": robust,
    }
    return {"seed": seed, "policy": policy, "interaction_time_s": time_s, "figures": figures}


def _variant(failures, cycles):
    return {"parameter +30 %": {"failures": failures, "mean_cycles_outside_goal": cycles}}


def test_median_and_spread_over_trials():
    entries = [
        _entry(1000, 0, 60.0, 1.0, 5.0, 100.0, **_variant(0, 70.0)),
        _entry(1001, 2, 90.0, None, 6.0, 300.0, policy="latest", **_variant(3, 95.0)),
        _entry(1002, 0, 70.0, 3.0, 4.0, 200.0, **_variant(0, 80.0)),
        {"run": "x", "error": "FileNotFoundError: no network"},
    ]
    s = trials_summary(entries)
    assert s["trials"] == 3 and s["without_success"] == 1
    assert s["mean_cycles_outside_goal"] == {"median": 70.0, "min": 60.0, "max": 90.0, "of": 3}
    assert s["failures"]["median"] == 0 and s["failures"]["max"] == 2
    assert s["rise_time_s"] == {"median": 2.0, "min": 1.0, "max": 3.0, "of": 2}  # the finite ones
    assert s["settling_time_s"] is None
    assert s["interaction_time_s"]["median"] == 200.0
    robust = s["robustness"]["parameter +30 %"]
    assert robust["mean_cycles_outside_goal"]["median"] == 80.0 and robust["failures"]["max"] == 3
    assert spread([None, math.nan]) is None and trials_summary(entries[3:]) is None


def _record(name, designed, learned, variants=("parameter +30 %",), limit=None):
    return {
        "task": name,
        "has_goal": True,
        "test_starts": 20,
        "test_cycles": 3000,
        "main_parameter": "m",
        "variants": list(variants),
        "designed": designed,
        "best_designed": best_designed(designed),
        "learned": learned,
        "physical_limit": limit,
        "errors": [],
    }


def _designed(failures, cycles, rise, tv, robust):
    f = _figures(failures, cycles, **robust)
    return {
        **f,
        "episodes": 20,
        "ended_in_goal": 20,
        "steady_state_error": 0.02,
        "rise_time_s": rise,
        "settling_time_s": None,
        "input_total_variation": tv,
    }


def test_render_has_a_row_per_controller_the_variants_and_the_words():
    entries = [
        _entry(1000, 0, 60.0, 1.0, 5.0, 100.0, **_variant(0, 70.0)),
        _entry(1001, 0, 90.0, 2.0, 6.0, 300.0, **_variant(3, 95.0)),
        _entry(1002, 0, 70.0, 3.0, 4.0, 200.0, **_variant(0, 80.0)),
    ]
    learned = {"learner": "nfq", "episodes": 500, "trials": entries}
    learned["summary"] = trials_summary(entries)
    results = {
        "benchmark": "quality",
        "order": ["cartpole-regulator", "cstr-temperature", "bus-suspension"],
        "tasks": {
            "cartpole-regulator": _record(
                "cartpole-regulator",
                {
                    "LQR": _designed(0, 80.0, 1.5, 4.5, _variant(0, 75.0)),
                    "PID": _designed(6, 180.0, 1.0, 9.0, _variant(6, 190.0)),
                },
                learned,
                limit={"mean_first_entry": 31.25, "solved": 4, "starts": 5},
            ),
            "cstr-temperature": _record(
                "cstr-temperature", {"LQR": _designed(0, 32.4, 2.0, 1.0, _variant(0, 30.0))}, None
            ),
            "bus-suspension": _record("bus-suspension", {}, None),
        },
    }
    text = render(results)
    table = [line for line in text.splitlines() if line.startswith("|")]
    header = table[0].split(" | ")
    assert "parameter +30 %" in header and header[-1] == "physical limit |"
    assert all(line.count("|") == table[0].count("|") for line in table), table
    rows = table[2:]
    assert len(rows) == 5  # designed and learned of two tasks, one row for bus-suspension
    assert rows[0].startswith(
        "| cartpole-regulator (20 starts x 3000 cycles) | designed: LQR (best of 2) | 0 | 80.0 |"
    )
    assert "loopfit NFQ, median of 3 trials | 0 | 70.0 [60.0–90.0] |" in rows[1]
    assert "| 200 s [100–300] |" in rows[1]
    assert "80.0 [70.0–95.0] (failed 0 [0–3])" in rows[1]
    assert "31.2 (4 of 5 starts)" in rows[0] and "not stored" in rows[2]
    assert rows[3].startswith("| | loopfit learned | not learned yet |")
    assert rows[4].startswith(
        "| bus-suspension (20 starts x 3000 cycles) | no designed controller |"
    )
    words = text.split("\n\n")[1]
    assert (
        "cartpole-regulator: loopfit NFQ (median of 3 trials) beats LQR on cycles outside "
        "the goal, steady-state error; is beaten on rise time, input total variation, "
        "parameter +30 %; equals it on failures; is not compared on settling time (undefined)."
    ) in words
    assert "cstr-temperature: not learned yet" in words
    assert "bus-suspension: no designed controller" in words


def test_physical_limit_is_read_from_the_store(tmp_path):
    assert physical_limit("cartpole-regulator", tmp_path, tmp_path / "none") is None
    run = tmp_path / "physical-limit"
    run.mkdir()
    per_start = [
        {"first_entry": 30, "lqr_cycles_outside_goal": 60},
        {"first_entry": None, "lqr_cycles_outside_goal": 90},
        {"first_entry": 40, "lqr_cycles_outside_goal": 80},
    ]
    data = {"settings": {"task": "cartpole-regulator"}, "per_start": per_start}
    (run / "results.json").write_text(json.dumps(data))
    found = physical_limit("cartpole-regulator", tmp_path, tmp_path / "none")
    assert found["mean_first_entry"] == 35.0 and (found["solved"], found["starts"]) == (2, 3)
    assert found["lqr_on_solved"] == 70.0
    assert physical_limit("cstr-temperature", tmp_path, tmp_path / "none") is None


def test_generic_labels_name_the_parameter_column():
    assert generic_label("mass_pole_kg +30 %", "mass_pole_kg") == "parameter +30 %"
    assert generic_label("noise 1 %", "mass_pole_kg") == "noise 1 %"


def test_a_learned_trial_is_measured_with_its_summarys_interaction_time(tmp_path):
    """One NFQCA episode on the smooth cart-pole, then the regulator's record from its first
    3 test starts (the policy holding its force)."""
    q = quality_task("cartpole-regulator")
    learn_task, overrides = q.learn_overrides()
    run_trials(learn_task, [1000], 1, str(tmp_path / q.task), overrides)
    record = measure_task(q.task, tmp_path, [1000, 1001], episodes=1, starts=3)
    assert set(record["designed"]) == {"linear (NFQ 2005)", "LQR", PID_LABEL}
    assert record["best_designed"] in record["designed"]
    assert record["variants"] == [
        "parameter +30 %",
        "parameter -30 %",
        "noise 1 %",
        "delay 1 cycle",
    ]
    (trial,) = record["learned"]["trials"]  # seed 1001 never ran
    summary = json.loads((tmp_path / q.task / "trial-1000" / "summary.json").read_text())
    dt_s = make_task(q.task).plant.dt_s
    expected = summary["best"]["interaction_time_s"] if summary["best"] else None
    expected = expected if expected is not None else summary["cycles_total"] * dt_s
    assert trial["seed"] == 1000 and trial["interaction_time_s"] == pytest.approx(expected)
    assert trial["figures"]["episodes"] == 3
    assert set(trial["figures"]["robustness"]) == set(record["variants"])
    text = render({"order": [q.task], "tasks": {q.task: record}})
    assert "loopfit NFQCA, median of 1 trial" in text
