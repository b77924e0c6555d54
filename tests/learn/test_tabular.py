import csv
import dataclasses

import numpy as np
import pytest
from typer.testing import CliRunner

from loopfit.cli import app
from loopfit.control.base import EpsilonGreedy
from loopfit.control.tabular import TabularPolicy
from loopfit.experiment import LearnConfig, learn
from loopfit.experiment.rundir import RunDirectory
from loopfit.learn import LEARNERS, SARSA, QLearning, TabularConfig, make_learner
from loopfit.learn.schedules import ConstantSchedule, ExponentialSchedule, LogSchedule
from loopfit.loop import Step, run_episodes
from loopfit.metrics import evaluate
from loopfit.tasks import make_task

CARTPOLE = make_task("cartpole-balance")
# two cells on the cart position: x < 0 is cell 0, x >= 0 cell 1; alpha 0.5, gamma 0.5, greedy
TWO_CELLS = dict(discretise="edges", edges=[[0.0], [], [], []], alpha=0.5, epsilon=0.0, gamma=0.5)
TABLE = np.array([[0.2, 0.4], [0.6, 0.1]])  # Q(cell, action), costs


def two_cell_learner(cls):
    learner = cls(CARTPOLE, TabularConfig(**TWO_CELLS))
    learner.table[...] = TABLE
    return learner


def step(episode, time, cells, actions, cost, next_cells, failure=None, terminal=None, cut=None):
    """A hand-made cycle of len(episode) episodes on the two-cell discretisation."""
    n = len(episode)

    def observe(c):
        return np.array([[1.0 if ci else -1.0, 0.0, 0.0, 0.0] for ci in c])

    flags = [np.array(f if f is not None else [False] * n) for f in (failure, terminal, cut)]
    return Step(
        episode=np.array(episode),
        time=time,
        observation=observe(cells),
        action=CARTPOLE.actions[actions],
        action_index=np.array(actions),
        cost=np.array(cost, dtype=float),
        next_observation=observe(next_cells),
        failure=flags[0],
        terminal=flags[1] | flags[0],
        truncated=flags[2],
    )


def test_registered_and_built_from_options():
    assert LEARNERS["qlearning"][1:] == ("QLearning", "TabularConfig")
    assert LEARNERS["sarsa"][1:] == ("SARSA", "TabularConfig")
    learner = make_learner(
        "sarsa",
        CARTPOLE,
        {"epsilon": {"kind": "exponential", "start": 0.2, "time_constant": 5000}, "alpha": 0.1},
    )
    assert isinstance(learner, SARSA) and learner.online
    assert learner.config.epsilon == ExponentialSchedule(0.2, 5000)
    assert learner.config.alpha == ConstantSchedule(0.1)
    assert TabularConfig().alpha == LogSchedule(25, 0.1) == TabularConfig().epsilon
    assert learner.discretiser.shape == (3, 3, 6, 3) and learner.table.shape == (162, 2)
    taxi = make_learner("qlearning", make_task("gym/Taxi"))
    assert taxi.discretiser.settings.mode == "onehot" and taxi.table.shape == (500, 6)


def test_q_learning_updates_by_hand():
    learner = two_cell_learner(QLearning)
    learner.observe(
        step(
            episode=[0, 1, 2, 3],
            time=5,
            cells=[0, 1, 1, 0],
            actions=[1, 0, 1, 0],
            cost=[0.05, 0.02, 0.03, 0.04],
            next_cells=[1, 0, 0, 1],
            failure=[False, True, False, False],
            terminal=[False, False, True, False],  # row 2: goal-terminal
            cut=[False, False, False, True],  # row 3: time limit
        )
    )
    expected = TABLE.copy()
    expected[0, 1] = 0.4 + 0.5 * (0.05 + 0.5 * min(0.6, 0.1) - 0.4)  # continuing: c + g min Q
    expected[1, 0] = 0.6 + 0.5 * (1.0 - 0.6)  # failure: C- = 1
    expected[1, 1] = 0.1 + 0.5 * (0.03 - 0.1)  # goal-terminal: c
    expected[0, 0] = 0.2 + 0.5 * (0.04 + 0.5 * 0.1 - 0.2)  # truncated: bootstraps
    np.testing.assert_allclose(learner.table, expected, rtol=0, atol=1e-15)
    assert learner.episodes == 3  # failure, goal and time limit ended their episodes
    td = np.array([0.1 - 0.4, 1.0 - 0.6, 0.03 - 0.1, 0.09 - 0.2])
    assert learner.iterate(None) == pytest.approx(np.mean(td**2))
    assert learner.schedule_step == 3 and learner.iterate(None) == 0.0


def test_rows_sharing_a_pair_move_it_by_their_mean_td_error():
    learner = two_cell_learner(QLearning)
    learner.observe(step([0, 1], 0, [0, 0], [1, 1], [0.0, 0.2], [0, 0], failure=[True, False]))
    # both rows update Q(0, 1) = 0.4: targets 1.0 and 0.2 + 0.5 * 0.2 = 0.3
    assert learner.table[0, 1] == pytest.approx(0.4 + 0.5 * ((1.0 - 0.4) + (0.3 - 0.4)) / 2)


def test_sarsa_updates_by_hand():
    learner = two_cell_learner(SARSA)
    # cycle 0 of episodes 7 (goes on), 8 (fails) and 9 (reaches the goal, TG)
    learner.observe(
        step(
            [7, 8, 9],
            0,
            cells=[0, 1, 1],
            actions=[1, 0, 1],
            cost=[0.05, 0.02, 0.03],
            next_cells=[1, 0, 0],
            failure=[False, True, False],
            terminal=[False, False, True],
        )
    )
    expected = TABLE.copy()
    expected[1, 0] = 0.6 + 0.5 * (1.0 - 0.6)  # failure: at once
    expected[1, 1] = 0.1 + 0.5 * (0.03 - 0.1)  # goal-terminal: at once
    np.testing.assert_allclose(learner.table, expected, atol=1e-15)  # episode 7 waits for a'
    # cycle 1 of episode 7: in cell 1 it takes a' = 0 (not the greedy 1) and hits the time limit
    learner.observe(step([7], 1, [1], [0], [0.03], [0], cut=[True]))
    q_next = expected[1, 0]  # Q(s', a') with the a' taken: 0.8 (Q-learning would use 0.065)
    expected[0, 1] = 0.4 + 0.5 * (0.05 + 0.5 * q_next - 0.4)
    # the truncated cycle bootstraps with the exploring policy's action in s' (greedy here)
    expected[1, 0] += 0.5 * (0.03 + 0.5 * expected[0].min() - expected[1, 0])
    np.testing.assert_allclose(learner.table, expected, atol=1e-15)
    assert learner.episodes == 3 and len(learner._pending.episode) == 0


def test_actions_outside_the_action_set_are_a_clear_error():
    learner = two_cell_learner(QLearning)
    bad = step([4], 0, [0], [0], [0.0], [1])
    bad = Step(**{**bad.__dict__, "action_index": np.array([-1]), "action": np.array([[3.0]])})
    with pytest.raises(ValueError, match=r"episode 4 applied input \[3.0\] at cycle 0"):
        learner.observe(bad)


def test_exploration_schedule_override_and_live_table():
    learner = make_learner("qlearning", CARTPOLE, {"epsilon": 0.0, "alpha": 0.5})
    rng = np.random.default_rng(0)
    greedy = learner.exploring_controller(0.0, rng)  # 0: the learner's schedule, here 0
    assert isinstance(greedy, TabularPolicy) and greedy.table is learner.table
    explorer = learner.exploring_controller(0.3, rng)  # > 0: overrides the schedule
    assert isinstance(explorer, EpsilonGreedy) and explorer.epsilon == 0.3
    snapshot = learner.controller()
    learner.table[:, 0] = 1.0  # action 0 now costs more everywhere
    obs = CARTPOLE.test_start_states(50)
    assert (greedy.act_index(obs) == 1).all() and (snapshot.act_index(obs) == 0).all()
    scheduled = make_learner("qlearning", CARTPOLE)
    assert scheduled.epsilon == 1.0 and scheduled.alpha == 1.0  # log schedule, t = 0
    scheduled.episodes = 197
    scheduled.iterate(None)
    assert scheduled.alpha == pytest.approx(1 - np.log10(198 / 25))  # seed 004's schedule


def test_config_errors_name_the_value_and_what_is_valid():
    with pytest.raises(ValueError, match="discretise must be one of auto, bounds, edges, onehot"):
        TabularConfig(discretise="grid")
    with pytest.raises(ValueError, match=r"epsilon must lie in \[0, 1\], its schedule starts"):
        TabularConfig(epsilon=1.5)
    with pytest.raises(ValueError, match="alpha: unknown schedule kind 'linear'"):
        TabularConfig(alpha={"kind": "linear"})
    with pytest.raises(ValueError, match="buckets, lower and upper need one entry"):
        TabularConfig(buckets=(3, 3))
    with pytest.raises(ValueError, match="covers 4 observation variables but task 'pole-balance'"):
        make_learner("qlearning", make_task("pole-balance"))
    with pytest.raises(ValueError, match="unknown TabularConfig option"):
        make_learner("sarsa", CARTPOLE, {"lambda": 0.9})


def _greedy_return(task, controller):
    """Mean Gymnasium Taxi return (-1 a step, -10 an illegal move, +20 the drop-off) of the
    test set, from loopfit's cost (0.01, 0.1 and 0) and the drop-offs (goal-terminal)."""
    ev = evaluate(task, controller)
    return -100.0 * ev.mean_cost + 20.0 * ev.ended_in_goal / ev.n_episodes, ev


def test_q_learning_learns_taxi(tmp_path):
    # alpha 1 (Taxi is deterministic), epsilon 0.1, the task's gamma 0.99, in rounds of 10
    # episodes; seed 001's alpha 0.1, gamma 0.6 needs thousands of episodes
    config = LearnConfig(
        task="gym/Taxi",
        learner="qlearning",
        settings={"alpha": 1.0, "epsilon": 0.1},
        episodes=500,
        episodes_per_round=10,
        evaluate_every=10**6,
        seed=0,
    )
    learn(config, tmp_path)
    task = config.make_task()
    untrained, _ = _greedy_return(task, make_learner("qlearning", task).controller())
    learned, ev = _greedy_return(task, RunDirectory(tmp_path).load_controller("latest"))
    assert untrained < -190 and learned > -100 and ev.ended_in_goal >= 60, (untrained, ev)
    last = list(csv.DictReader((tmp_path / "metrics.csv").open()))[-1]
    assert int(last["eval_ended_in_goal"]) == ev.ended_in_goal  # learner.controller() == stored


@pytest.mark.parametrize(("cls", "seed", "balanced"), [("qlearning", 0, 1000), ("sarsa", 1, 995)])
def test_discretised_cartpole_balances_200_cycles(tmp_path, cls, seed, balanced):
    # seed 004: (3, 3, 6, 3) buckets (the default), log schedules, gamma 0.98; 300 episodes
    config = LearnConfig(
        task="cartpole-balance",
        learner=cls,
        settings={"gamma": 0.98},
        episodes=300,
        episodes_per_round=10,
        evaluate_every=10**6,
        seed=seed,
    )
    learn(config, tmp_path)
    task = config.make_task()
    controller = RunDirectory(tmp_path).load_controller("latest")
    stats = run_episodes(task, controller, task.test_start_states(), 200, record_transitions=False)
    assert (stats.stats.length == 200).sum() >= balanced
    first = run_episodes(
        task,
        make_learner(cls, task).controller(),
        task.test_start_states(),
        200,
        record_transitions=False,
    )
    assert (first.stats.length == 200).sum() == 0


def test_stored_table_rebuilds_the_controller_and_resumes(tmp_path):
    config = LearnConfig(
        task="cartpole-balance", learner="sarsa", episodes=20, evaluate_every=10**6, seed=3
    )
    learn(config, tmp_path)
    run = RunDirectory(tmp_path)
    loaded = run.load_controller("latest")
    learner = make_learner("sarsa", CARTPOLE, seed=3)
    learner.load_networks(run.load_networks(learner, "latest"))
    assert learner.episodes == 20 and learner.schedule_step == 20
    obs = CARTPOLE.test_start_states(200) * 3  # some beyond the bounds, too
    np.testing.assert_array_equal(loaded.act_index(obs), learner.controller().act_index(obs))
    np.testing.assert_array_equal(loaded.table, learner.table)
    summary = learn(dataclasses.replace(config, episodes=25), tmp_path, resume=True)
    assert summary.episodes == 25
    assert make_learner("qlearning", CARTPOLE).networks()["q"].kind == "q-table"
    other = make_learner("sarsa", CARTPOLE, {"buckets": [1, 1, 6, 3]})
    with pytest.raises(ValueError, match="was learnt with discretiser"):
        other.load_networks(run.load_networks(other, "latest"))


def test_cli_learns_taxi_with_settings(tmp_path):
    out = tmp_path / "taxi"
    args = ["learn", "gym/Taxi", "--learner", "qlearning", "--episodes", "3", "--no-plots"]
    args += ["--set", "alpha=0.1", "--set", "gamma=0.6", "--out", str(out)]
    args += ["--set", "epsilon={kind: exponential, start: 0.2, time_constant: 5000}"]
    runner = CliRunner()
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    settings = LearnConfig.load(out / "config.yaml").learner_settings()
    assert settings.epsilon == ExponentialSchedule(0.2, 5000) and settings.gamma == 0.6
    assert (out / "network.safetensors").exists()
    assert len(list(csv.DictReader((out / "metrics.csv").open()))) == 3
    bad = runner.invoke(app, ["learn", "gym/Taxi", "--learner", "sarsa", "--set", "alpha=2"])
    assert bad.exit_code == 2 and "alpha must lie in [0, 1]" in bad.output
