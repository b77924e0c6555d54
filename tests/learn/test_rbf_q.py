"""Q-learning on RBF features: the feature map, TD steps by hand, learning, storage, the CLI."""

from dataclasses import fields

import numpy as np
import pytest
from sklearn.kernel_approximation import RBFSampler
from sklearn.pipeline import FeatureUnion, make_pipeline
from sklearn.preprocessing import StandardScaler
from typer.testing import CliRunner

from loopfit.cli import app
from loopfit.control import RandomController
from loopfit.data.transitions import Transitions
from loopfit.experiment import LearnConfig
from loopfit.experiment.rundir import RunDirectory
from loopfit.learn.models import ArrayModel
from loopfit.learn.rbf_q import RBFFeatures, RBFQConfig, RBFQController, RBFQLearning
from loopfit.learn.registry import make_learner
from loopfit.learn.schedules import ConstantSchedule, LogSchedule
from loopfit.loop import Step, run_episodes
from loopfit.tasks import make_task

NO_DATA = Transitions.empty(4, 1)  # RBF-Q learns in observe(); iterate() only ends a round


def test_features_are_scikit_learns_rbf_samplers_on_standardised_observations():
    rng = np.random.default_rng(0)
    X = rng.normal([0.0, 1.0, -2.0, 0.5], [0.3, 1.0, 0.1, 2.0], size=(500, 4))
    new = rng.normal(size=(7, 4))
    features = RBFFeatures.fit(X, (1.0,), 50, True, np.random.default_rng(3))
    state = int(np.random.default_rng(3).integers(2**31 - 1))
    sklearn_map = make_pipeline(
        StandardScaler(), RBFSampler(gamma=1.0, n_components=50, random_state=state)
    ).fit(X)
    np.testing.assert_allclose(features(new), sklearn_map.transform(new), rtol=1e-12)
    # two samplers side by side, scaled by 1 / sqrt(2) so that |phi|^2 stays near 1
    features = RBFFeatures.fit(X, (5.0, 0.5), 50, True, np.random.default_rng(4))
    draw = np.random.default_rng(4)
    states = [int(draw.integers(2**31 - 1)) for _ in range(2)]
    union = FeatureUnion(
        [
            (f"rbf{g}", RBFSampler(gamma=g, n_components=50, random_state=s))
            for g, s in zip((5.0, 0.5), states, strict=True)
        ]
    )
    sklearn_map = make_pipeline(StandardScaler(), union).fit(X)
    np.testing.assert_allclose(features(new), sklearn_map.transform(new) / np.sqrt(2), rtol=1e-12)
    assert features.size == 100
    assert np.mean(np.sum(features(X) ** 2, axis=1)) == pytest.approx(1.0, abs=0.1)


def _learner(**settings):
    config = RBFQConfig(n_components=20, fit_episodes=10, learning_rate=0.05, **settings)
    learner = RBFQLearning(make_task("cartpole-balance"), config, seed=2)
    learner.weights[:] = np.random.default_rng(1).normal(scale=0.3, size=learner.weights.shape)
    return learner


def _step(action, cost, failure=False, terminal=False, truncated=False, seed=0):
    """A hand-made one-row Step (cart-pole observations)."""
    rng = np.random.default_rng(seed)
    return Step(
        episode=np.array([0]),
        time=5,
        observation=rng.normal(scale=0.1, size=(1, 4)),
        action=np.array([[10.0 if action else -10.0]]),
        action_index=np.array([action]),
        cost=np.array([cost]),
        next_observation=rng.normal(scale=0.1, size=(1, 4)),
        failure=np.array([failure]),
        terminal=np.array([terminal]),
        truncated=np.array([truncated]),
    )


@pytest.mark.parametrize(
    "case", ["failure", "goal-terminal", "truncated", "running"], ids=lambda c: c
)
def test_td_step_equals_the_hand_computed_weight_change(case):
    learner = _learner()
    gamma, phi = learner.task.gamma, learner.features
    flags = {
        "failure": dict(failure=True, terminal=True),
        "goal-terminal": dict(terminal=True),
        "truncated": dict(truncated=True),
        "running": {},
    }[case]
    step = _step(1, 0.02, seed=4, **flags)
    w = learner.weights.copy()
    f, f_next = phi(step.observation)[0], phi(step.next_observation)[0]
    target = {
        "failure": 1.0,  # C-, whatever the cycle's cost
        "goal-terminal": 0.02,  # c, no future cost
        "truncated": 0.02 + gamma * min(w[0] @ f_next, w[1] @ f_next),  # bootstrap
        "running": 0.02 + gamma * min(w[0] @ f_next, w[1] @ f_next),
    }[case]
    delta = target - w[1] @ f
    learner.observe(step)
    np.testing.assert_allclose(learner.weights[1], w[1] + 0.05 * delta * f, rtol=1e-12)
    np.testing.assert_array_equal(learner.weights[0], w[0])  # the other action's Q is left
    assert learner.iterate(NO_DATA, 1) == pytest.approx(delta**2)  # the round's mean TD error^2


def test_batched_rows_step_together_from_the_weights_before_the_cycle():
    learner = _learner()
    a, b = _step(0, 0.0, seed=1), _step(0, 0.01, failure=True, terminal=True, seed=2)
    rows = {
        f.name: np.concatenate([getattr(a, f.name), getattr(b, f.name)])
        for f in fields(Step)
        if f.name != "time"
    }
    both = Step(**{**rows, "time": a.time, "episode": np.array([0, 1])})
    w = learner.weights.copy()
    phi = learner.features
    changes = []
    for s in (a, b):
        single = _learner()
        single.observe(s)
        changes.append(single.weights - w)
    learner.observe(both)
    np.testing.assert_allclose(learner.weights, w + changes[0] + changes[1], rtol=1e-12)
    assert phi.size == 20 and learner.iterate(NO_DATA, 1) > 0
    assert learner.episodes == 2


def test_schedules_and_the_exploring_controller_on_the_live_weights():
    learner = RBFQLearning(
        make_task("cartpole-balance"),
        RBFQConfig(n_components=10, fit_episodes=5, epsilon={"kind": "log", "decay": 2.0}),
    )
    assert learner.config.epsilon == LogSchedule(decay=2.0)
    assert learner.config.learning_rate == ConstantSchedule(0.1)
    explorer = learner.exploring_controller(0.0, np.random.default_rng(0))
    assert explorer.epsilon == 1.0  # episode 0 of the log schedule
    greedy = RBFQLearning(
        make_task("cartpole-balance"), RBFQConfig(n_components=10, fit_episodes=5, epsilon=0.0)
    )
    live = greedy.exploring_controller(0.3, np.random.default_rng(0))  # exploration unused
    snapshot = greedy.controller()
    obs = np.zeros((3, 4))
    greedy.weights[1] -= greedy.features(obs)[0]  # Q(0, a_1) < 0 = Q(0, a_0): live sees it
    assert live.act_index(obs).tolist() == [1, 1, 1]
    assert snapshot.act_index(obs).tolist() == [0, 0, 0]


def _online_run(learner, task, episodes, seed):
    """The online protocol of loopfit.experiment.learn (one episode per round), without I/O."""
    for e in range(episodes):
        rng = np.random.default_rng([seed, e])
        start = task.sample_train_starts(rng, 1)
        controller = learner.exploring_controller(0.0, rng)
        run_episodes(
            task,
            controller,
            start,
            task.train_cycles,
            first_episode_id=e,
            rng=rng,
            on_step=learner.observe,
            record_transitions=False,
        )
        learner.iterate(NO_DATA, 1)


def _mean_length(task, controller, cycles=200):
    starts = task.test_start_states(50)
    return run_episodes(
        task, controller, starts, cycles, record_transitions=False
    ).stats.length.mean()


def test_rbf_q_learning_balances_the_cart_pole():
    task = make_task("cartpole-balance")
    # seed 004's settings: 100 components on raw observations, kernel gamma 1, alpha 0.1, eps 0.1
    learner = RBFQLearning(task, seed=0)
    untrained = _mean_length(task, learner.controller())
    random = _mean_length(task, RandomController(task.actions, np.random.default_rng(0)))
    _online_run(learner, task, 150, seed=0)
    trained = _mean_length(task, learner.controller())
    # measured: 8.8 cycles untrained (all-zero Q: always action 0), ~22 random, 193.1 trained
    assert untrained < 10 and random < 30 and trained > 150


def test_stored_model_rebuilds_the_greedy_controller(tmp_path):
    task = make_task("cartpole-balance")
    options = {"n_components": 30, "kernel_gammas": [2.0, 0.5], "fit_episodes": 10}
    learner = make_learner("rbfq", task, options, seed=7)
    learner.weights[:] = np.random.default_rng(2).normal(size=learner.weights.shape)
    learner.episodes = 12
    run = RunDirectory(tmp_path)
    LearnConfig(task="cartpole-balance", learner="rbfq", settings=options).save(run.config)
    run.save_networks(learner, "latest")
    loaded = run.load_controller()
    assert isinstance(loaded, RBFQController)
    obs = np.random.default_rng(0).normal(scale=0.5, size=(300, 4))
    np.testing.assert_array_equal(loaded.act_index(obs), learner.controller().act_index(obs))
    np.testing.assert_allclose(loaded.q_values(obs), learner.controller().q_values(obs))
    resumed = make_learner("rbfq", task, options, seed=8)  # other random features until loaded
    resumed.load_networks(run.load_networks(resumed, "latest"))
    assert resumed.episodes == 12
    np.testing.assert_allclose(resumed.controller().q_values(obs), loaded.q_values(obs))
    with pytest.raises(ValueError, match="rbf-q"):
        RBFQLearning.controller_from_networks(task, {"q": ArrayModel("q-table", {})})


def test_box_fitting_and_invalid_settings():
    learner = RBFQLearning(
        make_task("cartpole-balance"),
        RBFQConfig(
            n_components=10,
            scale_inputs=True,
            fit_low=(-2.4, -3, -0.2, -3),
            fit_high=(2.4, 3, 0.2, 3),
        ),
    )
    np.testing.assert_allclose(learner.features.mean, 0.0, atol=0.1)
    assert learner.features.scale[0] == pytest.approx(4.8 / np.sqrt(12), rel=0.05)
    with pytest.raises(ValueError, match="fit_low and fit_high"):
        RBFQConfig(fit_low=(0.0,), fit_high=())
    with pytest.raises(ValueError, match="kernel_gammas"):
        RBFQConfig(kernel_gammas=(0.0,))


def test_cli_learns_with_rbfq(tmp_path):
    out = tmp_path / "run"
    args = ["learn", "cartpole-balance", "--learner", "rbfq", "--episodes", "3", "--no-plots"]
    args += ["--set", "epsilon.kind=exponential", "--set", "epsilon.start=0.2"]
    args += ["--set", "epsilon.time_constant=100", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    config = LearnConfig.load(out / "config.yaml")
    assert config.learner_settings().epsilon.time_constant == 100
    assert RunDirectory(out).load_controller("latest").act_index(np.zeros((1, 4))).shape == (1,)
