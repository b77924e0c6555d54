"""The pieces every online learner stands on: the loop's step hook, schedules, array models,
the differentiable MLP forward pass."""

import numpy as np
import pytest
import torch

from loopfit.control.base import ConstantController
from loopfit.learn.models import ArrayModel, load_model
from loopfit.learn.network import MLP, MLPSpec
from loopfit.learn.schedules import (
    ConstantSchedule,
    ExponentialSchedule,
    LogSchedule,
    make_schedule,
    schedule_dict,
)
from loopfit.loop import run_episodes
from loopfit.tasks import make_task


def test_on_step_sees_every_cycle_as_the_stored_transitions_do():
    task = make_task("cartpole-balance")
    steps = []
    starts = task.test_start_states(3)
    rollout = run_episodes(task, ConstantController(10.0), starts, 50, on_step=steps.append)
    data = rollout.transitions
    assert sum(len(s.episode) for s in steps) == len(data)
    episode = np.concatenate([s.episode for s in steps])
    time = np.concatenate([np.full(len(s.episode), s.time) for s in steps])
    order = np.lexsort((time, episode))
    for name in ("cost", "failure", "terminal", "truncated", "action_index"):
        got = np.concatenate([getattr(s, name) for s in steps])[order]
        np.testing.assert_array_equal(got, getattr(data, name), err_msg=name)
    next_obs = np.concatenate([s.next_observation for s in steps])[order]
    np.testing.assert_allclose(next_obs, task.observation(data.next_state))
    # pushing one way always fails: every episode's last step is a failure, none truncated
    assert data.failure.sum() == 3 and not data.truncated.any()


def test_schedules_follow_their_formulas_and_round_trip_through_dicts():
    assert ConstantSchedule(0.1)(5000) == 0.1
    exp = make_schedule({"kind": "exponential", "start": 0.2, "time_constant": 5000})
    assert exp(0) == 0.2 and exp(5000) == pytest.approx(0.2 / np.e)
    log = LogSchedule()  # seed 004: max(0.1, min(1, 1 - log10((t + 1) / 25)))
    assert log(0) == 1.0 and log(24) == 1.0 and log(249) == pytest.approx(0.1)
    assert log(100) == pytest.approx(1 - np.log10(101 / 25))
    for s in (ConstantSchedule(0.3), exp, log, ExponentialSchedule(1.0, 10.0, floor=0.05)):
        assert make_schedule(schedule_dict(s)) == s
    assert make_schedule(0.25) == ConstantSchedule(0.25)
    with pytest.raises(ValueError, match="valid: constant, exponential, log"):
        make_schedule({"kind": "linear"})
    with pytest.raises(ValueError, match="floor"):
        ExponentialSchedule(0.1, 10.0, floor=0.5)


def test_array_models_and_networks_load_from_one_function(tmp_path):
    model = ArrayModel("q-table", {"q": np.arange(6.0).reshape(2, 3)}, {"buckets": [2]})
    model.save(tmp_path / "q.safetensors")
    back = load_model(tmp_path / "q.safetensors")
    assert isinstance(back, ArrayModel) and back.kind == "q-table"
    assert back.settings == {"buckets": [2]}
    np.testing.assert_array_equal(back.arrays["q"], model.arrays["q"])
    net = MLP(MLPSpec(3, (4,), 2))
    net.save(tmp_path / "net.safetensors")
    assert isinstance(load_model(tmp_path / "net.safetensors"), MLP)
    with pytest.raises(FileNotFoundError):
        load_model(tmp_path / "missing.safetensors")


def test_differentiable_forward_equals_predict_and_carries_gradients():
    net = MLP(MLPSpec(3, (5, 4), 2, hidden_activation="relu", output_activation="tanh"))
    net.set_input_scaling(np.array([1.0, -2.0, 0.5]), np.array([2.0, 1.0, 3.0]))
    x = np.random.default_rng(0).normal(size=(7, 3))
    theta = net.theta.clone().requires_grad_()
    out = net.forward(torch.as_tensor(x, dtype=torch.float32), theta)
    np.testing.assert_allclose(out.detach().numpy(), net.predict(x), rtol=1e-6, atol=1e-6)
    out.sum().backward()
    assert theta.grad is not None and torch.count_nonzero(theta.grad) > 0
