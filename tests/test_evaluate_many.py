"""K policies evaluated in one closed loop get exactly the evaluations they get one by one."""

import numpy as np
import pytest
import torch

from loopfit.bench.scripts.speed import bang_bang_q_network
from loopfit.control import (
    ConstantController,
    NearestAction,
    StackedController,
    StackedDiscreteController,
    nfq2005_cartpole_controller,
    stack_controllers,
)
from loopfit.control.baselines import lqr_design
from loopfit.learn import MLP, MLPSpec
from loopfit.learn.nfq import GreedyQController, GreedyQStack
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate, evaluate_many
from loopfit.tasks import make_task


def cartpole_policies(task):
    """Five greedy-Q policies: three that succeed (LQR gains, reweighted), one that never
    fails but never settles (NFQ 2005's linear gains, bang-bang), one random that fails."""
    lqr = -lqr_design(task).K.ravel()
    nfq2005 = -nfq2005_cartpole_controller().K.ravel()
    nets = [
        bang_bang_q_network(lqr),
        bang_bang_q_network(lqr * [1.0, 0.8, 1.0, 1.2], sharpness=5.0),
        MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(3)),
        bang_bang_q_network(nfq2005),
        bang_bang_q_network(lqr * [1.2, 1.0, 1.0, 0.9], sharpness=50.0),
    ]
    return [GreedyQController(net, task.actions) for net in nets]


@pytest.mark.parametrize("stop_on_failure", [False, True])
def test_five_greedy_q_policies_at_once_equal_one_by_one(stop_on_failure):
    task = make_task("cartpole-regulator")
    starts, cycles = task.test_start_states(60), 1000
    policies = cartpole_policies(task)
    assert isinstance(stack_controllers(policies, [60] * 5), GreedyQStack)

    alone = [evaluate(task, p, starts, cycles, stop_on_failure) for p in policies]
    together = evaluate_many(task, policies, starts, cycles, stop_on_failure)
    assert together == alone  # every field, floats to the bit
    assert [e.success for e in alone] == [True, True, False, False, True]
    assert alone[2].failures > 0 and alone[3].failures == 0
    assert alone[2].complete is not stop_on_failure


def test_grouped_episode_statistics_equal_one_by_one_episode_for_episode():
    task = make_task("cartpole-regulator")
    starts = task.test_start_states(40)
    policies = cartpole_policies(task)
    stack = stack_controllers(policies, [40] * 5)
    grouped = run_episodes(
        task, stack, np.tile(starts, (5, 1)), 600, record_transitions=False, groups=[40] * 5
    ).stats
    for k, p in enumerate(policies):
        one = run_episodes(task, p, starts, 600, record_transitions=False).stats
        part = grouped[k * 40 : (k + 1) * 40]
        for name in ("length", "failed", "ended_in_goal", "cycles_outside_goal", "total_cost"):
            np.testing.assert_array_equal(getattr(part, name), getattr(one, name), err_msg=name)
    assert stack.blocks_run > 0  # the compiled pass ran (and was certified or redone)


def test_greedy_q_stack_gives_each_block_its_networks_actions_to_the_bit():
    task = make_task("cartpole-regulator")
    policies = [
        GreedyQController(MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(s)), task.actions)
        for s in range(4)
    ] + cartpole_policies(task)[:2]
    sizes = [300, 0, 17, 300, 1, 120]  # unequal blocks (padded), one empty
    stack = stack_controllers(policies, sizes)
    stack.reset(sum(sizes))
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(sum(sizes), 4)) * [1.0, 2.0, 0.2, 1.0]
    obs[-100:-50] = 0.0  # g.o = 0: the last bang-bang network's actions tie exactly
    index = stack.act_index(obs)
    start = 0
    for p, n in zip(policies, sizes, strict=True):
        if n:
            np.testing.assert_array_equal(
                index[start : start + n], p.act_index(obs[start : start + n])
            )
        start += n
    assert stack.fallbacks >= 1  # the block with the ties went to its own network


def test_mixed_controllers_stack_generically_and_equal_one_by_one():
    task = make_task("cartpole-regulator")
    starts = task.test_start_states(30)
    controllers = [
        nfq2005_cartpole_controller(),
        NearestAction(nfq2005_cartpole_controller(), task.actions),
        ConstantController(10.0),
        cartpole_policies(task)[0],
    ]
    assert type(stack_controllers(controllers, [30] * 4)) is StackedController
    discrete = controllers[1:2] + controllers[3:]
    assert type(stack_controllers(discrete, [30] * 2)) is StackedDiscreteController
    for stop in (False, True):
        alone = [evaluate(task, c, starts, 800, stop) for c in controllers]
        assert evaluate_many(task, controllers, starts, 800, stop) == alone


@pytest.mark.parametrize("name", ["pole-balance", "dcmotor-speed"])
def test_each_policy_sees_the_noise_it_sees_alone(name):
    task = make_task(name)
    assert task.stochastic
    d, n_actions = task.observation(task.test_start_states(1)).shape[1], len(task.actions)
    spec = MLPSpec(d + task.actions.shape[1], (5, 5))
    policies = [
        GreedyQController(MLP(spec, torch.Generator().manual_seed(s)), task.actions)
        for s in range(3)
    ]
    assert n_actions >= 2  # pole-balance: 3 actions
    starts = task.test_start_states(25)
    for stop in (False, True):
        alone = [evaluate(task, p, starts, 300, stop) for p in policies]
        assert evaluate_many(task, policies, starts, 300, stop) == alone


def test_stacking_rejects_what_cannot_be_one_closed_loop():
    task = make_task("cartpole-regulator")
    c = cartpole_policies(task)[0]
    with pytest.raises(ValueError, match="appears twice"):
        StackedController([c, c], [5, 5])
    with pytest.raises(ValueError, match="one block size"):
        StackedController([c], [5, 5])
    with pytest.raises(ValueError, match="runs 10 episodes"):
        stack_controllers(cartpole_policies(task)[:2], [5, 5]).reset(11)
    starts = task.test_start_states(4)
    with pytest.raises(ValueError, match="add up to len"):
        run_episodes(task, c, starts, 5, groups=[2, 1])
    with pytest.raises(ValueError, match="one Generator per group"):
        run_episodes(task, c, starts, 5, groups=[2, 2], rng=np.random.default_rng(0))
    assert evaluate_many(task, [], starts, 5) == []


def test_a_goal_terminal_task_equals_one_by_one():
    task = make_task("mountaincar")  # TG: episodes end at the goal, rows drop out unevenly
    assert task.terminate_at_goal
    policies = [
        GreedyQController(MLP(MLPSpec(3, (5, 5)), torch.Generator().manual_seed(s)), task.actions)
        for s in range(4)
    ]
    starts = task.test_start_states(50)
    for stop in (False, True):
        alone = [evaluate(task, p, starts, stop_on_failure=stop) for p in policies]
        assert evaluate_many(task, policies, starts, stop_on_failure=stop) == alone
