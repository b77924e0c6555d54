"""Hyperparameter search: a stored, resumable Optuna study over learning runs."""

from __future__ import annotations

import json

import optuna
import pytest
import yaml

from loopfit.bench.tune import objective, tune
from loopfit.experiment import LearnConfig


def small_space(trial):
    """Two knobs with tiny budgets, so a trial is a second or two."""
    return {
        "iterations_per_episode": trial.suggest_int("iterations_per_episode", 1, 2),
        "settings": {
            "hidden": [trial.suggest_categorical("width", [3, 5])] * 2,
            "rprop": {"epochs": 10},
        },
    }


def test_objective_counts_a_run_without_success_as_twice_the_budget():
    runs = [{"first_success": 4}, {"first_success": None}]
    assert objective(runs, episodes=10) == pytest.approx((4 + 20) / 2)


def test_study_is_stored_resumes_and_writes_the_best_setting(tmp_path):
    out = tmp_path / "tune"
    first = tune("pole-balance", "nfq", 2, out, episodes=3, space=small_space)
    assert first.finished == 2 and (out / "study.db").exists()
    overrides = yaml.safe_load((out / "best.yaml").read_text())
    config = LearnConfig.from_dict({**overrides, "task": "pole-balance"})
    assert config.settings.rprop.epochs == 10 and config.learner == "nfq"
    again = tune("pole-balance", "nfq", 3, out, episodes=3, space=small_space)
    assert again.finished == 3 and len(again.study.trials) == 3  # only the missing one ran
    results = json.loads((out / "results.json").read_text())
    assert len(results["trials"]) == 3 and results["best"]["value"] == again.best_value
    assert all(len(t["runs"]) == 1 for t in results["trials"])


def test_a_failing_setting_is_a_failed_trial_not_the_end(tmp_path):
    def sometimes_broken(trial):
        settings = small_space(trial)
        if trial.number == 0:
            settings["settings"]["hidden"] = [0]  # rejected by NFQConfig inside the run
        return settings

    result = tune("pole-balance", "nfq", 2, tmp_path, episodes=2, space=sometimes_broken)
    states = [t.state for t in result.study.trials]
    assert states == [optuna.trial.TrialState.FAIL, optuna.trial.TrialState.COMPLETE]
    assert "layer sizes must be >= 1" in result.study.trials[0].user_attrs["error"]


def test_an_interrupted_trial_is_asked_again(tmp_path):
    tune("pole-balance", "nfq", 1, tmp_path, episodes=2, space=small_space)
    study = optuna.load_study(
        study_name="pole-balance-nfq", storage=f"sqlite:///{tmp_path}/study.db"
    )
    left_running = study.ask()
    small_space(left_running)  # sampled, then the search was killed
    result = tune("pole-balance", "nfq", 2, tmp_path, episodes=2, space=small_space)
    assert result.finished == 2
    interrupted = [t for t in result.study.trials if "interrupted" in t.user_attrs]
    assert len(interrupted) == 1
    assert result.study.trials[-1].params == interrupted[0].params  # the same setting again


def test_unknown_learner_or_bad_budget_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="registered: nfq"):
        tune("pole-balance", "ddpg", 1, tmp_path)
    with pytest.raises(ValueError, match="episodes must be"):
        tune("pole-balance", "nfq", 1, tmp_path, episodes=0)


def test_settings_in_one_lockstep_batch_score_as_alone_and_a_broken_one_fails_alone(tmp_path):
    def sometimes_broken(trial):
        settings = small_space(trial)
        if trial.number == 1:
            settings["settings"]["hidden"] = [0]
        return settings

    together = tune(
        "pole-balance",
        "nfq",
        3,
        tmp_path / "together",
        episodes=3,
        seeds=2,
        batch=3,
        space=sometimes_broken,
    )
    alone = tune(
        "pole-balance", "nfq", 3, tmp_path / "alone", episodes=3, seeds=2, space=sometimes_broken
    )
    states = [t.state for t in together.study.trials]
    assert states == [t.state for t in alone.study.trials]
    assert states[1] == optuna.trial.TrialState.FAIL
    assert "layer sizes must be >= 1" in together.study.trials[1].user_attrs["error"]

    def runs(result):
        return [
            [
                {k: r[k] for k in ("seed", "first_success", "best_cost")}
                for r in json.loads(t.user_attrs.get("runs", "[]"))
            ]
            for t in result.study.trials
        ]

    assert runs(together) == runs(alone)
    assert [t.value for t in together.study.trials] == [t.value for t in alone.study.trials]
