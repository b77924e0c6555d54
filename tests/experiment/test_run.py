"""Run directories: what is written, refusing to overwrite, resuming without losing data."""

import csv
import shutil

import numpy as np
import pytest

from loopfit.data import read_transitions
from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.learn import NFQConfig, RpropConfig

SMALL = NFQConfig(rprop=RpropConfig(epochs=20))


def _metrics(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _config(episodes: int) -> LearnConfig:
    return LearnConfig(task="cartpole-regulator", episodes=episodes, seed=3, settings=SMALL)


def test_run_directory_holds_config_data_metrics_network_summary(tmp_path):
    out = tmp_path / "run"
    summary = learn(_config(4), out)
    run = RunDirectory(out)
    for path in (run.config, run.transitions, run.metrics, run.network, run.summary):
        assert path.exists(), path
    assert LearnConfig.load(run.config) == _config(4)
    data = read_transitions(run.transitions)
    assert data.n_episodes == 4 and len(data) == summary.cycles_total
    rows = _metrics(run.metrics)
    assert [int(r["episode"]) for r in rows] == [1, 2, 3, 4]
    controller = run.load_controller("latest")
    assert controller.act(np.zeros((2, 4))).shape == (2, 1)


def test_metrics_hold_the_collapse_share_and_a_resumed_older_file_keeps_its_header(tmp_path):
    out = tmp_path / "run"
    learn(_config(2), out)
    rows = _metrics(RunDirectory(out).metrics)
    assert all(0.0 <= float(r["collapsed_share"]) <= 1.0 for r in rows)

    # a run started by a version without the column: resuming appends rows of its own header
    path = RunDirectory(out).metrics
    old = [{k: v for k, v in r.items() if k != "collapsed_share"} for r in rows]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(old[0]))
        writer.writeheader()
        writer.writerows(old)
    shutil.rmtree(out / ".journal")  # nor did that version keep a journal of its rounds
    learn(_config(3), out, resume=True)
    with open(path, newline="") as f:
        lines = list(csv.reader(f))
    assert lines[0] == list(old[0]) and "collapsed_share" not in lines[0]
    assert len(lines) == 4 and all(len(line) == len(lines[0]) for line in lines)
    assert lines[-1][0] == "3"


def test_existing_output_is_refused_unless_forced(tmp_path):
    out = tmp_path / "run"
    learn(_config(1), out)
    with pytest.raises(FileExistsError, match="--force"):
        learn(_config(1), out)
    learn(_config(2), out, force=True)
    assert read_transitions(RunDirectory(out).transitions).n_episodes == 2


def test_interrupted_run_resumes_without_losing_transitions(tmp_path):
    out = tmp_path / "run"

    def interrupt(report):
        if report.episode == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        learn(_config(6), out, callback=interrupt)
    before = read_transitions(RunDirectory(out).transitions)
    assert before.n_episodes == 3

    summary = learn(_config(6), out, resume=True)
    after = read_transitions(RunDirectory(out).transitions)
    assert after.n_episodes == 6 and summary.episodes == 6
    first = after.select(after.episode < 3)
    np.testing.assert_array_equal(first.state, before.state)  # nothing lost or rewritten
    rows = _metrics(RunDirectory(out).metrics)
    assert [int(r["episode"]) for r in rows] == [1, 2, 3, 4, 5, 6]

    # the same run made in one go collects the same episodes
    straight = tmp_path / "straight"
    learn(_config(6), straight)
    np.testing.assert_allclose(
        read_transitions(RunDirectory(straight).transitions).state[: len(first)], first.state
    )


def test_bad_config_values_are_named():
    with pytest.raises(ValueError, match="episodes"):
        LearnConfig(episodes=0)
    with pytest.raises(ValueError, match="unknown NFQConfig option"):
        LearnConfig.from_dict({"nfq": {"hiden": [5, 5]}})
    with pytest.raises(ValueError, match="gamma"):
        LearnConfig(gamma=1.5)
    with pytest.raises(ValueError, match="train_cycles must be an integer >= 1 or None, got 0"):
        LearnConfig(train_cycles=0)


def test_train_cycles_lengthens_training_episodes_and_leaves_the_test_alone():
    config = LearnConfig(task="cartpole-regulator", train_cycles=37, gamma=0.9)
    task = config.make_task()
    reference = LearnConfig(task="cartpole-regulator").make_task()
    assert task.train_cycles == 37 and task.gamma == 0.9
    assert task.test_cycles == reference.test_cycles and reference.train_cycles != 37
    assert LearnConfig.from_dict(config.to_dict()).train_cycles == 37


def test_offline_learning_from_stored_transitions(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app
    from loopfit.control import RandomController
    from loopfit.data import TransitionStore, read_transitions
    from loopfit.loop import run_episodes
    from loopfit.tasks import make_task

    task = make_task("cartpole-balance")
    rng = np.random.default_rng(0)
    data = run_episodes(
        task, RandomController(task.actions, rng), task.sample_train_starts(rng, 30), 200
    ).transitions
    path = tmp_path / "random.parquet"
    TransitionStore(path, task.plant.state_names, ["force"]).append(data)
    out = tmp_path / "offline"
    args = [
        "learn",
        "cartpole-balance",
        "--data",
        str(path),
        "--offline-iterations",
        "3",
        "--epochs",
        "20",
        "--out",
        str(out),
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert len(read_transitions(out / "transitions.parquet")) == len(data)
    rows = (out / "metrics.csv").read_text().splitlines()
    assert rows[0].startswith("iteration,") and len(rows) == 4
    assert (out / "network.safetensors").exists() and (out / "report.html").exists()
    assert (out / "plots" / "test_start0.png").exists()
    missing = CliRunner().invoke(
        app,
        [
            "learn",
            "cartpole-balance",
            "--data",
            str(tmp_path / "none"),
            "--out",
            str(tmp_path / "x"),
        ],
    )
    assert missing.exit_code == 2 and "no stored transitions" in missing.output


def _random_balance_data(tmp_path, episodes=30):
    from loopfit.control import RandomController
    from loopfit.data import TransitionStore
    from loopfit.loop import run_episodes
    from loopfit.tasks import make_task

    task = make_task("cartpole-balance")
    rng = np.random.default_rng(0)
    data = run_episodes(
        task, RandomController(task.actions, rng), task.sample_train_starts(rng, episodes), 200
    ).transitions
    path = tmp_path / "random.parquet"
    TransitionStore(path, task.plant.state_names, ["force"]).append(data)
    return path


def test_offline_selection_by_fqe_tests_only_the_chosen_policy(tmp_path):
    from loopfit.experiment import RunDirectory, learn_offline
    from loopfit.learn.fqe import fqe_config
    from loopfit.metrics import evaluate

    path = _random_balance_data(tmp_path)
    config = LearnConfig(task="cartpole-balance", settings=NFQConfig(rprop=RpropConfig(epochs=20)))
    fqe = fqe_config(hidden=(8,), rprop=RpropConfig(epochs=20))
    out = tmp_path / "fqe"
    summary = learn_offline(
        config, path, out, 3, select="fqe", candidates=[1, 3], fqe_iterations=4, fqe=fqe
    )
    selection = summary.selection
    ranking = selection["ranking"]
    assert selection["by"] == "fqe" and sorted(k for k, _ in ranking) == [1, 3]
    assert ranking[0][1] <= ranking[1][1] and selection["chosen_iteration"] == ranking[0][0]
    rows = (out / "metrics.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert len(rows) == 4
    success = header.index("eval_success")
    assert all(row.split(",")[success] == "" for row in rows[1:]), "no iteration was tested"
    run = RunDirectory(out)
    chosen_file = out / "candidates" / f"iteration-{selection['chosen_iteration']:04d}"
    assert (chosen_file / "network.safetensors").read_bytes() == run.best_network.read_bytes()
    assert sorted(p.name for p in (out / "candidates").iterdir()) == [
        "iteration-0001",
        "iteration-0003",
    ]
    stored = run.load_summary()
    assert stored.selection == selection
    task = config.make_task()
    again = evaluate(
        task,
        run.load_controller("best"),
        task.test_start_states(),
        stop_on_failure=config.stop_eval_on_failure,
    )
    assert selection["test"]["success"] == again.success
    assert selection["test"]["failures"] == again.failures
    assert (summary.best is not None) == again.success
    assert summary.first_success == summary.best, "one policy was tested"
    expected = again.mean_cycles_outside_goal if task.goal is not None else again.mean_cost
    assert selection["test"]["cost"] == (pytest.approx(expected) if again.complete else None)

    only_last = learn_offline(
        config, path, tmp_path / "last", 3, select="fqe", candidates=[3], fqe_iterations=2, fqe=fqe
    )
    assert only_last.selection["chosen_iteration"] == 3
    last = RunDirectory(tmp_path / "last")
    assert (last.path / "best.safetensors").read_bytes() == (
        last.path / "network.safetensors"
    ).read_bytes()


def test_offline_selection_by_fqe_ranks_a_continuous_policy(tmp_path):
    from loopfit.experiment import RunDirectory, learn_offline
    from loopfit.learn.fqe import fqe_config

    path = _random_balance_data(tmp_path, episodes=10)
    config = LearnConfig(
        task="cartpole-balance",
        learner="nfqca",
        settings={
            "critic_hidden": [6],
            "actor_hidden": [4],
            "critic_rprop": {"epochs": 10},
            "actor_rprop": {"epochs": 10},
        },
    )
    fqe = fqe_config(hidden=(6,), rprop=RpropConfig(epochs=10))
    out = tmp_path / "nfqca"
    summary = learn_offline(
        config, path, out, 2, select="fqe", candidates=[1, 2], fqe_iterations=3, fqe=fqe
    )
    ranking = summary.selection["ranking"]
    assert sorted(k for k, _ in ranking) == [1, 2] and all(np.isfinite(c) for _, c in ranking)
    chosen = out / "candidates" / f"iteration-{summary.selection['chosen_iteration']:04d}"
    stored = sorted(p.name for p in chosen.iterdir())
    assert any("actor" in name for name in stored), stored
    run = RunDirectory(out)
    for name in stored:
        best = run.path / name.replace("network", "best")
        assert best.read_bytes() == (chosen / name).read_bytes(), name


def test_the_selections_check_is_printed_and_reported_without_a_cost_when_it_stopped(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app
    from loopfit.report import write_report

    path = _random_balance_data(tmp_path, episodes=5)
    out = tmp_path / "run"
    args = ["learn", "cartpole-balance", "--data", str(path), "--offline-iterations", "2"]
    args += ["--epochs", "5", "--select", "fqe", "--fqe-iterations", "2", "--no-plots"]
    result = CliRunner().invoke(app, [*args, "--no-report", "--out", str(out)])
    assert result.exit_code == 0, result.output
    test = RunDirectory(out).load_summary().selection["test"]
    printed = " ".join(result.output.split())
    html = write_report(out).read_text()
    if test["complete"]:
        assert test["cost"] is not None and f"cost {test['cost']:.4g}" in printed
    else:  # five random episodes: the check almost surely stops at a failure
        assert test["cost"] is None and "stopped at the first failure" in printed
        assert "stopped at the first failure (no mean cost)" in html
    assert "Its one test, which the choice did not use" in html


def test_offline_selection_errors_name_the_value(tmp_path):
    from typer.testing import CliRunner

    from loopfit.cli import app
    from loopfit.experiment import learn_offline
    from loopfit.experiment.offline import candidate_iterations

    assert candidate_iterations(120) == [30, 60, 90, 120] and candidate_iterations(2) == [1, 2]
    path = _random_balance_data(tmp_path, episodes=2)
    config = LearnConfig(task="cartpole-balance")
    with pytest.raises(ValueError, match="select must be one of test, fqe, got 'best'"):
        learn_offline(config, path, tmp_path / "a", 2, select="best")
    with pytest.raises(ValueError, match=r"integers in 1..2 .* got \[0, 3\]"):
        learn_offline(config, path, tmp_path / "b", 2, select="fqe", candidates=[0, 3])
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    runner = CliRunner()
    result = runner.invoke(app, ["learn", "cartpole-balance", "--select", "fqe"])
    assert result.exit_code == 2 and "need --data" in result.output
    bad = ["learn", "cartpole-balance", "--data", str(path), "--select", "fqe", "--candidates"]
    result = runner.invoke(app, [*bad, "1,x", "--out", str(tmp_path / "d")])
    assert result.exit_code == 2 and "'1,x'" in result.output


def test_prior_controller_collects_the_first_episodes_and_data_can_be_reused(tmp_path):
    from loopfit.control import NearestAction
    from loopfit.control.baselines import lqr_design
    from loopfit.tasks import make_task

    task = make_task("cartpole-regulator")
    nfq = NFQConfig(rprop=RpropConfig(epochs=5))
    first = LearnConfig(episodes=3, prior="lqr", prior_episodes=2, settings=nfq)
    learn(first, tmp_path / "a")
    data = read_transitions(tmp_path / "a" / "transitions.parquet")
    lqr = NearestAction(lqr_design(task).controller(-10.0, 10.0), task.actions)
    prior_rows = data.episode < 2
    lqr.reset(int(prior_rows.sum()))
    np.testing.assert_array_equal(
        data.action_index[prior_rows], lqr.act_index(data.state[prior_rows])
    )
    second = LearnConfig(episodes=5, initial_data=str(tmp_path / "a"), settings=nfq)
    summary = learn(second, tmp_path / "b")
    both = read_transitions(tmp_path / "b" / "transitions.parquet")
    assert summary.episodes == 5 and sorted(set(both.episode)) == [0, 1, 2, 3, 4]
    np.testing.assert_array_equal(both.state[: len(data)], data.state)
    with pytest.raises(ValueError, match="prior and prior_episodes"):
        LearnConfig(prior="lqr")


def test_a_continuous_learner_gets_the_prior_controller_unquantised(tmp_path):
    from loopfit.control.baselines import baseline_controllers
    from loopfit.tasks import make_task

    task = make_task("maglev-regulator")
    config = LearnConfig(
        task="maglev-regulator",
        episodes=2,
        prior="lqr",
        prior_episodes=1,
        learner="nfqca",
        iterations_per_episode=1,
        settings={"critic_rprop": {"epochs": 2}, "actor_rprop": {"epochs": 2}},
    )
    learn(config, tmp_path / "run")
    data = read_transitions(tmp_path / "run" / "transitions.parquet")
    prior_rows = data.episode == 0
    assert prior_rows.sum() == task.train_cycles  # the scheduled LQR never drops the ball
    lqr = baseline_controllers(task)["LQR (set-point scheduled)"]
    np.testing.assert_allclose(
        data.action[prior_rows], lqr.act(data.state[prior_rows]), rtol=1e-6, atol=1e-6
    )
    assert not np.isin(data.action[prior_rows, 0], task.actions[:, 0]).all()


def test_nfqca_exploration_option_warns_that_the_loop_uses_epsilon():
    with pytest.warns(UserWarning, match="explores with `epsilon`"):
        LearnConfig(learner="nfqca", settings={"exploration": 0.3})


@pytest.mark.parametrize(
    ("option", "stored"), [("average", "q_earlier1"), ("ensemble", "q_member1")]
)
def test_an_averaged_or_ensemble_q_run_stores_every_network_and_reloads_its_policy(
    tmp_path, option, stored
):
    config = LearnConfig(
        task="cartpole-regulator",
        episodes=3,
        seed=3,
        settings=NFQConfig(rprop=RpropConfig(epochs=20), reinitialise=True, **{option: 2}),
    )
    learn(config, tmp_path / "run")
    run = RunDirectory(tmp_path / "run")
    assert (run.path / f"network-{stored}.safetensors").exists()
    controller = run.load_controller("latest")
    assert len(controller.nets) == 2
    assert not np.array_equal(controller.nets[0].theta, controller.nets[1].theta)
    assert controller.act(np.zeros((2, 4))).shape == (2, 1)


def test_greedy_training_episodes_take_the_learners_collecting_controller(tmp_path, monkeypatch):
    from loopfit.learn import NFQ

    calls = []
    original = NFQ.collecting_controller

    def recording(self, rng):
        calls.append(rng)
        return original(self, rng)

    monkeypatch.setattr(NFQ, "collecting_controller", recording)
    config = LearnConfig(
        task="cartpole-regulator",
        episodes=3,
        seed=3,
        settings=NFQConfig(
            rprop=RpropConfig(epochs=20), reinitialise=True, ensemble=2, member_exploration=True
        ),
    )
    learn(config, tmp_path / "run")
    assert len(calls) == 3 and all(isinstance(r, np.random.Generator) for r in calls)
    controller = RunDirectory(tmp_path / "run").load_controller("latest")
    assert len(controller.nets) == 2  # the stored policy is the ensemble's mean


def test_a_config_of_the_earlier_format_loads_with_its_settings_typed(tmp_path):
    """Run directories written before typed settings hold ``nfq:`` and ``options:`` keys."""
    from loopfit.learn.nfqca import NFQCAConfig

    old = tmp_path / "config.yaml"
    old.write_text("task: pole-balance\nnfq:\n  hidden: [4]\n  rprop: {epochs: 7}\noptions: {}\n")
    config = LearnConfig.load(old)
    assert config.settings == NFQConfig(hidden=(4,), rprop=RpropConfig(epochs=7))
    other = {"learner": "nfqca", "nfq": {"hidden": [9]}, "options": {"critic_hidden": [3]}}
    assert LearnConfig.from_dict(other).settings == NFQCAConfig(critic_hidden=(3,))
    again = LearnConfig.from_dict(config.as_dict())
    assert again == config and "settings" in config.as_dict() and "nfq" not in config.as_dict()
    with pytest.raises(ValueError, match=r"\['rprop.epoch'\] of learner 'nfq'; valid: delta0"):
        LearnConfig.from_dict({"settings": {"rprop": {"epoch": 3}}})
