import numpy as np
from typer.testing import CliRunner

from loopfit.cli import app

runner = CliRunner()


def test_tasks_lists_registered_tasks():
    result = runner.invoke(app, ["tasks"])
    assert result.exit_code == 0 and "cartpole-regulator" in result.output


def test_unknown_task_and_bad_options_are_clear_errors(tmp_path):
    result = runner.invoke(app, ["learn", "cartpole-regulater", "--out", str(tmp_path / "r")])
    assert (
        result.exit_code == 2
        and "valid: aircraft-pitch" in result.output
        and "cartpole-regulator" in result.output
    )
    result = runner.invoke(app, ["learn", "cartpole-regulator", "--hidden", "5,x"])
    assert result.exit_code == 2 and "--hidden" in result.output
    result = runner.invoke(app, ["learn", "cartpole-regulator", "--episodes", "0"])
    assert result.exit_code == 2


def test_learn_then_eval_writes_plots_and_a_table(tmp_path):
    out = tmp_path / "run"
    args = ["learn", "cartpole-regulator", "--episodes", "2", "--epochs", "10", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert (out / "report.html").stat().st_size > 100_000
    assert (out / "plots" / "learning_curve_episode.png").stat().st_size > 10_000
    assert (out / "plots" / "test_start0.png").stat().st_size > 10_000
    again = runner.invoke(app, args)
    assert again.exit_code == 2 and "--force" in again.output
    result = runner.invoke(app, ["eval", str(out), "--which", "latest"])
    assert result.exit_code == 0, result.output
    assert "LQR" in result.output and "linear (NFQ 2005)" in result.output


def test_learn_without_report_writes_the_two_plots(tmp_path):
    out = tmp_path / "run"
    args = ["learn", "pole-balance", "--episodes", "1", "--epochs", "5", "--no-report"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert not (out / "report.html").exists()
    assert (out / "plots" / "learning_curve.png").exists()
    assert (out / "plots" / "test_trajectories.png").exists()


def test_unknown_benchmark_is_a_clear_error():
    result = runner.invoke(app, ["bench", "no-such-benchmark"])
    assert result.exit_code == 2
    assert "no benchmark protocol 'no-such-benchmark'" in result.output


def test_learn_with_another_learner_and_its_settings(tmp_path):
    out = tmp_path / "run"
    args = ["learn", "pole-balance", "--learner", "nfvi", "--episodes", "1", "--no-plots"]
    args += ["--set", "state_source=grid", "--set", "points_per_dim=5"]
    args += ["--set", "rprop.epochs=5", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    from loopfit.experiment import LearnConfig

    config = LearnConfig.load(out / "config.yaml")
    assert config.learner == "nfvi" and config.learner_settings().points_per_dim == 5
    result = runner.invoke(app, ["eval", str(out), "--which", "latest"])
    assert result.exit_code == 0 and "NFVI (latest)" in result.output
    bad = runner.invoke(app, ["learn", "pole-balance", "--learner", "nfvi", "--set", "nope=1"])
    assert bad.exit_code == 2 and "unknown NFVIConfig option" in bad.output


def test_learn_sets_nfq_options_beyond_the_flags(tmp_path):
    from loopfit.experiment import LearnConfig

    out = tmp_path / "run"
    args = ["learn", "pole-balance", "--episodes", "1", "--epochs", "5", "--no-plots"]
    args += ["--set", "average=2", "--set", "rprop.weight_decay=1e-5", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    nfq = LearnConfig.load(out / "config.yaml").settings
    assert nfq.average == 2 and nfq.rprop.weight_decay == 1e-5 and nfq.rprop.epochs == 5
    bad = runner.invoke(app, ["learn", "pole-balance", "--set", "averag=2"])
    assert bad.exit_code == 2 and "unknown NFQConfig option" in bad.output


def test_learn_reads_a_config_file_under_the_flags_given_and_set(tmp_path):
    from loopfit.experiment import LearnConfig

    settings = tmp_path / "settings.yaml"
    settings.write_text(
        "task: pole-balance\nepisodes: 3\niterations_per_episode: 2\n"
        "nfq:\n  average: 2\n  hidden: [4]\n  rprop:\n    epochs: 4\n"
    )
    out = tmp_path / "run"
    args = ["learn", "pole-balance", "--config", str(settings), "--episodes", "1"]
    args += ["--set", "rprop.epochs=3", "--no-plots", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.episodes == 1  # the flag given beats the file
    assert config.iterations_per_episode == 2  # the file beats the flag's default (3)
    assert config.settings.average == 2 and tuple(config.settings.hidden) == (4,)
    assert config.settings.rprop.epochs == 3  # --set beats the file
    assert config.settings.hint_to_goal_repeat == 100  # untouched flags keep their defaults


def test_learn_config_file_errors_name_the_file_and_the_problem(tmp_path):
    def learn_with(text: str | None) -> str:
        path = tmp_path / "settings.yaml"
        if text is not None:
            path.write_text(text)
        args = ["learn", "pole-balance", "--config", str(path), "--out", str(tmp_path / "r")]
        result = runner.invoke(app, args)
        assert result.exit_code == 2
        return result.output

    assert "is for task 'cartpole-swingup'" in learn_with("task: cartpole-swingup\n")
    assert "unknown LearnConfig option(s) ['iterations']" in learn_with("iterations: 2\n")
    assert "must hold a mapping" in learn_with("- 1\n- 2\n")
    assert "not valid YAML" in learn_with("nfq: [\n")
    (tmp_path / "settings.yaml").unlink()
    assert "cannot read --config" in learn_with(None)


def test_learn_passes_the_discount_of_gamma_to_the_learner(tmp_path, monkeypatch):
    import loopfit.experiment.run as run_module

    seen = []
    make = run_module.make_learner

    def recording_make_learner(name, task, settings, seed=0):
        seen.append(task.gamma)
        return make(name, task, settings, seed=seed)

    monkeypatch.setattr(run_module, "make_learner", recording_make_learner)
    args = ["learn", "cartpole-regulator", "--episodes", "1", "--epochs", "2", "--no-plots"]
    result = runner.invoke(app, [*args, "--gamma", "0.5", "--out", str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    assert seen == [0.5]


def test_learn_collects_training_episodes_of_train_cycles(tmp_path):
    from loopfit.data import read_transitions
    from loopfit.experiment import RunDirectory

    out = tmp_path / "r"
    args = ["learn", "pole-balance", "--episodes", "2", "--epochs", "2", "--no-plots"]
    result = runner.invoke(app, [*args, "--train-cycles", "7", "--out", str(out)])
    assert result.exit_code == 0, result.output
    data = read_transitions(RunDirectory(out).transitions)
    assert data.n_episodes == 2 and len(data) <= 14
    assert np.bincount(data.episode).max() == 7  # cut at 7 cycles, not the task's 3000


def test_peers_lists_the_separate_environments_and_refuses_unknown_ones(tmp_path):
    result = runner.invoke(app, ["peers", "--root", str(tmp_path)])
    assert result.exit_code == 0 and "d3rlpy" in result.output and "not built" in result.output
    bad = runner.invoke(app, ["peers", "--install", "sb4", "--root", str(tmp_path)])
    assert bad.exit_code == 2 and "known: d3rlpy, mushroom" in bad.output


def test_learn_with_a_bench_config_builds_the_benchmark_trials_config(tmp_path, monkeypatch):
    """README: `loopfit learn TASK --config bench/configs/X.yaml` reruns one trial of X."""
    from pathlib import Path

    import yaml

    import loopfit.cli.learn as learn_module
    from loopfit.experiment import LearnConfig

    seen = []

    def record_and_stop(config, *args, **kwargs):
        seen.append(config)
        raise RuntimeError("stop: the configuration is what is tested, not the learning")

    monkeypatch.setattr(learn_module, "learn", record_and_stop)
    path = Path(__file__).parents[1] / "bench/configs/nfq-cartpole-swingup-averaged-it4.yaml"
    args = ["learn", "cartpole-swingup", "--config", str(path), "--episodes", "150"]
    runner.invoke(app, [*args, "--seed", "3", "--out", str(tmp_path / "r")])
    overrides = yaml.safe_load(path.read_text())
    trial = LearnConfig.from_dict(
        {**overrides, "task": "cartpole-swingup", "episodes": 150, "seed": 3}
    )
    assert seen and seen[0] == trial


def test_learn_reads_the_settings_key_and_puts_the_shorthand_flags_into_the_settings(tmp_path):
    from loopfit.experiment import LearnConfig

    settings = tmp_path / "settings.yaml"
    settings.write_text("episodes: 1\nsettings:\n  average: 2\n  rprop:\n    epochs: 4\n")
    out = tmp_path / "run"
    args = ["learn", "pole-balance", "--config", str(settings), "--reinit", "--htg", "0"]
    result = runner.invoke(app, [*args, "--no-plots", "--out", str(out)])
    assert result.exit_code == 0, result.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.episodes == 1 and config.settings.average == 2
    assert config.settings.rprop.epochs == 4 and config.settings.reinitialise
    assert config.settings.hint_to_goal_repeat == 0


def test_learn_seeds_in_lockstep_writes_a_directory_per_seed_and_a_summary(tmp_path):
    out = tmp_path / "seeds"
    args = ["learn", "cartpole-regulator", "--episodes", "2", "--epochs", "10", "--out", str(out)]
    result = runner.invoke(app, [*args, "--seeds", "1,3-4"])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["seed-1", "seed-3", "seed-4", "seeds.json"]
    assert "median" in result.output and "0 of 3 seeds" in result.output
    resumed = runner.invoke(app, [*args, "--seeds", "1,3-4", "--resume", "--episodes", "3"])
    assert resumed.exit_code == 0, resumed.output
    assert (out / "seed-4" / "metrics.csv").read_text().count("\n") == 4  # header + 3 episodes
    for bad in ("1-x", "", "2,2", "-1"):
        result = runner.invoke(app, [*args, "--seeds", bad])
        assert result.exit_code == 2 and "--seeds" in result.output and "0-9" in result.output
    result = runner.invoke(app, [*args, "--seeds", "0-1", "--seed", "2"])
    assert result.exit_code == 2 and "either --seed or --seeds" in result.output


def test_tune_shares_set_settings_and_runs_lockstep_batches(tmp_path):
    import json

    import yaml

    out = tmp_path / "tune"
    args = ["tune", "pole-balance", "--trials", "2", "--episodes", "2", "--batch", "2"]
    args += ["--set", "rprop.weight_decay=1e-5", "--set", "rprop.kernel=compiled"]
    args += ["--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    trials = json.loads((out / "results.json").read_text())["trials"]
    assert [t["state"] for t in trials] == ["COMPLETE", "COMPLETE"]
    rprop = yaml.safe_load((out / "best.yaml").read_text())["settings"]["rprop"]
    assert rprop["kernel"] == "compiled" and rprop["weight_decay"] == 1e-5
    assert rprop["epochs"] in (100, 300, 600)  # sampled: the space's settings win
