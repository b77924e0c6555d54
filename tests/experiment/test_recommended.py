"""The tasks' recommended settings and how `loopfit learn` starts from them."""

import pytest
from typer.testing import CliRunner

from loopfit.bench.quality import QUALITY_TASKS
from loopfit.bench.scripts import nfq_cstr, nfqca_maglev
from loopfit.cli import app
from loopfit.cli.learn import chosen_recommendation
from loopfit.experiment import LearnConfig
from loopfit.experiment.config import upgraded
from loopfit.experiment.recommended import RECOMMENDATIONS, recommendation
from loopfit.tasks import make_task

runner = CliRunner()


def test_every_recommendation_is_a_valid_setting_of_a_task_judged_on_its_own():
    for r in RECOMMENDATIONS:
        learn_task = make_task(r.learn_task)
        assert r.learn_task == r.task or learn_task.judged_on == r.task, r.task
        config = LearnConfig.from_dict({**r.overrides(), "task": r.learn_task})
        assert config.episodes == r.episodes
    assert recommendation("pole-balance") is None


def test_the_quality_table_learns_with_the_recommendations():
    learned = {q.task: q for q in QUALITY_TASKS if q.learned}
    assert set(learned) == {r.task for r in RECOMMENDATIONS}
    for r in RECOMMENDATIONS:
        assert dict(learned[r.task].setting) == dict(r.setting)
        assert learned[r.task].episodes == r.episodes


def test_recorded_benchmark_settings_are_the_reactor_and_maglev_recommendations():
    """The CSTR and maglev recommendations are their benchmarks' recorded settings."""
    for task, module in (("cstr-temperature", nfq_cstr), ("maglev-regulator", nfqca_maglev)):
        assert upgraded(dict(module.SETTING)) == dict(recommendation(task).setting)


def test_overrides_are_fresh_copies():
    r = recommendation("cartpole-regulator")
    first = r.overrides()
    first["settings"]["critic_hidden"].append(99)
    assert r.overrides()["settings"]["critic_hidden"] == [20, 20]


@pytest.mark.parametrize(
    ("given", "options", "config", "expected"),
    [
        ({}, [], None, True),  # nothing of its own: the recommendation
        ({"learner": "nfq"}, [], None, False),
        ({"hidden": "5,5"}, [], None, False),  # an NFQ flag names NFQ
        ({"epochs": 10}, [], None, False),
        ({}, ["rprop.kernel=compiled"], None, False),
        ({"episodes": 3, "seed": 1, "epsilon": 0.2}, [], None, True),  # not learner settings
        ({}, [], "x.yaml", False),
    ],
)
def test_the_recommendation_applies_when_the_command_names_no_setting(
    given, options, config, expected, tmp_path
):
    found = chosen_recommendation(
        "cartpole-regulator",
        None,
        config_file=None if config is None else tmp_path / config,
        data=None,
        given=given,
        options=options,
    )
    assert (found is not None) is expected
    forced = chosen_recommendation(
        "cartpole-regulator", True, config_file=None, data=None, given=given, options=options
    )
    assert forced is recommendation("cartpole-regulator")
    never = chosen_recommendation(
        "cartpole-regulator", False, config_file=None, data=None, given={}, options=[]
    )
    assert never is None


def test_learn_starts_from_the_recommendation_and_says_so(tmp_path):
    out = tmp_path / "run"
    args = ["learn", "cartpole-regulator", "--episodes", "1", "--no-plots", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "setting: recommended for cartpole-regulator" in result.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.task == "cartpole-regulator-smooth" and config.learner == "nfqca"
    assert config.episodes == 1 and config.settings.hint_to_goal_repeat == 100
    judged = runner.invoke(app, ["eval", str(out), "--which", "latest"])
    assert judged.exit_code == 0, judged.output
    text = " ".join(judged.output.split())  # the table's title wraps
    assert "learned on cartpole-regulator-smooth" in text and "LQR" in text

    plain = runner.invoke(app, [*args, "--no-recommended", "--force"])
    assert plain.exit_code == 0, plain.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.task == "cartpole-regulator" and config.learner == "nfq"

    tuned = ["--recommended", "--set", "actor_rprop.epochs=5", "--force"]
    result = runner.invoke(app, [*args, *tuned])
    assert result.exit_code == 0, result.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.learner == "nfqca" and config.settings.actor_rprop.epochs == 5


def test_recommended_where_there_is_none_is_a_clear_error(tmp_path):
    result = runner.invoke(app, ["learn", "pole-balance", "--recommended"])
    assert result.exit_code == 2
    assert "'pole-balance' has no recommended setting" in result.output
    assert "cartpole-regulator" in result.output
    result = runner.invoke(
        app, ["learn", "cartpole-regulator", "--recommended", "--config", str(tmp_path / "c.yaml")]
    )
    assert result.exit_code == 2 and "either --config or --recommended" in result.output
