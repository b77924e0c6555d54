"""Run integrity: a resumed run is the uninterrupted one, whatever stopped it; a resume with
other settings is refused; bad settings are refused before anything is written."""

import dataclasses
import time

import pytest

from loopfit.bench.scripts.kill_resume import differences, killed_then_resumed, learn_config
from loopfit.data import read_transitions
from loopfit.data.store import TransitionStore
from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.learn import NFQConfig, RpropConfig
from loopfit.tasks.registry import make_task


def _config(episodes: int, **changes) -> LearnConfig:
    """The kill-and-resume benchmark's learning run (6 episodes), with ``episodes``."""
    return dataclasses.replace(learn_config(), episodes=episodes, **changes)


@pytest.fixture(scope="module")
def timed_straight(tmp_path_factory):
    """The 6-episode run made in one go, and its wall time [s]."""
    out = tmp_path_factory.mktemp("straight") / "run"
    started = time.perf_counter()
    learn(_config(6), out)
    return out, time.perf_counter() - started


@pytest.fixture
def straight(timed_straight):
    return timed_straight[0]


def test_a_stopped_run_resumed_equals_the_uninterrupted_one(straight, tmp_path):
    out = tmp_path / "run"
    learn(_config(3), out)
    learn(_config(6), out, resume=True)
    assert differences(straight, out) == []


def test_a_round_killed_before_its_commit_is_dropped_and_collected_again(straight, tmp_path):
    """What a kill -9 in the middle of round 4 leaves: its transitions appended, a metrics row,
    the networks overwritten, a half-written journal entry. The resume goes back to the last
    commit (after round 3) and the run ends as the uninterrupted one."""
    out = tmp_path / "run"
    learn(_config(3), out)
    run = RunDirectory(out)
    data = read_transitions(run.transitions)
    extra = data.select(data.episode == 2)
    extra.episode[:] = 3
    plant = make_task("cartpole-balance").plant
    names = [v.name for v in plant.input_variables]
    TransitionStore(run.transitions, plant.state_names, names, data).append(extra)
    with open(run.metrics, "a") as f:
        f.write("4,999,19.98,7,0.0,True,0.5,0.0,,,,,,1.0\n5,99")  # a row and a cut one
    run.network.write_bytes(b"not a network")
    (run.journal / "pending").mkdir()
    (run.journal / "pending" / "summary.json").write_text("{")
    learn(_config(6), out, resume=True)
    assert differences(straight, out) == []
    assert not (run.journal / "pending").exists()


def test_a_learn_killed_with_sigkill_resumes_to_the_uninterrupted_run(timed_straight, tmp_path):
    """A real kill -9 of a learning process, half way (`loopfit bench kill-resume` does 20 at
    random moments); the delay counts from the child's "ready", after its imports."""
    straight, duration = timed_straight
    out = tmp_path / "killed"
    status, _ = killed_then_resumed("learn", out, 0.5 * duration)
    assert status in (0, -9)
    assert differences(straight, out) == []


def test_a_resume_with_other_settings_is_refused_naming_both_values(tmp_path):
    out = tmp_path / "run"
    learn(_config(2), out)
    with pytest.raises(ValueError, match=r"seed: 4 \(the run's: 3\)"):
        learn(_config(3, seed=4), out, resume=True)
    with pytest.raises(ValueError, match="task: 'cartpole-regulator'"):
        learn(_config(3, task="cartpole-regulator"), out, resume=True)
    other = NFQConfig(rprop=RpropConfig(epochs=20), reinitialise=True, hidden=(7,))
    with pytest.raises(ValueError, match=r"settings\.hidden: \[7\]"):
        learn(_config(3, settings=other), out, resume=True)
    with pytest.raises(ValueError, match="episodes 1 is fewer than the 2 the run has done"):
        learn(_config(1), out, resume=True)
    assert LearnConfig.load(RunDirectory(out).config).episodes == 2  # nothing rewritten
    assert learn(_config(3), out, resume=True).episodes == 3


def test_bad_settings_are_refused_before_anything_is_written(tmp_path):
    """A task the registry does not know fails when the trial builds it, after the config
    was read but before the folder is touched: no partial folder, an old run left whole."""
    bad = _config(2, task="no-such-task")
    fresh = tmp_path / "fresh"
    with pytest.raises(KeyError, match="no-such-task"):
        learn(bad, fresh)
    assert not fresh.exists()
    kept = tmp_path / "kept"
    learn(_config(2), kept)
    with pytest.raises(KeyError, match="no-such-task"):
        learn(bad, kept, force=True)
    assert read_transitions(RunDirectory(kept).transitions).n_episodes == 2  # the old run stays


def test_the_command_line_resume_names_each_setting_that_differs(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app

    out = str(tmp_path / "x")
    first = ["learn", "cartpole-balance", "--out", out, "--no-recommended", "--epochs", "5"]
    quiet = ["--no-plots", "--no-report"]
    runner = CliRunner()
    made = runner.invoke(app, [*first, "--episodes", "2", "--seed", "1", *quiet])
    assert made.exit_code == 0, made.output

    def resume(*flags: str):
        return runner.invoke(app, [*first[:4], "--resume", *flags, *quiet])

    refusals = {
        ("--seed", "5"): "seed: 5 (the run's: 1)",
        ("--hidden", "7"): "settings.hidden: [7]",
        ("--episodes", "1"): "episodes 1 is fewer than the 2",
    }
    for flags, message in refusals.items():
        result = resume(*flags)
        assert result.exit_code != 0 and message in " ".join(result.output.split()), result.output
        assert "Traceback" not in result.output
    other = runner.invoke(app, ["learn", "cartpole-regulator", "--out", out, "--resume", *quiet])
    assert other.exit_code != 0 and "differs from the run's 'cartpole-balance'" in other.output
    assert LearnConfig.load(RunDirectory(out).config).episodes == 2  # nothing rewritten
    more = resume("--episodes", "3", "--seed", "1")  # a setting equal to the run's may be named
    assert more.exit_code == 0, more.output
    assert read_transitions(RunDirectory(out).transitions).n_episodes == 3


def test_a_resume_without_the_runs_transitions_is_refused(tmp_path):
    out = tmp_path / "run"
    learn(_config(2), out)
    RunDirectory(out).transitions.unlink()
    with pytest.raises(FileNotFoundError, match=r"transitions\.parquet is missing, but the run"):
        learn(_config(3), out, resume=True)


def test_an_output_folder_that_is_a_file_or_not_a_run_is_refused(tmp_path):
    a_file = tmp_path / "f.txt"
    a_file.write_text("notes")
    for out in (a_file, a_file / "run"):
        with pytest.raises(NotADirectoryError, match="is a file, not a folder"):
            learn(_config(1), out)
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("\\documentclass{book}")
    with pytest.raises(FileExistsError, match=r"--force replaces only a loopfit run folder"):
        learn(_config(1), thesis, force=True)
    assert (thesis / "thesis.tex").exists()  # --force deleted nothing that is not a run
