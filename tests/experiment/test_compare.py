"""`loopfit compare` end to end on the cart-pole regulator; controller specs and their errors."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from loopfit.cli import app
from loopfit.control.presets import load_pid, pid_setup, save_pid
from loopfit.experiment.compare import compare, resolve_controller
from loopfit.tasks import make_task

runner = CliRunner()


def test_compare_runs_end_to_end_with_a_learned_controller(tmp_path):
    run = tmp_path / "run"
    learn = ["learn", "cartpole-regulator", "--episodes", "2", "--epochs", "5", "--out", str(run)]
    assert runner.invoke(app, [*learn, "--no-plots"]).exit_code == 0
    out = tmp_path / "cmp"
    args = [
        "compare",
        "cartpole-regulator",
        "--controllers",
        f"lqr,linear,pid,run:{run}:latest",
        "--starts",
        "5",
        "--cycles",
        "300",
        "--variable",
        "x",
        "--plots",
        "2",
        "--out",
        str(out),
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    record = json.loads((out / "comparison.json").read_text())
    assert set(record["controllers"]) == {"LQR", "linear (NFQ 2005)", "PID (GA-tuned)", "NFQ (run)"}
    assert record["controllers"]["LQR"]["failure_rate"] == 0.0
    assert (out / "compare_start1.png").stat().st_size > 10_000
    assert "settling" in result.output


def test_unknown_or_unavailable_controllers_are_clear_errors():
    result = runner.invoke(app, ["compare", "cartpole-regulator", "--controllers", "mpc"])
    assert result.exit_code == 2 and "valid: lqr, linear" in result.output
    with pytest.raises(ValueError, match="no designed controller 'nfq2005-linear'"):
        resolve_controller(make_task("pole-balance"), "linear")
    with pytest.raises(ValueError, match="no tuned PID recorded"):
        resolve_controller(make_task("pole-balance"), "pid")


def test_same_starts_same_statistics_and_discrete_mapping():
    task = make_task("cartpole-regulator")
    lqr = dict([resolve_controller(task, "lqr")])
    starts = task.test_start_states(4)
    a = compare(task, lqr, starts, 200)[0].statistics
    b = compare(task, lqr, starts, 200)[0].statistics
    assert a.as_dict() == pytest.approx(b.as_dict(), nan_ok=True)
    bang = compare(task, lqr, starts, 200, discrete=True)[0]
    assert set(np.unique(bang.trajectories.actions[np.isfinite(bang.trajectories.actions)])) <= {
        -10.0,
        10.0,
    }


def test_saved_pid_round_trips(tmp_path):
    task = make_task("quadrotor-altitude")
    gains = np.array([[100.0, 1.0, 40.0]])
    path = save_pid(tmp_path / "pid.json", pid_setup(task), gains, seed=0)
    pid = load_pid(path, task.plant.dt_s)
    np.testing.assert_array_equal(pid.gains, gains)
    assert pid.bias == 121.0 and pid.quantum == 1.0 and pid.windup[0] == 0.5
    label, _ = resolve_controller(task, f"pid:{path}")
    assert label == "PID (pid)"
    with pytest.raises(ValueError, match="cannot read a PID"):
        load_pid(tmp_path / "missing.json", 0.01)
