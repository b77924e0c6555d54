"""NFQCA: critic targets, the actor's fit through the critic, bounds, storage, learning."""

import copy
import dataclasses

import numpy as np
import pytest
import torch

from loopfit.control.base import ConstantController, Controller
from loopfit.data import Transitions
from loopfit.learn.fitting import RpropConfig, RpropFitter
from loopfit.learn.network import MLP
from loopfit.learn.nfqca import (
    NFQCA,
    GaussianExploration,
    NFQCAConfig,
    PolicyController,
    differentiable_forward,
    fit_actors,
)
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate
from loopfit.plants.linear import LinearParams, LinearPlant
from loopfit.tasks import make_task
from loopfit.tasks.base import Task
from loopfit.tasks.costs import Tanh2Cost
from loopfit.tasks.regions import Box
from transition_kinds import four_kinds

U_MAX = 1.0
GAMMA = 0.9


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)


def integrator_task(**changes) -> Task:
    """x_dot = u, u in [-1, 1], dt 0.05 s: bring x from [-1, 1] to 0 +- 0.1 and hold it (NoTG).

    Seed 000's tanh^2 cost (mu 0.3, C 0.01) on x; leaving abs(x) <= 1.5 is a failure.
    """
    plant = LinearPlant(LinearParams(((0.0,),), ((1.0,),)), dt_s=0.05)
    starts = Box((-1.0,), (1.0,))
    task = Task(
        name="integrator-1d",
        description="1-D integrator to the origin",
        plant=plant,
        actions=np.array([[-U_MAX], [0.0], [U_MAX]]),
        train_starts=starts,
        test_starts=starts,
        working=Box((-1.5,), (1.5,)),
        goal=Box((-0.1,), (0.1,)),
        train_cycles=30,
        test_cycles=60,
        cost=Tanh2Cost(index=0, mu=0.3, scale=0.01),
        gamma=GAMMA,
        n_test_starts=100,
        input_bounds=Box((-U_MAX,), (U_MAX,)),
    )
    return dataclasses.replace(task, **changes)


class UniformInputs(Controller):
    """Uniformly random inputs in [low, high] every cycle."""

    def __init__(self, low: float, high: float, rng: np.random.Generator) -> None:
        self.low, self.high, self.rng = low, high, rng

    def act(self, observations: np.ndarray) -> np.ndarray:
        return self.rng.uniform(self.low, self.high, size=(len(observations), 1))


# -- critic targets -------------------------------------------------------------------------
def _tiny_learner(task: Task) -> NFQCA:
    """Linear hidden units, one per layer, so that Q and pi can be written down by hand.

    critic: Q(o, a) = sigmoid(0.5 a - 1)   (input scaling: identity)
    actor:  pi(o) = tanh(0.5 o)            (bounds [-1, 1]: u = y)
    """
    config = NFQCAConfig(critic_hidden=(1,), actor_hidden=(1,), hidden_activation="linear")
    learner = NFQCA(task, config, seed=0)
    # flat layout per layer: W (out, in), then b
    learner.critic.theta.copy_(torch.tensor([0.0, 1.0, 0.0, 0.5, -1.0]))
    learner.actor.theta.copy_(torch.tensor([1.0, 0.0, 0.5, 0.0]))
    return learner


def _q_by_hand(a: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-(0.5 * a - 1.0)))


def _four_transitions() -> Transitions:
    """Rows: failure, goal-terminal (TG), ordinary NoTG step, time-limit truncation."""
    s = np.array([[0.5], [0.05], [-0.4], [0.8]])
    next_s = np.array([[1.6], [0.02], [-0.3], [0.7]])
    action = np.array([[1.0], [-0.5], [0.3], [-1.0]])
    cost = np.array([0.01, 0.002, 0.008, 0.009])
    return four_kinds(s, next_s, action, np.full(4, -1), cost)


def test_the_hand_made_networks_are_what_the_targets_assume():
    learner = _tiny_learner(integrator_task())
    o = np.array([[-2.0], [0.3], [1.0]])
    np.testing.assert_allclose(learner.policy(o)[:, 0], np.tanh(0.5 * o[:, 0]), atol=1e-6)
    a = np.array([[-1.0], [0.2], [0.9]])
    np.testing.assert_allclose(learner.q_values(o, a), _q_by_hand(a[:, 0]), atol=1e-6)


def test_critic_targets_failure_goal_terminal_notg_and_truncation():
    task = integrator_task(terminate_at_goal=True, failure_cost=0.9)
    learner = _tiny_learner(task)
    targets = learner.critic_targets(_four_transitions())
    bootstrap = [
        0.008 + GAMMA * _q_by_hand(np.tanh(0.5 * -0.3)),  # Q(s', pi(s')), s' = -0.3
        0.009 + GAMMA * _q_by_hand(np.tanh(0.5 * 0.7)),  # truncation bootstraps too
    ]
    np.testing.assert_allclose(targets, [0.9, 0.002, *bootstrap], rtol=1e-6)


def test_collapsed_share_counts_successor_values_far_below_the_step_cost():
    learner = _tiny_learner(integrator_task(terminate_at_goal=True))
    learner.critic_targets(_four_transitions())
    assert learner.collapsed_share == 0.0  # Q(s', pi(s')) is about 0.3, the costs 0.01
    learner.critic.theta[-1] = -30.0  # the critic's output sinks to sigmoid(-30) ~ 1e-13
    learner.critic_targets(_four_transitions())
    assert learner.collapsed_share == 1.0  # both bootstrapped rows; terminal ones don't count


def test_pattern_set_hint_to_goal_qmin_and_clipping():
    task = integrator_task(hint_states=np.array([[0.0], [0.05]]))
    learner = _tiny_learner(task)
    data = _four_transitions()
    learner.config = NFQCAConfig(hint_to_goal_repeat=3, hint_actions=5)
    patterns = learner.pattern_set(data)
    assert patterns.inputs.shape == (4 + 3 * 2 * 5, 2)
    hints = patterns.inputs[4:]
    np.testing.assert_array_equal(np.unique(hints[:, 0]), [0.0, 0.05])
    np.testing.assert_allclose(np.unique(hints[:, 1]), np.linspace(-U_MAX, U_MAX, 5))
    np.testing.assert_array_equal(patterns.targets[4:], 0.0)
    np.testing.assert_array_equal(patterns.inputs[:4, 1], data.action[:, 0])

    learner.config = NFQCAConfig(qmin=True)
    targets = learner.pattern_set(data).targets
    assert targets.min() == pytest.approx(0.0)
    assert targets[0] == pytest.approx(1.0 - 0.002)  # failure minus the goal step's cost

    learner = _tiny_learner(integrator_task(failure_cost=0.5))
    learner.config = NFQCAConfig(clip_targets=True)
    learner.critic.theta[-1] = 20.0  # Q(s', pi(s')) ~ 1: bootstrapped targets above C-
    assert learner.critic_targets(data).max() > 0.9
    assert learner.pattern_set(data).targets.max() == pytest.approx(0.5)


def test_hint_actions_form_a_grid_over_two_inputs():
    plant = LinearPlant(LinearParams(((0.0,),), ((1.0, 1.0),)), dt_s=0.05)
    task = dataclasses.replace(
        integrator_task(),
        plant=plant,
        actions=np.array([[-1.0, 0.0], [1.0, 2.0]]),
        input_bounds=Box((-1.0, 0.0), (1.0, 2.0)),
    )
    learner = NFQCA(task, NFQCAConfig(hint_actions=3))
    grid = learner.hint_actions()
    assert grid.shape == (9, 2)
    assert {tuple(row) for row in grid} == {(u, v) for u in (-1, 0, 1) for v in (0, 1, 2)}


# -- the actor's fit -----------------------------------------------------------------------
def test_differentiable_forward_matches_the_network():
    learner = NFQCA(integrator_task(), seed=3)
    x = np.random.default_rng(0).normal(size=(7, 2))
    learner.critic.set_input_scaling(np.array([0.2, -0.1]), np.array([2.0, 0.5]))
    z = learner.critic.normalise(torch.as_tensor(x, dtype=torch.float32))
    np.testing.assert_allclose(
        differentiable_forward(learner.critic, z).detach().numpy(),
        learner.critic.predict(x),
        rtol=1e-6,
    )


def test_one_actor_fit_lowers_the_critics_mean_value_with_the_critic_fixed():
    task = integrator_task()
    learner = NFQCA(task, NFQCAConfig(actor_rprop=RpropConfig(epochs=30)), seed=0)
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-1, 1, (400, 1)), rng.uniform(-U_MAX, U_MAX, (400, 1))
    inputs = np.concatenate([x, u], 1)
    # a bowl over the action with its minimum at u = -x
    targets = 0.1 + 0.2 * (x[:, 0] + u[:, 0]) ** 2
    learner.critic.set_input_scaling(inputs.mean(0), inputs.std(0))
    RpropFitter(RpropConfig(epochs=300)).fit(learner.critic, inputs, targets)
    critic_before = learner.critic.theta.clone()
    value_before = learner.q_values(x, learner.policy(x)).mean()

    result = learner.fit_actor(x)

    torch.testing.assert_close(learner.critic.theta, critic_before)  # the critic is frozen
    value_after = learner.q_values(x, learner.policy(x)).mean()
    assert result.initial_value == pytest.approx(value_before, abs=1e-5)
    assert result.final_value == pytest.approx(value_after, abs=1e-5)
    assert value_after < value_before - 0.01
    # and the actor has moved towards the bowl's bottom u = -x
    policy = learner.policy(np.array([[-0.8], [0.8]]))[:, 0]
    assert policy[0] > 0.4 and policy[1] < -0.4


def test_actors_fitted_together_end_as_each_fitted_alone():
    """fit_actors of K=6 learners on observation sets of different sizes: every actor ends
    as its own fit leaves it, to float32 rounding (the batched products round differently),
    its critic untouched; the inputs of its policy agree to far below the bounds' width."""
    task = make_task("cartpole-regulator")
    config = NFQCAConfig(actor_rprop=RpropConfig(epochs=20))
    learners = [NFQCA(task, config, seed=seed) for seed in range(6)]
    observations = [
        task.observation(task.sample_train_starts(np.random.default_rng(seed), 50 + 40 * seed))
        for seed in range(6)
    ]
    alone = [copy.deepcopy(learner) for learner in learners]
    critics = [learner.critic.theta.clone() for learner in learners]
    together = fit_actors(learners, observations)
    for k, (learner, solo, obs) in enumerate(zip(learners, alone, observations, strict=True)):
        result = solo.fit_actor(obs)
        assert together[k].final_value == pytest.approx(result.final_value, abs=1e-4)
        assert together[k].initial_value == pytest.approx(result.initial_value, abs=1e-6)
        torch.testing.assert_close(learner.critic.theta, critics[k], rtol=0, atol=0)
        np.testing.assert_allclose(learner.policy(obs), solo.policy(obs), atol=1e-2)
    with pytest.raises(ValueError, match="one observation set per learner"):
        fit_actors(learners, observations[:2])


def test_the_action_penalty_pulls_the_inputs_towards_the_centre_of_the_box():
    """On a critic that prefers u = +1 slightly everywhere, the penalty's known pull wins
    and the inputs stay near 0; without it the actor goes to the bound."""
    task = integrator_task()
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-1, 1, (400, 1)), rng.uniform(-U_MAX, U_MAX, (400, 1))
    inputs = np.concatenate([x, u], 1)
    targets = 0.5 - 0.01 * u[:, 0]  # a shallow slope towards u = +1
    inputs_after = {}
    for penalty in (0.0, 0.1):
        config = NFQCAConfig(actor_rprop=RpropConfig(epochs=100), action_penalty=penalty)
        learner = NFQCA(task, config, seed=0)
        learner.critic.set_input_scaling(inputs.mean(0), inputs.std(0))
        RpropFitter(RpropConfig(epochs=300)).fit(learner.critic, inputs, targets)
        learner.fit_actor(x)
        inputs_after[penalty] = learner.policy(x)[:, 0]
    assert inputs_after[0.0].mean() > 0.8
    assert np.abs(inputs_after[0.1]).max() < 0.2


def test_the_smoothness_penalty_makes_the_actor_less_steep_where_the_critic_switches():
    """A critic whose best input flips from -U to +U at x = 0 makes the unpenalised actor a
    steep switch there; the smoothness term (CAPS) spreads the switch over a wider band."""
    task = integrator_task()
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-1, 1, (400, 1)), rng.uniform(-U_MAX, U_MAX, (400, 1))
    inputs = np.concatenate([x, u], 1)
    targets = 0.5 - 0.05 * u[:, 0] * np.tanh(20 * x[:, 0])
    grid = np.linspace(-1, 1, 201)[:, None]
    steepest = {}
    for penalty in (0.0, 0.1):
        config = NFQCAConfig(
            actor_rprop=RpropConfig(epochs=200), smoothness_penalty=penalty, smoothness_std=0.3
        )
        learner = NFQCA(task, config, seed=0)
        learner.critic.set_input_scaling(inputs.mean(0), inputs.std(0))
        RpropFitter(RpropConfig(epochs=300)).fit(learner.critic, inputs, targets)
        learner.fit_actor(x)
        policy = learner.policy(grid)[:, 0]
        assert policy[0] < -0.9 * U_MAX and policy[-1] > 0.9 * U_MAX  # both follow the critic
        steepest[penalty] = np.abs(np.diff(policy)).max() / (grid[1, 0] - grid[0, 0])
    assert steepest[0.1] < 0.5 * steepest[0.0]


def test_the_saturation_penalty_keeps_the_actor_out_of_deep_saturation():
    task = integrator_task()
    config = NFQCAConfig(actor_rprop=RpropConfig(epochs=100), init_range=3.0)
    learner = NFQCA(task, config, seed=1)
    x = np.linspace(-1, 1, 50)[:, None]
    # a critic that always prefers larger inputs pushes every output to the upper bound
    inputs = np.concatenate([np.tile(x, (2, 1)), np.repeat([[-U_MAX], [U_MAX]], 50, 0)], 1)
    learner.critic.set_input_scaling(inputs.mean(0), inputs.std(0))
    RpropFitter().fit(learner.critic, inputs, np.where(inputs[:, 1] > 0, 0.1, 0.5))
    learner.fit_actor(x)
    z = differentiable_forward(
        learner.actor,
        learner.actor.normalise(torch.as_tensor(x, dtype=torch.float32)),
        output_activation=False,
    )
    assert float(z.abs().max()) < 4.0  # artanh(0.99) = 2.65; tanh' there is 0.02, not 0
    assert learner.policy(x).min() > 0.9 * U_MAX


# -- bounds and exploration ----------------------------------------------------------------
@pytest.mark.parametrize("exploration", [0.0, 0.3, 5.0])
def test_inputs_stay_inside_the_bounds(exploration):
    task = make_task("maglev-regulator")  # inputs 0 .. 24 V, not symmetric
    learner = NFQCA(task, NFQCAConfig(init_range=5.0), seed=2)  # a saturating actor
    obs = task.observation(task.sample_train_starts(np.random.default_rng(0), 500))
    rng = np.random.default_rng(1)
    controller = learner.exploring_controller(exploration, rng)
    u = controller.act(obs)
    assert u.shape == (500, 1)
    assert u.min() >= 0.0 and u.max() <= 24.0
    if exploration == 0:
        assert isinstance(controller, PolicyController)
        np.testing.assert_array_equal(u, learner.controller().act(obs))
    else:
        assert isinstance(controller, GaussianExploration)
        assert controller.std == pytest.approx(exploration * 12.0)
        assert not np.array_equal(u, learner.controller().act(obs))
    rollout = run_episodes(task, controller, task.sample_train_starts(rng, 5), 20, rng=rng)
    assert 0.0 <= rollout.transitions.action.min() <= rollout.transitions.action.max() <= 24.0


def test_uniform_exploration_replaces_a_share_of_the_inputs_by_uniform_draws():
    task = make_task("maglev-regulator")
    learner = NFQCA(task, NFQCAConfig(exploration_noise="uniform", exploration=0.15), seed=2)
    obs = task.observation(task.sample_train_starts(np.random.default_rng(0), 4000))
    controller = learner.exploring_controller(None, np.random.default_rng(3))
    u, greedy = controller.act(obs), learner.controller().act(obs)
    changed = np.mean(u != greedy)
    assert 0.12 < changed < 0.18  # about 15% of the cycles explore
    assert u.min() >= 0.0 and u.max() <= 24.0
    with pytest.raises(ValueError, match="exploration_noise"):
        NFQCAConfig(exploration_noise="ou")
    with pytest.raises(ValueError, match="probability"):
        NFQCAConfig(exploration_noise="uniform", exploration=1.5)


def test_bounds_default_to_the_span_of_the_action_set():
    task = dataclasses.replace(integrator_task(), actions=np.array([[-3.0], [5.0]]))
    task = dataclasses.replace(task, input_bounds=None)  # Task fills in the actions' span
    learner = NFQCA(task)
    np.testing.assert_array_equal([learner.low, learner.high], [[-3.0], [5.0]])


def test_infinite_bounds_are_refused():
    task = integrator_task(input_bounds=Box((-np.inf,), (1.0,)))
    with pytest.raises(ValueError, match="finite input bounds"):
        NFQCA(task)


def test_exploring_needs_a_generator_and_a_valid_strength():
    learner = NFQCA(integrator_task())
    with pytest.raises(ValueError, match="Generator"):
        learner.exploring_controller(0.2)
    with pytest.raises(ValueError, match="exploration"):
        learner.exploring_controller(-0.1, np.random.default_rng(0))
    default = learner.exploring_controller(rng=np.random.default_rng(0))
    assert default.std == pytest.approx(learner.config.exploration * U_MAX)


# -- storage ---------------------------------------------------------------------------------
def test_networks_round_trip_through_files_and_rebuild_the_controller(tmp_path):
    task = make_task("maglev-regulator")
    learner = NFQCA(task, seed=4)
    learner.actor.set_input_scaling(
        np.array([0.007, 0.0, 1.0, 0.0]), np.array([1e-3, 0.1, 0.1, 1e-3])
    )
    networks = learner.networks()
    assert list(networks) == ["critic", "actor"]
    for name, net in networks.items():
        net.save(tmp_path / f"{name}.safetensors")
    loaded = {name: MLP.load(tmp_path / f"{name}.safetensors") for name in networks}

    obs = task.observation(task.test_start_states(50))
    rebuilt = NFQCA.controller_from_networks(task, loaded)
    np.testing.assert_allclose(rebuilt.act(obs), learner.controller().act(obs), rtol=1e-6)

    resumed = NFQCA(task, seed=99)
    resumed.load_networks(loaded)
    u = learner.policy(obs)
    np.testing.assert_allclose(resumed.q_values(obs, u), learner.q_values(obs, u), rtol=1e-6)


def test_loading_mismatched_networks_is_refused():
    learner = NFQCA(integrator_task())
    other = NFQCA(integrator_task(), NFQCAConfig(critic_hidden=(3,)))
    with pytest.raises(ValueError, match="critic"):
        learner.load_networks(other.networks())
    with pytest.raises(ValueError, match="actor"):
        learner.load_networks({"critic": learner.critic})
    with pytest.raises(ValueError, match="actor"):
        NFQCA.controller_from_networks(integrator_task(), {"critic": learner.critic})


# -- configuration ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"critic_hidden": ()}, "critic_hidden"),
        ({"actor_hidden": (20, 0)}, "actor_hidden"),
        ({"actor_hidden": (2.5,)}, "actor_hidden"),
        ({"hidden_activation": "softplus"}, "hidden_activation"),
        ({"critic_rprop": 300}, "critic_rprop"),
        ({"hint_to_goal_repeat": -1}, "hint_to_goal_repeat"),
        ({"hint_actions": 0}, "hint_actions"),
        ({"init_range": 0.0}, "init_range"),
        ({"init_range": float("nan")}, "init_range"),
        ({"saturation_penalty": -1.0}, "saturation_penalty"),
        ({"action_penalty": -0.1}, "action_penalty"),
        ({"smoothness_penalty": float("inf")}, "smoothness_penalty"),
        ({"smoothness_std": 0.0}, "smoothness_std"),
        ({"saturation_limit": 1.0}, "saturation_limit"),
        ({"exploration": -0.5}, "exploration"),
    ],
)
def test_bad_config_values_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        NFQCAConfig(**changes)


def test_iterate_refuses_no_data_and_snapshots_the_controller():
    task = integrator_task()
    learner = NFQCA(task, NFQCAConfig(critic_rprop=RpropConfig(epochs=5)), seed=0)
    with pytest.raises(ValueError, match="at least one transition"):
        learner.iterate(Transitions.empty(1, 1))
    snapshot = learner.controller()
    obs = np.array([[-0.5], [0.5]])
    before = snapshot.act(obs)
    data = _four_transitions()
    mse = learner.iterate(data, 2)
    assert np.isfinite(mse) and learner.iterations == 2
    np.testing.assert_array_equal(snapshot.act(obs), before)


def test_reinitialise_fits_every_critic_from_fresh_weights_and_keeps_the_actor():
    task = integrator_task()
    data = _four_transitions()
    settings = dict(critic_rprop=RpropConfig(epochs=50), actor_rprop=RpropConfig(epochs=5))
    fresh = NFQCA(task, NFQCAConfig(reinitialise=True, **settings), seed=0)
    kept = NFQCA(task, NFQCAConfig(**settings), seed=0)
    draws = []
    original = fresh.critic.reset_parameters

    def counting_reset(generator):
        draws.append(fresh.critic.theta.clone())
        original(generator)

    fresh.critic.reset_parameters = counting_reset
    fresh.actor.reset_parameters = lambda generator: pytest.fail("the actor was re-drawn")
    fresh.iterate(data, 3)
    kept.iterate(data, 3)
    assert len(draws) == 3  # one fresh draw before each of the three critic fits
    # the first draw replaces the initial weights: both learners fit their first critic from
    # initial weights, but only the kept one starts its later fits from the previous fit
    assert not torch.equal(fresh.critic.theta, kept.critic.theta)
    assert not torch.equal(draws[1], draws[2])  # each draw replaced a different fitted critic


# -- learning --------------------------------------------------------------------------------
def _test_cost(task: Task, controller: Controller) -> float:
    """Mean immediate costs per test episode plus the failure cost C- per failure."""
    ev = evaluate(task, controller)
    return ev.mean_cost + task.failure_cost * ev.failures / ev.n_episodes


def test_nfqca_learns_the_integrator_from_random_episodes():
    task = integrator_task()
    rng = np.random.default_rng(0)
    data = run_episodes(
        task, UniformInputs(-U_MAX, U_MAX, rng), task.sample_train_starts(rng, 50), 30
    ).transitions
    config = NFQCAConfig(
        critic_hidden=(10, 10),
        actor_hidden=(10,),
        critic_rprop=RpropConfig(epochs=200),
        actor_rprop=RpropConfig(epochs=50),
    )
    learner = NFQCA(task, config, seed=0)
    learner.iterate(data, 15)
    learned = _test_cost(task, learner.controller())
    zero = _test_cost(task, ConstantController(0.0))
    random = _test_cost(task, UniformInputs(-U_MAX, U_MAX, np.random.default_rng(1)))
    # seen for seeds 0-7 (data and networks): learned 0.08-0.13 (0.08-0.14 after 10 or 20
    # iterations), zero 0.505, random 0.50-0.53; an actor that maximises Q instead: 1.2
    assert learned < 0.4 * zero and learned < 0.4 * random


def test_an_empty_actor_trunk_is_a_saturated_linear_state_feedback():
    """actor_hidden=() gives pi(o) = tanh(W o + b) in the input bounds; its fit, alone and
    batched, lowers the critic's value like the trunk's."""
    task = integrator_task()
    config = NFQCAConfig(actor_hidden=(), actor_rprop=RpropConfig(epochs=30))
    learner = NFQCA(task, config, seed=0)
    assert learner.actor.spec.topology == (1, 1)
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-1, 1, (400, 1)), rng.uniform(-U_MAX, U_MAX, (400, 1))
    inputs = np.concatenate([x, u], 1)
    targets = 0.1 + 0.2 * (x[:, 0] + u[:, 0]) ** 2  # a bowl with its bottom at u = -x
    learner.critic.set_input_scaling(inputs.mean(0), inputs.std(0))
    RpropFitter(RpropConfig(epochs=300)).fit(learner.critic, inputs, targets)
    twin = copy.deepcopy(learner)
    result = learner.fit_actor(x)
    assert result.final_value < result.initial_value - 0.01
    [together] = fit_actors([twin], [x])
    assert together.final_value == pytest.approx(result.final_value, abs=1e-4)
    policy = learner.policy(np.array([[-0.8], [0.0], [0.8]]))[:, 0]
    assert policy[0] > policy[1] > policy[2]  # monotone: a linear law through a tanh
