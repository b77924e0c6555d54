"""DDPG: soft updates, critic targets, the replay buffer, exploration, precision training,
storage, learning the pendulum swing-up, and the command line."""

import dataclasses

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from loopfit.cli import app
from loopfit.experiment import LearnConfig
from loopfit.experiment.rundir import RunDirectory
from loopfit.learn.ddpg import (
    DDPG,
    DDPGConfig,
    NoisyPolicy,
    ReplayBuffer,
    fan_in_init_,
    soft_update_,
)
from loopfit.learn.network import MLP, MLPSpec
from loopfit.learn.nfqca import PolicyController
from loopfit.learn.noise import GaussianNoise, NoiseConfig, OrnsteinUhlenbeckNoise
from loopfit.learn.registry import learner_config, make_learner
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate
from loopfit.tasks import make_task

SMALL = dict(actor_hidden=(16, 16), critic_hidden=(16, 16), batch_size=16, warmup_steps=50)


@pytest.fixture(autouse=True)
def _one_thread():
    """One torch thread, as the CLI runs: minibatch steps on small networks gain nothing from
    more and lose much on a busy machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def pendulum():
    return make_task("pendulum-swingup")


def _run_episode(task, learner, episode: int, seed: int = 0):
    """One exploring episode that learns as it goes, then the round's iterate (as learn())."""
    rng = np.random.default_rng([seed, episode])
    starts = task.sample_train_starts(rng, 1)
    controller = learner.exploring_controller(0.0, rng)
    rollout = run_episodes(
        task,
        controller,
        starts,
        task.train_cycles,
        first_episode_id=episode,
        rng=rng,
        on_step=learner.observe,
    )
    learner.iterate(rollout.transitions, 1)
    return rollout


# -- soft target updates ------------------------------------------------------------------------
def test_soft_update_moves_the_target_by_tau_towards_the_source():
    spec = MLPSpec(inputs=2, hidden=(3,), outputs=1)
    source, target = MLP(spec), MLP(spec)
    source.theta.copy_(torch.arange(spec.n_parameters, dtype=torch.float32))
    target.theta.fill_(10.0)
    soft_update_(target, source, 0.1)
    expected = [0.1 * k + 0.9 * 10.0 for k in range(spec.n_parameters)]
    np.testing.assert_allclose(target.theta.numpy(), expected, rtol=1e-6)
    soft_update_(target, source, 1.0)  # tau 1 copies
    np.testing.assert_array_equal(target.theta.numpy(), source.theta.numpy())
    with pytest.raises(ValueError, match="must match"):
        soft_update_(MLP(MLPSpec(inputs=2, hidden=(4,))), source, 0.1)
    other = source.copy()
    other.set_input_scaling(np.ones(2), np.full(2, 2.0), keep_function=False)
    with pytest.raises(ValueError, match="input scaling"):
        soft_update_(other, source, 0.1)


def test_fan_in_initialisation_ranges():
    net = MLP(MLPSpec(inputs=4, hidden=(100, 25), outputs=2, hidden_activation="relu"))
    fan_in_init_(net, torch.Generator().manual_seed(0), final_range=3e-3)
    (W1, b1), (W2, b2), (W3, b3) = net.layers()
    for p in (W1, b1):
        assert p.abs().max() <= 0.5 and p.abs().max() > 0.4  # 1 / sqrt(4)
    for p in (W2, b2):
        assert p.abs().max() <= 0.1 and p.abs().max() > 0.09  # 1 / sqrt(100)
    assert W3.abs().max() <= 3e-3 and b3.abs().max() <= 3e-3


# -- critic targets -----------------------------------------------------------------------------
def test_critic_targets_failure_goal_terminal_and_truncation_from_the_target_networks(pendulum):
    """Hand-made target networks (linear hidden units, identity input scaling):

    target critic Q'(o, a) = a;  target actor mu'(o) = tanh(0.5) -> u = 2 tanh(0.5) in [-2, 2].
    The online networks are set differently, so the targets must come from the targets.
    """
    task = dataclasses.replace(pendulum, failure_cost=5.0)
    config = DDPGConfig(
        actor_hidden=(1,), critic_hidden=(1,), hidden_activation="linear", gamma=0.9
    )
    learner = DDPG(task, config, seed=0)
    # flat layout per layer: W (out, in), then b; critic inputs (cos, sin, theta_dot, u)
    learner.target_critic.theta.copy_(torch.tensor([0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]))
    learner.target_actor.theta.copy_(torch.tensor([0.0, 0.0, 0.0, 0.0, 0.0, 0.5]))
    learner.critic.theta.fill_(3.0)
    learner.actor.theta.fill_(-1.0)
    buffer = ReplayBuffer(10, 3, 1)
    cost = np.array([0.7, 0.2, 0.4, 0.9])
    buffer.add(
        observation=np.random.default_rng(0).normal(size=(4, 3)),
        action=np.array([[1.0], [-0.5], [0.3], [-1.0]]),
        cost=cost,
        next_observation=np.random.default_rng(1).normal(size=(4, 3)),
        failure=np.array([True, False, False, False]),  # failure, goal-terminal, step, truncated
        terminal=np.array([True, True, False, False]),
    )
    targets = learner.critic_targets(buffer.rows(np.arange(4)))
    bootstrap = 0.9 * 2 * np.tanh(0.5)
    np.testing.assert_allclose(targets, [5.0, 0.2, 0.4 + bootstrap, 0.9 + bootstrap], rtol=1e-6)
    assert learner.task.gamma == 0.9 and pendulum.gamma == 0.99  # config.gamma overrides


# -- the replay buffer --------------------------------------------------------------------------
def _add(buffer: ReplayBuffer, costs) -> None:
    c = np.asarray(costs, dtype=float)
    obs = np.repeat(c[:, None], 2, 1)
    buffer.add(obs, c[:, None], c, obs + 0.5, c > 100, c > 100)


def test_the_buffer_wraps_around_overwriting_the_oldest_rows():
    buffer = ReplayBuffer(5, 2, 1)
    _add(buffer, [1, 2, 3])
    assert len(buffer) == 3 and buffer.added == 3
    _add(buffer, [4, 5, 6, 7])
    assert len(buffer) == 5 and buffer.added == 7
    np.testing.assert_array_equal(buffer.cost, [6, 7, 3, 4, 5])  # rows 3, 4, 0, 1 written
    np.testing.assert_array_equal(buffer.observation[:, 0], [6, 7, 3, 4, 5])
    np.testing.assert_array_equal(buffer.next_observation[:, 1], np.array([6, 7, 3, 4, 5]) + 0.5)
    np.testing.assert_array_equal(buffer.action[:, 0], [6, 7, 3, 4, 5])
    _add(buffer, [10, 11, 12, 13, 14, 15, 16])  # more than the capacity: the newest 5 stay
    assert sorted(buffer.cost) == [12, 13, 14, 15, 16] and buffer.added == 14
    batch = buffer.sample(np.random.default_rng(0), 1000)
    assert set(batch.cost) == {12, 13, 14, 15, 16} and len(batch) == 1000
    np.testing.assert_array_equal(batch.observation[:, 0], batch.cost)  # rows stay together
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(3, 2, 1).sample(np.random.default_rng(0), 1)


# -- exploration ---------------------------------------------------------------------------------
def test_noisy_policy_scales_noise_by_the_half_range_clips_and_resets_per_episode(pendulum):
    learner = DDPG(pendulum, DDPGConfig(**SMALL), seed=0)
    controller = learner.exploring_controller(0.0, np.random.default_rng(0))
    assert isinstance(controller, NoisyPolicy)
    assert isinstance(controller.noise, OrnsteinUhlenbeckNoise)
    assert controller.noise.dt == pendulum.plant.dt_s  # the task's control cycle
    assert controller.policy.actor is learner.actor  # the live actor, not a snapshot
    rollout = run_episodes(pendulum, controller, pendulum.test_start_states(3), 50)
    u = rollout.transitions.action
    assert np.all(np.abs(u) <= 2.0) and u.std() > 0.05
    controller.reset(2)  # a new batch of episodes restarts the process at its mean
    np.testing.assert_array_equal(controller.noise.state, np.zeros((2, 1)))
    # Gaussian noise of std 1 (the half-range) on a constant policy: clipped at the bounds
    policy = PolicyController(learner.actor.copy(), learner.low, learner.high)
    wide = NoisyPolicy(policy, GaussianNoise(1, np.random.default_rng(1), sigma=1.0))
    wide.reset(4000)
    obs = np.tile([[1.0, 0.0, 0.0]], (4000, 1))
    inputs = wide.act(obs) - policy.act(obs)
    assert np.mean(np.abs(inputs) > 1.9) > 0.15 and np.all(np.abs(wide.act(obs)) <= 2.0)
    assert np.std(np.clip(inputs, -1.5, 1.5)) > 0.8  # noise of 2 * 1.0 N m before clipping


def test_exploration_needs_a_generator_and_ignores_epsilon_with_a_warning(pendulum):
    learner = DDPG(pendulum, DDPGConfig(**SMALL), seed=0)
    with pytest.raises(ValueError, match="Generator"):
        learner.exploring_controller(0.0, None)
    with pytest.warns(UserWarning, match="ignores the exploration strength"):
        learner.exploring_controller(0.1, np.random.default_rng(0))
    gaussian = DDPG(pendulum, DDPGConfig(noise=NoiseConfig(kind="gaussian"), **SMALL))
    noisy = gaussian.exploring_controller(0.0, np.random.default_rng(0))
    assert isinstance(noisy.noise, GaussianNoise)


# -- learning steps and precision training --------------------------------------------------------
def test_warm_up_then_one_update_per_stored_transition(pendulum):
    learner = DDPG(pendulum, DDPGConfig(**SMALL), seed=0)
    initial = learner.controller()
    obs = pendulum.test_start_states(5)
    _run_episode(pendulum, learner, 0)
    assert len(learner.buffer) == 200 and learner.learning
    assert learner.updates == 200 - 50 + 1  # from the 50th stored transition on
    assert learner.episodes_seen == 1 and np.isfinite(learner.last_critic_loss)
    # the input scaling was set from the warm-up data, the targets follow the networks
    assert not torch.equal(learner.actor.input_std, torch.ones(3))
    assert torch.equal(learner.target_actor.input_std, learner.actor.input_std)
    assert not torch.equal(learner.target_critic.theta, learner.critic.theta)
    # the greedy controller is a snapshot: learning on does not change it
    o = pendulum.observation(obs)
    snapshot = learner.controller()
    before = snapshot.act(o)
    _run_episode(pendulum, learner, 1)
    assert learner.updates == 351
    np.testing.assert_array_equal(snapshot.act(o), before)
    assert not np.array_equal(learner.controller().act(o), before)
    assert not np.array_equal(initial.act(o), before)


def test_precision_training_after_a_number_of_episodes(pendulum):
    config = DDPGConfig(precision_after_episodes=2, precision_steps=7, **SMALL)
    learner = DDPG(pendulum, config, seed=0)
    _run_episode(pendulum, learner, 0)
    assert not learner.precision
    _run_episode(pendulum, learner, 1)
    assert learner.precision and len(learner.buffer) == 400
    assert learner.updates == 351 + 7  # the round's iterate already ran its precision steps
    greedy = learner.exploring_controller(0.0, np.random.default_rng(0))
    assert isinstance(greedy, PolicyController)  # exploration stops
    _run_episode(pendulum, learner, 2)  # neither stored nor learned from while acting
    assert len(learner.buffer) == 400 and learner.updates == 358 + 7
    learner.iterate(None, 3)  # precision_steps per iteration
    assert learner.updates == 365 + 21 and learner.iterations == 6


def test_precision_training_at_an_evaluation_level_or_by_hand(pendulum):
    high = DDPG(pendulum, DDPGConfig(precision_cost=1e9, **SMALL), seed=0)
    _run_episode(pendulum, high, 0)  # any policy's mean test cost lies below 1e9
    assert high.precision
    low = DDPG(pendulum, DDPGConfig(precision_cost=-1.0, **SMALL), seed=0)
    _run_episode(pendulum, low, 0)
    assert not low.precision
    low.enter_precision_training()
    assert low.precision and isinstance(low.exploring_controller(0.0, None), PolicyController)


# -- storage ----------------------------------------------------------------------------------
def test_networks_round_trip_through_a_run_directory(tmp_path, pendulum):
    options = dict(actor_hidden=[16, 16], critic_hidden=[16, 16], batch_size=16, warmup_steps=50)
    config = LearnConfig(task="pendulum-swingup", learner="ddpg", seed=3, settings=options)
    learner = make_learner("ddpg", pendulum, config.learner_settings(), seed=3)
    _run_episode(pendulum, learner, 0, seed=3)
    run = RunDirectory(tmp_path)
    config.save(run.config)
    run.save_networks(learner, "latest")
    assert run.network.exists() and (tmp_path / "network-target_critic.safetensors").exists()
    obs = pendulum.observation(pendulum.test_start_states(50))
    loaded = run.load_controller()  # no best networks yet: falls back to the latest
    np.testing.assert_array_equal(loaded.act(obs), learner.controller().act(obs))
    resumed = DDPG(pendulum, config.learner_settings(), seed=99)
    resumed.load_networks(run.load_networks(resumed, "latest"))
    for name, net in learner.networks().items():
        assert torch.equal(resumed.networks()[name].theta, net.theta), name
        assert torch.equal(resumed.networks()[name].input_std, net.input_std), name
    _run_episode(pendulum, resumed, 1)  # warms up again and learns on from the stored networks
    assert resumed.updates > 0
    with pytest.raises(ValueError, match="'critic'"):
        resumed.load_networks({"actor": learner.actor})
    with pytest.raises(ValueError, match="does not match"):
        resumed.load_networks({"actor": learner.critic, "critic": learner.critic})


# -- settings -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(actor_hidden=()), "actor_hidden"),
        (dict(hidden_activation="swish"), "hidden_activation"),
        (dict(actor_lr=0.0), "actor_lr"),
        (dict(critic_weight_decay=-1e-3), "critic_weight_decay"),
        (dict(tau=0.0), "tau"),
        (dict(gamma=1.5), "gamma"),
        (dict(batch_size=0), "batch_size"),
        (dict(buffer_size=10), "buffer_size"),
        (dict(updates_per_step=-1), "updates_per_step"),
        (dict(precision_after_episodes=-1), "precision_after_episodes"),
        (dict(precision_cost=float("nan")), "precision_cost"),
        (dict(noise="ou"), "NoiseConfig"),
    ],
)
def test_bad_settings_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        DDPGConfig(**changes)


def test_settings_from_nested_options():
    config = learner_config("ddpg", {"noise": {"kind": "gaussian", "sigma": 0.1}, "tau": 0.01})
    assert config.noise == NoiseConfig(kind="gaussian", sigma=0.1) and config.tau == 0.01
    assert DDPGConfig().actor_hidden == (400, 300) and DDPGConfig().critic_weight_decay == 1e-3


# -- learning ------------------------------------------------------------------------------------
def test_ddpg_learns_to_swing_up_the_pendulum(pendulum):
    """15 episodes (3000 cycles, 2600 updates), seed 0: the mean cost over 20 test starts falls
    below 60 % of the untrained actor's (~1170). Seeds 0-3 reach 200, 150, 650, 530."""
    config = DDPGConfig(
        actor_hidden=(64, 64),
        critic_hidden=(64, 64),
        actor_lr=1e-3,
        critic_lr=2e-3,
        critic_weight_decay=0.0,
        tau=0.01,
        batch_size=256,
        warmup_steps=400,
    )
    learner = DDPG(pendulum, config, seed=0)
    starts = pendulum.test_start_states(20)
    untrained = evaluate(pendulum, learner.controller(), starts).mean_cost
    for episode in range(15):
        _run_episode(pendulum, learner, episode)
    trained = evaluate(pendulum, learner.controller(), starts).mean_cost
    assert untrained > 1000 and trained < 0.6 * untrained, (untrained, trained)


# -- the command line -----------------------------------------------------------------------------
def test_learn_ddpg_from_the_command_line(tmp_path):
    out = tmp_path / "run"
    args = ["learn", "pendulum-swingup", "--learner", "ddpg", "--episodes", "2", "--no-plots"]
    args += ["--set", "batch_size=16", "--set", "warmup_steps=100", "--out", str(out)]
    args += ["--set", "actor_hidden=[32, 32]", "--set", "critic_hidden=[32, 32]"]
    args += ["--set", "noise.kind=gaussian"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    config = LearnConfig.load(out / "config.yaml")
    settings = config.learner_settings()
    assert config.learner == "ddpg" and settings.batch_size == 16
    assert settings.noise.kind == "gaussian"
    controller = RunDirectory(out).load_controller("latest")
    assert isinstance(controller, PolicyController)
    assert (out / "network-critic.safetensors").exists()
