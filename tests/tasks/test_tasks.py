import numpy as np
import pytest

from loopfit.tasks import Box, MinimumTimeCost, make_task, task_names


def test_registry_lists_and_builds_tasks():
    assert {"cartpole-regulator", "cartpole-balance"} <= set(task_names())
    with pytest.raises(KeyError, match=r"valid: .*cartpole-regulator"):
        make_task("cartpole-regulater")


def test_regulator_matches_nfq2005_table3_definition():
    task = make_task("cartpole-regulator")
    assert task.plant.dt_s == 0.02 and task.train_cycles == 100 and task.test_cycles == 3000
    assert not task.terminate_at_goal and task.gamma == 0.98
    np.testing.assert_array_equal(task.actions, [[-10.0], [10.0]])
    starts = task.test_start_states()
    assert starts.shape == (1000, 4)
    assert np.all(np.abs(starts[:, 0]) <= 1) and np.all(np.abs(starts[:, 2]) <= 0.3)
    assert np.all(starts[:, [1, 3]] == 0)
    np.testing.assert_array_equal(starts, task.test_start_states())  # fixed and seeded
    train = task.sample_train_starts(np.random.default_rng(0), 500)
    assert np.abs(train[:, 0]).max() > 1.5 and np.abs(train[:, 0]).max() <= 2.3
    goal = np.array([[0.04, 5.0, np.deg2rad(2.9), -3.0], [0.06, 0, 0, 0], [0, 0, 0.06, 0]])
    np.testing.assert_array_equal(task.is_goal(goal), [True, False, False])
    fail = np.array([[2.41, 0, 0, 0], [0, 0, -0.71, 0], [2.39, 0, 0.69, 0]])
    np.testing.assert_array_equal(task.is_failure(fail), [True, True, False])


def test_box_bounds_and_errors():
    box = Box.from_bounds(("a", "b"), {"a": 1.0, "b": (0.0, 2.0)})
    np.testing.assert_array_equal(box.contains(np.array([[1.0, 2.0], [1.1, 1.0]])), [True, False])
    assert Box.from_bounds(("a", "b"), {"a": 1.0}).contains(np.array([[0.0, 1e9]]))[0]
    with pytest.raises(KeyError, match="valid: a, b"):
        Box.from_bounds(("a", "b"), {"c": 1.0})
    with pytest.raises(ValueError, match="low <= high"):
        Box((1.0,), (0.0,))
    with pytest.raises(ValueError, match="unbounded"):
        Box.from_bounds(("a", "b"), {"a": 1.0}).sample(np.random.default_rng(0), 3)


def test_minimum_time_cost_is_zero_in_goal_only():
    goal = Box((-1.0,), (1.0,))
    cost = MinimumTimeCost(0.01)(np.array([[0.5], [2.0]]), np.zeros((2, 1)), np.zeros((2, 1)), goal)
    np.testing.assert_array_equal(cost, [0.0, 0.01])
    with pytest.raises(ValueError, match="c_trans"):
        MinimumTimeCost(-1.0)


def test_action_index_maps_inputs_to_the_action_set():
    task = make_task("cartpole-regulator")
    np.testing.assert_array_equal(task.action_index(np.array([[10.0], [-10.0], [3.0]])), [1, 0, -1])


def test_seed004_cartpole_task_is_cartpole_v0_shaped():
    task = make_task("cartpole-balance-200")
    assert task.train_cycles == task.test_cycles == 200 and task.gamma == 0.98
    starts = task.test_start_states()
    assert np.all(np.abs(starts) <= 0.05) and starts.shape == (1000, 4)
    assert task.working == make_task("cartpole-balance").working
