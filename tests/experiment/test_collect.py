"""Collecting a dataset without learning (`loopfit collect`), then learning from it offline."""

import json

import numpy as np
import pytest


def test_random_collection_stores_every_cycle_in_chunks_and_repeats_with_its_seed(tmp_path):
    from loopfit.data import read_transitions
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("dcmotor-speed")
    done = collect(task, tmp_path / "a", episodes=12, seed=3)
    data = read_transitions(tmp_path / "a" / "transitions.parquet")
    assert done.episodes == 12 and done.cycles == len(data) == 12 * task.train_cycles
    assert sorted(np.unique(data.episode)) == list(range(12)), "ids run on over the chunks"
    assert np.isin(data.action[:, 0], task.actions[:, 0]).all()
    assert len(np.unique(data.action[:, 0])) == len(task.actions), "uniform over all actions"
    stored = json.loads((tmp_path / "a" / "collection.json").read_text())
    assert stored["interaction_time_s"] == pytest.approx(len(data) * task.plant.dt_s)
    assert stored["controller"] == "random" and stored["seed"] == 3
    collect(task, tmp_path / "b", 12, seed=3)
    collect(task, tmp_path / "c", 12, seed=4)
    again = read_transitions(tmp_path / "b" / "transitions.parquet")
    other = read_transitions(tmp_path / "c" / "transitions.parquet")
    assert np.array_equal(again.state, data.state) and np.array_equal(again.action, data.action)
    assert not np.array_equal(other.action, data.action)


def test_a_designed_controller_collects_on_the_action_set_and_epsilon_mixes_in_random(tmp_path):
    from loopfit.data import read_transitions
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("cartpole-regulator")
    collect(task, tmp_path / "lqr", episodes=4, controller="lqr", cycles=50)
    lqr = read_transitions(tmp_path / "lqr" / "transitions.parquet")
    assert np.isin(lqr.action[:, 0], task.actions[:, 0]).all()
    assert lqr.failure.sum() == 0 and len(lqr) == 4 * 50, "the LQR balances the pole"
    collect(task, tmp_path / "mixed", episodes=4, controller="lqr", epsilon=1.0, cycles=50)
    mixed = read_transitions(tmp_path / "mixed" / "transitions.parquet")
    assert mixed.failure.sum() > 0, "all-random actions let the pole fall"


def test_collection_errors_name_the_value_and_keep_an_existing_folder(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("dcmotor-speed")
    with pytest.raises(ValueError, match="valid: random, lqr"):
        collect(task, tmp_path / "a", controller="bogus")
    with pytest.raises(ValueError, match="episodes must be an integer >= 1, got 0"):
        collect(task, tmp_path / "a", episodes=0)
    with pytest.raises(ValueError, match=r"epsilon must be in \[0, 1\], got 1.5"):
        collect(task, tmp_path / "a", epsilon=1.5)
    assert not (tmp_path / "a").exists()
    collect(task, tmp_path / "a", episodes=1)
    with pytest.raises(FileExistsError, match="pass --force"):
        collect(task, tmp_path / "a", episodes=2)
    assert collect(task, tmp_path / "a", episodes=2, force=True).episodes == 2

    runner = CliRunner()
    out = tmp_path / "cli"
    made = runner.invoke(
        app, ["collect", "cartpole-balance", "--episodes", "30", "--out", str(out)]
    )
    assert made.exit_code == 0, made.output
    assert "30 episodes of cartpole-balance under random" in made.output
    learned = runner.invoke(
        app,
        [
            "learn",
            "cartpole-balance",
            "--data",
            str(out),
            "--offline-iterations",
            "2",
            "--epochs",
            "10",
            "--no-report",
            "--no-plots",
            "--out",
            str(tmp_path / "run"),
        ],
    )
    assert learned.exit_code == 0, learned.output
    bad = runner.invoke(app, ["collect", "nosuchtask", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "nosuchtask" in bad.output
