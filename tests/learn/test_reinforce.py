"""REINFORCE: costs-to-go, loss and gradient by hand, skipping, learning, storage, the CLI."""

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from loopfit.cli import app
from loopfit.data.transitions import Transitions
from loopfit.experiment import LearnConfig
from loopfit.experiment.rundir import RunDirectory
from loopfit.learn.registry import make_learner
from loopfit.learn.reinforce import (
    REINFORCE,
    REINFORCEConfig,
    SoftmaxPolicy,
    costs_to_go,
    successful_episodes,
)
from loopfit.loop import run_episodes
from loopfit.tasks import make_task


def _episode(episode, costs, end="failure", seed=0):
    """A hand-made episode of cart-pole states; ``end``: failure, goal or truncated."""
    rng = np.random.default_rng(seed)
    n = len(costs)
    last = np.arange(n) == n - 1
    return Transitions(
        state=rng.normal(scale=0.1, size=(n, 4)),
        action=np.zeros((n, 1)),
        action_index=rng.integers(0, 2, n),
        next_state=rng.normal(scale=0.1, size=(n, 4)),
        cost=np.asarray(costs, dtype=float),
        failure=last & (end == "failure"),
        goal=last & (end == "goal"),
        terminal=last & (end in ("failure", "goal")),
        truncated=last & (end == "truncated"),
        episode=np.full(n, episode, np.int64),
        time=np.arange(n, dtype=np.int64),
    )


def _learner(**settings):
    return REINFORCE(make_task("cartpole-balance"), REINFORCEConfig(**settings), seed=3)


def test_costs_to_go_by_hand_with_failure_and_goal_ends_in_any_row_order():
    data = Transitions.concat(
        [_episode(0, [0.1, 0.2, 0.0, 0.7], "failure"), _episode(1, [0.5, 0.3], "goal")]
    )
    shuffled = data.select(np.array([4, 2, 0, 5, 3, 1]))
    G = costs_to_go(shuffled, gamma=0.9, failure_cost=1.0)
    # episode 0: the failure costs C- = 1 (not its 0.7); G_t = c_t + 0.9 G_{t+1}
    by_hand = {0: [1.009, 1.01, 0.9, 1.0], 1: [0.5 + 0.9 * 0.3, 0.3]}
    for row in range(6):
        e, t = shuffled.episode[row], shuffled.time[row]
        assert G[row] == pytest.approx(by_hand[e][t])


def _log_softmax(logits):
    z = logits - logits.max(axis=1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=1, keepdims=True))


def test_loss_and_output_bias_gradient_equal_the_hand_computed_ones():
    learner = _learner(normalise_returns=False)
    ep = _episode(0, [0.0, 0.0, 0.0], "failure")
    G = np.array([0.95**2, 0.95, 1.0])  # avoidance: only the failure costs, C- = 1
    np.testing.assert_allclose(learner.weights(ep), G)
    log_pi = _log_softmax(learner.net.predict(ep.state).astype(np.float64))
    a = ep.action_index
    loss = learner.loss(ep)
    assert float(loss.detach()) == pytest.approx(np.sum(G * log_pi[np.arange(3), a]), rel=1e-5)
    loss.backward()
    # d log softmax(l)_a / d l = e_a - p; the output biases are the last K parameters
    p = np.exp(log_pi)
    expected = (G[:, None] * (np.eye(2)[a] - p)).sum(axis=0)
    np.testing.assert_allclose(learner.theta.grad[-2:].numpy(), expected, rtol=1e-4, atol=1e-6)


def test_normalised_returns_and_an_sgd_step_that_lowers_the_failing_action():
    ep = _episode(0, [0.0, 0.0, 0.0, 0.0], "failure")
    learner = _learner(normalise_returns=True, optimiser="sgd", learning_rate=0.1)
    G = 0.95 ** np.array([3.0, 2.0, 1.0, 0.0])
    np.testing.assert_allclose(learner.weights(ep), (G - G.mean()) / G.std())
    last = ep.state[-1:]
    before = SoftmaxPolicy(learner.net, learner.task.actions).probabilities(last)
    theta = learner.theta.detach().clone()
    learner.loss(ep).backward()
    grad = learner.theta.grad.clone()
    learner.theta.grad = None
    learner.iterate(ep, 1)
    np.testing.assert_allclose(learner.net.theta, theta - 0.1 * grad, rtol=1e-5, atol=1e-7)
    after = SoftmaxPolicy(learner.net, learner.task.actions).probabilities(last)
    assert after[0, ep.action_index[-1]] < before[0, ep.action_index[-1]]


def test_successful_episodes_are_not_trained_on():
    success = _episode(7, [0.01] * 5, "truncated", seed=1)
    failing = _episode(8, [0.01] * 3, "failure", seed=2)
    both = Transitions.concat([success, failing])
    assert successful_episodes(both).tolist() == [7]
    learner = _learner(normalise_returns=False)
    theta = learner.net.theta.clone()
    assert learner.iterate(success, 1) == 0.0
    torch.testing.assert_close(learner.net.theta, theta)  # nothing to train on
    assert float(learner.loss(both.select(learner.trained_rows(both))).detach()) == pytest.approx(
        float(learner.loss(failing).detach())
    )
    keen = _learner(normalise_returns=False, skip_successful=False)
    assert keen.iterate(success, 1) != 0.0 and not torch.equal(keen.net.theta, theta)


def _online_run(learner, task, episodes, seed):
    """The online protocol of loopfit.experiment.learn (one episode per round), without I/O."""
    data = None
    for e in range(episodes):
        rng = np.random.default_rng([seed, e])
        start = task.sample_train_starts(rng, 1)
        controller = learner.exploring_controller(0.0, rng)
        rollout = run_episodes(
            task,
            controller,
            start,
            task.train_cycles,
            first_episode_id=e,
            rng=rng,
            on_step=learner.observe,
        )
        data = rollout.transitions if data is None else data.append(rollout.transitions)
        learner.iterate(data, 1)


def _mean_length(task, controller, cycles=200):
    starts = task.test_start_states(50)
    return run_episodes(
        task, controller, starts, cycles, record_transitions=False
    ).stats.length.mean()


def test_reinforce_learns_to_balance_the_cart_pole():
    torch.set_num_threads(1)
    task = make_task("cartpole-balance")
    learner = REINFORCE(task, seed=1)  # seed 001's 4-10-2-2 ReLU net, Adam 0.01, normalised
    untrained = _mean_length(task, learner.controller())
    _online_run(learner, task, 120, seed=1)
    trained = _mean_length(task, learner.controller())
    # measured: 14.3 cycles untrained, 196.1 after 120 episodes (REINFORCE varies with the
    # seed: seeds 0 and 3 need more episodes)
    assert untrained < 20 and trained > 150


def test_stored_policy_acts_like_the_learner(tmp_path):
    task = make_task("cartpole-balance")
    learner = make_learner("reinforce", task, {"hidden": [8, 4]}, seed=5)
    learner.iterate(_episode(0, [0.0] * 6, "failure"), 3)
    run = RunDirectory(tmp_path)
    LearnConfig(task="cartpole-balance", learner="reinforce", settings={"hidden": [8, 4]}).save(
        run.config
    )
    run.save_networks(learner, "latest")
    assert (tmp_path / "network.safetensors").exists()
    loaded = run.load_controller()
    obs = np.random.default_rng(0).normal(scale=0.5, size=(200, 4))
    np.testing.assert_array_equal(loaded.act_index(obs), learner.controller().act_index(obs))
    resumed = make_learner("reinforce", task, {"hidden": [8, 4]}, seed=99)
    resumed.load_networks(run.load_networks(resumed, "latest"))
    np.testing.assert_array_equal(resumed.controller().act_index(obs), loaded.act_index(obs))


def test_exploring_policy_samples_by_the_softmax_probabilities():
    learner = _learner()
    obs = np.zeros((20000, 4))
    p = learner.controller().probabilities(obs[:1])[0]
    index = learner.exploring_controller(0.0, np.random.default_rng(0)).act_index(obs)
    assert np.mean(index == 1) == pytest.approx(p[1], abs=0.015)
    assert np.all(learner.controller().act_index(obs) == p.argmax())


def test_cli_learns_with_reinforce(tmp_path):
    torch.set_num_threads(1)
    out = tmp_path / "run"
    args = ["learn", "cartpole-balance", "--learner", "reinforce", "--episodes", "3"]
    args += ["--iterations", "1", "--set", "normalise_returns=false", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.learner == "reinforce" and config.learner_settings().normalise_returns is False
    assert len((out / "metrics.csv").read_text().splitlines()) == 4
    assert (out / "report.html").exists()
    assert (out / "plots" / "learning_curve_episode.png").exists()
    assert isinstance(RunDirectory(out).load_controller("latest"), SoftmaxPolicy)
