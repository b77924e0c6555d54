"""Batch sampling rounds, growing start sets and the learner registry in the learning loop."""

import csv
import dataclasses

import numpy as np
import pytest

from loopfit.data import read_transitions
from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.experiment.rounds import train_start
from loopfit.learn import NFQConfig, RpropConfig
from loopfit.learn.registry import LEARNERS, learner_class, learner_config, make_learner
from loopfit.tasks import make_task

SMALL = NFQConfig(rprop=RpropConfig(epochs=10))


def _config(**overrides) -> LearnConfig:
    settings = dict(task="cartpole-regulator", episodes=6, seed=2, settings=SMALL)
    return LearnConfig(**{**settings, **overrides})


def test_rounds_collect_several_episodes_between_relearning(tmp_path):
    config = _config(episodes_per_round=3, greedy_per_round=1, epsilon=0.5)
    learn(config, tmp_path / "run")
    run = RunDirectory(tmp_path / "run")
    data = read_transitions(run.transitions)
    assert sorted(np.unique(data.episode)) == list(range(6))
    with open(run.metrics, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["episode"]) for r in rows] == [1, 2, 3, 4, 5, 6]
    # the learner ran after episodes 3 and 6 only: the MSE is written on those rows alone
    assert [r["nfq_mse"] != "nan" for r in rows] == [False, False, True] * 2
    assert [r["eval_success"] != "" for r in rows] == [False, False, True] * 2


def test_one_episode_per_round_is_the_default_protocol(tmp_path):
    """Rounds of one give exactly the data of the plain iterative loop, episode for episode."""
    a = learn(_config(episodes=3), tmp_path / "a")
    b = learn(_config(episodes=3, episodes_per_round=1, greedy_per_round=1), tmp_path / "b")
    da = read_transitions(RunDirectory(tmp_path / "a").transitions)
    db = read_transitions(RunDirectory(tmp_path / "b").transitions)
    np.testing.assert_array_equal(da.state, db.state)
    assert a.cycles_total == b.cycles_total


def test_greedy_part_of_a_round_does_not_explore(tmp_path):
    """With epsilon 1, the exploring episodes are random, the greedy ones are not."""
    task = make_task("cartpole-regulator")
    config = _config(episodes=4, episodes_per_round=4, greedy_per_round=2, epsilon=1.0)
    learn(config, tmp_path / "run", task=task)
    data = read_transitions(RunDirectory(tmp_path / "run").transitions)
    greedy = data.select(data.episode < 2)
    explore = data.select(data.episode >= 2)
    # the untrained greedy network picks one action nearly everywhere; random picks both
    assert len(np.unique(explore.action_index)) == 2
    counts = np.bincount(greedy.action_index, minlength=2) / len(greedy)
    assert counts.max() > 0.9


def test_growing_start_set_starts_near_the_goal_and_grows_to_the_full_box():
    task = make_task("cartpole-regulator")
    config = _config(growing_starts=100, growing_starts_from=0.1)
    firsts = np.concatenate(
        [train_start(config, task, np.random.default_rng(i), 0) for i in range(200)]
    )
    lasts = np.concatenate(
        [train_start(config, task, np.random.default_rng(i), 100) for i in range(200)]
    )
    # x starts in [-2.3, 2.3] m: the first episodes within 10% of it, later the full box
    assert np.abs(firsts[:, 0]).max() <= 0.23 + 1e-12
    assert np.abs(lasts[:, 0]).max() > 1.5
    halfway = train_start(config, task, np.random.default_rng(0), 50)
    full = train_start(config, task, np.random.default_rng(0), 100)
    np.testing.assert_allclose(halfway, 0.55 * full)


def test_learning_config_validates_new_settings():
    with pytest.raises(ValueError, match="greedy_per_round"):
        _config(episodes_per_round=2, greedy_per_round=3)
    with pytest.raises(ValueError, match="growing_starts"):
        _config(growing_starts=10, growing_starts_from=0.0)
    with pytest.raises(ValueError, match="unknown learner 'dqn'"):
        _config(learner="dqn")
    with pytest.raises(ValueError, match="not `options`"):  # the old format's other key
        LearnConfig.from_dict({"options": {"hidden": [3]}})
    with pytest.raises(TypeError, match="must be a NFVIConfig"):
        _config(learner="nfvi")  # NFQ's settings given to another learner


def test_registry_builds_learners_and_their_settings():
    task = make_task("cartpole-regulator")
    learner = make_learner("nfq", task, {"hidden": [3], "rprop": {"epochs": 5}}, seed=1)
    assert learner.config.hidden == (3,) and learner.config.rprop.epochs == 5
    assert learner_class("nfq").name == "nfq"
    with pytest.raises(ValueError, match="unknown NFQConfig option"):
        learner_config("nfq", {"hiden": [3]})
    with pytest.raises(ValueError, match="unknown learner"):
        learner_class("dqn")
    for name in LEARNERS:
        assert learner_class(name).name == name


def test_config_with_options_round_trips_through_yaml(tmp_path):
    config = dataclasses.replace(_config(), learner="nfqca", settings={"critic_hidden": [4, 4]})
    config.save(tmp_path / "c.yaml")
    assert LearnConfig.load(tmp_path / "c.yaml") == config


@pytest.mark.parametrize(
    ("learner", "options"),
    [
        ("nfvi", {"state_source": "transitions", "rprop": {"epochs": 20}}),
        ("nfpi", {"rprop": {"epochs": 20}, "truncated": "bootstrap"}),
        ("nfqca", {"critic_rprop": {"epochs": 20}, "actor_rprop": {"epochs": 10}}),
    ],
)
def test_the_loop_runs_any_registered_learner_and_rebuilds_its_controller(
    tmp_path, learner, options
):
    config = LearnConfig(
        task="pole-balance",
        episodes=4,
        episodes_per_round=2,
        seed=1,
        epsilon=0.2,
        learner=learner,
        settings=options,
    )
    summary = learn(config, tmp_path / "run")
    run = RunDirectory(tmp_path / "run")
    assert summary.episodes == 4 and run.network.exists()
    assert LearnConfig.load(run.config) == config
    controller = run.load_controller("latest")
    assert controller.act(np.zeros((3, 2))).shape == (3, 1)
    with open(run.metrics, newline="") as f:
        assert len(list(csv.DictReader(f))) == 4
