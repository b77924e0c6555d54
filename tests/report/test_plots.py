"""Plots: every function writes a non-empty PNG and SVG; value maps of several controllers."""

import csv
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from loopfit.experiment import LearnConfig, learn
from loopfit.experiment.rundir import METRICS_COLUMNS
from loopfit.learn import NFQConfig, RpropConfig
from loopfit.learn.nfq import NFQ
from loopfit.learn.nfqca import NFQCA
from loopfit.learn.tabular import QLearning, TabularConfig
from loopfit.loop import run_episodes
from loopfit.report import (
    plot_benchmark_vs_published,
    plot_comparison,
    plot_learning_curve,
    plot_learning_curves,
    plot_policy_map_discrete,
    plot_test_trajectories,
    plot_transitions,
    plot_value_map,
    save_figure,
)
from loopfit.report.plots import figure_paths, value_and_policy
from loopfit.tasks import make_task
from loopfit.tasks.from_gym import task_from_gym

torch.set_num_threads(1)


def _written(png):
    """Assert that the PNG and its SVG twin exist and are real images; return both."""
    png, svg = figure_paths(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 5_000
    text = svg.read_text()
    assert "<svg" in text and svg.stat().st_size > 5_000
    return png, svg


def _write_metrics(path, episodes, seed, dt_s=0.1, evaluate_every=2):
    """A hand-made metrics.csv: eval every ``evaluate_every`` episodes, one incomplete."""
    rng = np.random.default_rng(seed)
    path.mkdir(parents=True, exist_ok=True)
    cycles = 0
    with open(path / "metrics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=METRICS_COLUMNS)
        writer.writeheader()
        for ep in range(1, episodes + 1):
            length = int(rng.integers(5, 100))
            cycles += length
            row = {
                "episode": ep,
                "cycles_total": cycles,
                "interaction_time_s": round(cycles * dt_s, 6),
                "episode_cycles": length,
                "episode_cost": round(0.01 * length, 4),
                "episode_failed": bool(length < 100),
                "nfq_mse": rng.random() * 0.01,
                "wall_s": ep * 0.1,
            }
            if ep % evaluate_every == 0:
                complete = ep > 2
                row.update(
                    eval_success=ep > episodes // 2,
                    eval_failures=int(rng.integers(0, 50)) if ep <= episodes // 2 else 0,
                    eval_ended_in_goal=int(rng.integers(0, 1000)),
                    eval_mean_cycles_outside_goal=100.0 / ep + rng.random(),
                    eval_complete=complete,
                )
            writer.writerow(row)
    (path / "config.yaml").write_text("task: cartpole-regulator\nlearner: nfq\n")
    return path


@pytest.fixture(scope="module")
def pole_run(tmp_path_factory):
    """A real two-episode NFQ run on pole-balance (a few seconds)."""
    out = tmp_path_factory.mktemp("runs") / "pole"
    config = LearnConfig(
        task="pole-balance", episodes=2, seed=1, settings=NFQConfig(rprop=RpropConfig(epochs=5))
    )
    learn(config, out)
    return out


@pytest.fixture(scope="module")
def pole():
    return make_task("pole-balance")


def test_plotting_needs_no_display_and_leaves_pyplot_alone(tmp_path):
    """In a fresh process with no display and a GUI backend asked for (TkAgg would fail to
    open a pyplot figure), loopfit's figures are still written: they never go through
    pyplot, so a notebook's backend stays the user's."""
    script = (
        "from loopfit.report import save_figure\n"
        "from loopfit.report.figures import _subplots\n"
        "fig, ax = _subplots(figsize=(2, 2))\n"
        "ax.plot([0, 1], [1, 0])\n"
        f"save_figure(fig, {str(tmp_path / 'p')!r})\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    env["MPLBACKEND"] = "TkAgg"
    subprocess.run([sys.executable, "-c", script], check=True, env=env, timeout=120)
    assert (tmp_path / "p.png").stat().st_size > 0 and (tmp_path / "p.svg").exists()


def test_save_figure_takes_a_stem_or_a_png_path_and_writes_both(tmp_path):
    import matplotlib.pyplot as plt

    for out in (tmp_path / "a" / "stem", tmp_path / "b.png", tmp_path / "c.v2"):
        fig, ax = plt.subplots()  # a pyplot figure is closed after saving
        ax.plot([0, 1], [1, 0])
        png = save_figure(fig, out)
        assert png.suffix == ".png" and png.exists() and png.with_suffix(".svg").exists()
    assert (tmp_path / "c.v2.png").exists() and (tmp_path / "c.v2.svg").exists()
    assert not plt.get_fignums()  # closed


def test_learning_curves_of_trials_against_episodes_and_interaction_time(tmp_path):
    a = [_write_metrics(tmp_path / f"a{s}", 12, s) for s in range(3)]
    b = [_write_metrics(tmp_path / f"b{s}", 10, 10 + s, evaluate_every=1) for s in range(2)]
    for x in ("episode", "interaction_time_s"):
        png = plot_learning_curves({"NFQ": a, "NFQ2": b}, tmp_path / f"curves_{x}", x=x)
        _written(png)
    # a list of run directories is one curve; a metrics.csv stands for its run
    _written(plot_learning_curves([a[0] / "metrics.csv"], tmp_path / "single.png"))
    with pytest.raises(ValueError, match="interaction_time_s"):
        plot_learning_curves(a, tmp_path / "bad", x="time")
    # an offline run (loopfit.experiment.offline) counts iterations instead of episodes
    offline = tmp_path / "offline"
    offline.mkdir()
    (offline / "metrics.csv").write_text(
        "iteration,nfq_mse,eval_success,eval_failures,eval_ended_in_goal,"
        "eval_mean_cycles_outside_goal,eval_complete,wall_s\n"
        "1,0.1,False,10,0,50.0,True,1.0\n2,0.05,True,0,900,20.0,True,2.0\n"
    )
    _written(plot_learning_curve(offline / "metrics.csv", tmp_path / "offline"))


def test_learning_curve_of_a_real_run_keeps_the_old_signature(tmp_path, pole_run):
    png = plot_learning_curve(pole_run / "metrics.csv", tmp_path / "curve.png", "pole-balance")
    assert png == tmp_path / "curve.png"
    _written(png)
    _written(plot_learning_curves([pole_run], tmp_path / "t", x="interaction_time_s"))


def test_value_map_of_an_nfq_controller(tmp_path, pole):
    controller = NFQ(pole, seed=0).controller()
    png = plot_value_map(pole, controller, tmp_path / "nfq", "theta", "theta_dot", resolution=21)
    _written(png)
    # the cart-pole: a goal box, other variables fixed at the goal's centre, explicit bounds
    cartpole = make_task("cartpole-regulator")
    c = NFQ(cartpole, seed=0).controller()
    png = plot_value_map(
        cartpole,
        c,
        tmp_path / "cp",
        "theta",
        "theta_dot",
        bounds={"theta_dot": (-2, 2)},
        resolution=15,
    )
    _written(png)
    states = np.zeros((3, 4))
    vp = value_and_policy(cartpole, c, states)
    np.testing.assert_allclose(vp.value, c.q_values(states).min(1), rtol=1e-6)
    np.testing.assert_array_equal(vp.inputs, c.act(states))


def test_value_map_of_a_tabular_controller_and_learner(tmp_path, pole):
    learner = QLearning(pole, TabularConfig(buckets=(5, 5), lower=(-1.5, -1.0), upper=(1.5, 1.0)))
    learner.table[...] = np.random.default_rng(0).random(learner.table.shape)
    controller = learner.controller()
    states = np.array([[0.1, 0.0], [-0.8, 0.5]])
    vp = value_and_policy(pole, controller, states)
    np.testing.assert_allclose(vp.value, learner.q_values(states).min(1))
    np.testing.assert_array_equal(vp.action_index, controller.act_index(states))
    for who in (controller, learner):
        _written(plot_value_map(pole, who, tmp_path / type(who).__name__, "theta", "theta_dot"))


def test_value_map_of_nfqca_learner_controller_and_critic(tmp_path):
    task = make_task("pendulum-swingup")
    learner = NFQCA(task, seed=0)
    states = np.array([[0.0, 0.0], [1.0, -0.5]])
    vp = value_and_policy(task, learner, states)  # critic and actor: V(s) = Q(s, pi(s))
    obs = task.observation(states)
    np.testing.assert_allclose(vp.value, learner.q_values(obs, learner.policy(obs)), rtol=1e-6)
    assert vp.action_index is None
    policy = learner.controller()  # the actor alone: no value function
    assert value_and_policy(task, policy, states).value is None
    with_critic = value_and_policy(task, policy, states, critic=learner.critic)
    np.testing.assert_allclose(with_critic.value, vp.value, rtol=1e-6)
    for name, who, critic in (
        ("learner", learner, None),
        ("actor", policy, None),
        ("critic", policy, learner.critic),
    ):
        png = plot_value_map(
            task, who, tmp_path / name, "theta", "theta_dot", resolution=15, critic=critic
        )
        _written(png)


def test_value_map_names_valid_variables_and_asks_for_bounds(tmp_path, pole):
    controller = NFQ(pole, seed=0).controller()
    with pytest.raises(ValueError, match="valid: theta, theta_dot"):
        plot_value_map(pole, controller, tmp_path / "v", "phi", "theta_dot")
    with pytest.raises(ValueError, match="valid: theta, theta_dot"):
        plot_value_map(pole, controller, tmp_path / "v", "theta", "theta_dot", fixed={"x": 1})
    with pytest.raises(ValueError, match="two different"):
        plot_value_map(pole, controller, tmp_path / "v", "theta", "theta")
    cartpole = make_task("cartpole-regulator")
    with pytest.raises(ValueError, match="pass bounds"):
        plot_value_map(cartpole, NFQ(cartpole).controller(), tmp_path / "v", "x", "x_dot")


def test_taxi_policy_map_and_the_generic_table(tmp_path):
    taxi = make_task("gym/Taxi")
    learner = QLearning(taxi)
    learner.table[...] = np.random.default_rng(1).random(learner.table.shape)
    controller = learner.controller()
    _written(plot_policy_map_discrete(taxi, controller, tmp_path / "taxi"))
    _written(
        plot_policy_map_discrete(taxi, controller, tmp_path / "in", passenger=4, destination=3)
    )
    with pytest.raises(ValueError, match="destination"):
        plot_policy_map_discrete(taxi, controller, tmp_path / "bad", destination=4)
    # another toy-text task: the generic states-by-actions table
    lake = task_from_gym("FrozenLake-v1", terminated_is="goal")
    _written(plot_policy_map_discrete(lake, QLearning(lake).controller(), tmp_path / "lake"))
    with pytest.raises(ValueError, match="finite Markov"):
        plot_policy_map_discrete(make_task("pole-balance"), controller, tmp_path / "bad")


def test_transitions_plot_of_stored_data(tmp_path, pole_run):
    task = make_task("cartpole-regulator")
    rng = np.random.default_rng(0)
    from loopfit.control.base import RandomController

    data = run_episodes(
        task, RandomController(task.actions, rng), task.sample_train_starts(rng, 5), 60, rng=rng
    ).transitions
    assert data.failure.any()
    _written(plot_transitions(data, task, tmp_path / "cp", "x", "theta"))
    _written(
        plot_transitions(
            pole_run,
            make_task("pole-balance"),
            tmp_path / "pole",
            "theta",
            "theta_dot",
            title="pole-balance: NFQ",
        )
    )
    with pytest.raises(ValueError, match="valid: x, x_dot, theta, theta_dot"):
        plot_transitions(data, task, tmp_path / "bad", "x", "v")


def test_benchmark_beside_published(tmp_path):
    rows = [
        {
            "label": "cart-pole\nepisodes",
            "ours": [180, 210, 250],
            "published": 197,
            "lower_is_better": True,
        },
        {"label": "pole cycles", "ours": 312.0, "published": None, "lower_is_better": False},
    ]
    _written(plot_benchmark_vs_published(rows, tmp_path / "bench", "NFQ 2005", "episodes"))
    with pytest.raises(ValueError, match="lacks"):
        plot_benchmark_vs_published([{"label": "x"}], tmp_path / "b", "t", "y")


def test_benchmark_returns_and_a_peer_get_lines_and_their_own_legend_entry(tmp_path):
    rows = [
        {
            "label": "loopfit DDPG",
            "ours": [-152.0, -151.0],
            "published": -150.0,
            "lower_is_better": False,
        },
        {
            "label": "SB3 DDPG",
            "ours": -149.0,
            "published": -150.0,
            "lower_is_better": False,
            "source": "Stable-Baselines3 (peer)",
        },
    ]
    png = plot_benchmark_vs_published(rows, tmp_path / "returns", "pendulum", "return")
    _written(png)
    svg = png.with_suffix(".svg").read_text()
    assert "Stable-Baselines3 (peer)" in svg and "per trial" in svg and "published" in svg


def test_trajectory_plots_write_png_and_svg(tmp_path, pole):
    controller = NFQ(pole, seed=0).controller()
    starts = pole.test_start_states(2)
    png = plot_test_trajectories(pole, {"NFQ": controller}, starts, 30, tmp_path / "traj.png")
    assert png == tmp_path / "traj.png"
    _written(png)
    traj = run_episodes(
        pole, controller, starts, 30, record_transitions=False, record_trajectories=True
    ).trajectories
    _written(plot_comparison(pole, {"NFQ": traj}, 0, tmp_path / "cmp"))
