"""Collecting a dataset without learning (`loopfit collect`), then learning from it offline."""

import importlib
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


def test_uniform_collection_draws_continuous_inputs_within_the_bounds(tmp_path):
    from loopfit.data import read_transitions
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("cartpole-balance")
    collect(task, tmp_path / "u", episodes=5, controller="uniform", seed=1)
    force = read_transitions(tmp_path / "u" / "transitions.parquet").action[:, 0]
    low, high = task.input_bounds.low[0], task.input_bounds.high[0]
    assert low <= force.min() < low / 2 and high / 2 < force.max() <= high
    assert not np.isin(force, task.actions[:, 0]).any(), "not the discrete actions"


def test_collection_errors_name_the_value_and_keep_an_existing_folder(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("dcmotor-speed")
    with pytest.raises(ValueError, match="valid: random, uniform, lqr"):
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


def _read(folder):
    from loopfit.data import read_transitions

    return read_transitions(folder / "transitions.parquet")


def _same(a, b) -> bool:
    return all(
        np.array_equal(getattr(a, name), getattr(b, name))
        for name in ("state", "action", "next_state", "cost", "episode", "time")
    )


def test_an_interrupted_collection_resumes_to_the_data_of_an_uninterrupted_one(
    tmp_path, monkeypatch
):
    collect_module = importlib.import_module("loopfit.experiment.collect")
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("cartpole-balance")
    straight = collect(task, tmp_path / "straight", episodes=25, seed=5, epsilon=0.0)
    real_run = collect_module.run_episodes
    calls = []

    def interrupted_on_the_third_chunk(*args, **kwargs):
        calls.append(kwargs["first_episode_id"])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real_run(*args, **kwargs)

    monkeypatch.setattr(collect_module, "run_episodes", interrupted_on_the_third_chunk)
    with pytest.raises(KeyboardInterrupt):
        collect(task, tmp_path / "resumed", episodes=25, seed=5)
    assert json.loads((tmp_path / "resumed" / "collection.json").read_text())["episodes"] == 20
    monkeypatch.setattr(collect_module, "run_episodes", real_run)
    done = collect(task, tmp_path / "resumed", seed=5, resume=True)
    assert done.episodes == done.planned == 25 and done.cycles == straight.cycles
    assert _same(_read(tmp_path / "resumed"), _read(tmp_path / "straight"))


def test_resume_drops_episodes_the_record_does_not_count_and_can_extend_a_collection(
    tmp_path, monkeypatch
):
    collect_module = importlib.import_module("loopfit.experiment.collect")
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("cartpole-balance")
    collect(task, tmp_path / "straight", episodes=30, seed=2)
    real_write = collect_module.atomic_write_text
    writes = []

    def record_lost_after_the_second_chunk(path, text):
        writes.append(path)
        if len(writes) == 2:
            raise KeyboardInterrupt  # the data of chunk 2 is stored, its record is not
        real_write(path, text)

    monkeypatch.setattr(collect_module, "atomic_write_text", record_lost_after_the_second_chunk)
    with pytest.raises(KeyboardInterrupt):
        collect(task, tmp_path / "x", episodes=20, seed=2)
    monkeypatch.setattr(collect_module, "atomic_write_text", real_write)
    assert _read(tmp_path / "x").n_episodes == 20
    assert collect(task, tmp_path / "x", episodes=10, seed=2, resume=True).episodes == 10
    assert _read(tmp_path / "x").n_episodes == 10, "the uncounted chunk is gone from disk"
    assert collect(task, tmp_path / "x", episodes=20, seed=2, resume=True).episodes == 20
    more = collect(task, tmp_path / "x", episodes=30, seed=2, resume=True)
    assert more.episodes == 30
    assert _same(_read(tmp_path / "x"), _read(tmp_path / "straight")), "chunks of 10 align"
    assert collect(task, tmp_path / "x", seed=2, resume=True).cycles == more.cycles, "no-op"


def test_resume_errors_name_the_setting_that_differs(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app
    from loopfit.experiment import collect
    from loopfit.tasks import make_task

    task = make_task("cartpole-balance")
    with pytest.raises(FileNotFoundError, match="nothing to resume"):
        collect(task, tmp_path / "none", resume=True)
    collect(task, tmp_path / "a", episodes=3, seed=1)
    with pytest.raises(ValueError, match="collected with seed 1, not 2"):
        collect(task, tmp_path / "a", seed=2, resume=True)
    with pytest.raises(ValueError, match="collected with controller 'random', not 'lqr'"):
        collect(task, tmp_path / "a", seed=1, controller="lqr", resume=True)
    with pytest.raises(ValueError, match="already holds 3 episodes"):
        collect(task, tmp_path / "a", episodes=2, seed=1, resume=True)
    with pytest.raises(ValueError, match="one of force"):
        collect(task, tmp_path / "a", seed=1, force=True, resume=True)
    with pytest.raises(FileExistsError, match="--resume to continue"):
        collect(task, tmp_path / "a", seed=1)
    collect(task, tmp_path / "lost", episodes=2, seed=1)
    (tmp_path / "lost" / "transitions.parquet").unlink()
    with pytest.raises(ValueError, match=r"holds 0 episodes, collection\.json counts 2"):
        collect(task, tmp_path / "lost", seed=1, resume=True)
    out = str(tmp_path / "a")
    resumed = CliRunner().invoke(
        app,
        ["collect", "cartpole-balance", "--out", out, "--seed", "1", "--resume", "--episodes", "5"],
    )
    assert resumed.exit_code == 0, resumed.output
    assert "5 episodes of cartpole-balance" in resumed.output
    wrong = CliRunner().invoke(app, ["collect", "cartpole-balance", "--out", out, "--resume"])
    assert wrong.exit_code != 0 and "collected with seed 1, not 0" in wrong.output
