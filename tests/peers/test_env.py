"""Peers in their own environments: the dataset they read, the wire protocol, the workers."""

from __future__ import annotations

import sys
import textwrap
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from loopfit.data.transitions import Transitions
from loopfit.peers.env import (
    DEFAULT_ROOT,
    PEER_ENVIRONMENTS,
    WORKERS,
    PeerController,
    PeerEnvironment,
    PeerPolicy,
    peer_environment,
    write_peer_dataset,
)


def _transitions() -> Transitions:
    """Two episodes: one of 3 steps ending in failure, one of 2 steps cut by the time limit."""
    state = np.arange(10, dtype=float).reshape(5, 2)
    next_state = state + 0.5
    return Transitions(
        state=state,
        action=np.array([[-1.0], [1.0], [1.0], [-1.0], [1.0]]),
        action_index=np.array([0, 1, 1, 0, 1]),
        next_state=next_state,
        cost=np.array([0.01, 0.01, 0.01, 0.0, 0.01]),
        failure=np.array([False, False, True, False, False]),
        goal=np.zeros(5, bool),
        terminal=np.array([False, False, True, False, False]),
        truncated=np.array([False, False, False, False, True]),
        episode=np.array([0, 0, 0, 1, 1]),
        time=np.array([0, 1, 2, 0, 1]),
    )


def test_the_dataset_carries_rewards_a_human_computes(tmp_path):
    path = write_peer_dataset(tmp_path / "d.npz", _transitions(), 2, 0.95, failure_cost=1.0)
    with np.load(path) as d:
        # reward = -cost; the failing transition is rewarded -C- (NFQ's target C- there)
        np.testing.assert_allclose(d["reward"], [-0.01, -0.01, -1.0, 0.0, -0.01])
        assert d["absorbing"].tolist() == [False, False, True, False, False]
        assert d["last"].tolist() == [False, False, True, False, True]
        assert d["action"].tolist() == [0, 1, 1, 0, 1]
        assert int(d["n_actions"]) == 2 and float(d["gamma"]) == 0.95


def test_continuous_actions_are_refused(tmp_path):
    data = _transitions()
    bad = Transitions(
        **{**{f.name: getattr(data, f.name) for f in fields(data)}, "action_index": np.full(5, -1)}
    )
    with pytest.raises(ValueError, match="discrete actions"):
        write_peer_dataset(tmp_path / "d.npz", bad, 2, 0.95, 1.0)


def test_d3rlpy_episodes_keep_every_transition(tmp_path):
    """A time-limited episode gets its last next state appended (marked timeout), an absorbing
    one ends with terminal: d3rlpy then builds exactly the stored transitions."""
    sys.path.insert(0, str(WORKERS))
    try:
        from d3rlpy_offline import mdp_arrays
    finally:
        sys.path.remove(str(WORKERS))
    path = write_peer_dataset(tmp_path / "d.npz", _transitions(), 2, 0.95, 1.0)
    with np.load(path) as npz:
        arrays = mdp_arrays({k: npz[k] for k in npz.files})
    assert arrays["observations"].shape == (6, 2)  # 3 + (2 + the appended final state)
    assert arrays["terminals"].tolist() == [0, 0, 1, 0, 0, 0]
    assert arrays["timeouts"].tolist() == [0, 0, 0, 0, 0, 1]
    np.testing.assert_allclose(arrays["observations"][-1], _transitions().next_state[-1])
    # per episode d3rlpy builds len(rows) transitions when terminal, len(rows) - 1 otherwise
    built, begin = 0, 0
    for end in np.flatnonzero(arrays["terminals"] + arrays["timeouts"]):
        built += end - begin + (1 if arrays["terminals"][end] else 0)
        begin = end + 1
    assert built == len(_transitions())
    np.testing.assert_allclose(arrays["rewards"][:5], [-0.01, -0.01, -1.0, 0.0, -0.01])


FAKE_WORKER = """
import sys
sys.path.insert(0, {workers!r})
import numpy as np
from _protocol import run

def fit(data, settings):
    print("noise a library prints")  # must not reach the protocol stream
    if settings.get("fail"):
        raise RuntimeError("the peer failed to fit")
    k = int(data["n_actions"])
    shift = len(data["state"]) % k
    return lambda obs: (np.argmax(obs[:, :k], axis=1) + shift) % k

run(fit, ("numpy",))
"""


@pytest.fixture
def fake_worker(tmp_path) -> str:
    script = tmp_path / "fake_worker.py"
    script.write_text(textwrap.dedent(FAKE_WORKER.format(workers=str(WORKERS))))
    return str(script)


def test_a_worker_fits_serves_refits_and_stops(tmp_path, fake_worker):
    data = _transitions()
    path = write_peer_dataset(tmp_path / "d.npz", data, 2, 0.95, 1.0)
    obs = np.array([[1.0, 0.0], [0.0, 1.0], [3.0, 2.0]])
    with PeerPolicy(sys.executable, fake_worker, path, {}, tmp_path / "log") as policy:
        assert policy.info["transitions"] == 5 and policy.info["fit_s"] >= 0
        assert "numpy" in policy.info["versions"]
        shift = 5 % 2
        assert policy.act_index(obs).tolist() == [(0 + shift) % 2, (1 + shift) % 2, shift]
        controller = PeerController(policy, np.array([[-1.0], [1.0]]))
        np.testing.assert_allclose(controller.act(obs[:1]), [[1.0]])  # index 1 after shift
        smaller = Transitions(**{f.name: getattr(data, f.name)[:4] for f in fields(data)})
        write_peer_dataset(tmp_path / "d4.npz", smaller, 2, 0.95, 1.0)
        assert policy.refit(tmp_path / "d4.npz")["transitions"] == 4
        assert policy.act_index(obs).tolist() == [0, 1, 0]  # shift 0 now
    assert "noise a library prints" in (tmp_path / "log").read_text()
    assert policy._process.poll() == 0  # the worker ended on the stop header


def test_a_worker_that_fails_to_fit_raises_with_its_log(tmp_path, fake_worker):
    path = write_peer_dataset(tmp_path / "d.npz", _transitions(), 2, 0.95, 1.0)
    with pytest.raises(RuntimeError, match="the peer failed to fit"):
        PeerPolicy(sys.executable, fake_worker, path, {"fail": True}, tmp_path / "log")


def test_a_missing_environment_is_named_with_the_command_that_builds_it(tmp_path, fake_worker):
    path = write_peer_dataset(tmp_path / "d.npz", _transitions(), 2, 0.95, 1.0)
    with pytest.raises(FileNotFoundError, match="loopfit peers --install"):
        PeerPolicy(tmp_path / "nowhere" / "python", fake_worker, path, {}, tmp_path / "log")


def test_environments_are_named_and_stamped_by_their_steps():
    assert set(PEER_ENVIRONMENTS) == {"d3rlpy", "mushroom"}
    for env in PEER_ENVIRONMENTS.values():
        assert (WORKERS / env.worker).exists()
        assert env.steps[0] == ("torch==2.13.0",)  # the CPU build first: no CUDA download
    a = PeerEnvironment("x", (("a==1",),), "w.py", "a")
    b = PeerEnvironment("x", (("a==2",),), "w.py", "a")
    assert a.stamp != b.stamp
    with pytest.raises(ValueError, match="known: d3rlpy, mushroom"):
        peer_environment("sb4")


def _ready(name: str) -> bool:
    return PEER_ENVIRONMENTS[name].is_ready(Path(__file__).parents[2] / DEFAULT_ROOT)


@pytest.mark.skipif(not _ready("d3rlpy"), reason="no .venv-peers/d3rlpy (loopfit peers install)")
def test_d3rlpy_nfq_fits_the_pole_data_and_answers_valid_actions(tmp_path):
    from loopfit.bench.executors import random_episodes
    from loopfit.tasks import make_task

    task = make_task("pole-balance")
    data = random_episodes(task, 0, 20, of=20)
    path = write_peer_dataset(tmp_path / "d.npz", data, len(task.actions), task.gamma, 1.0)
    env = PEER_ENVIRONMENTS["d3rlpy"]
    python = env.python(Path(__file__).parents[2] / DEFAULT_ROOT)
    settings = {"algorithm": "nfq", "n_steps": 50, "seed": 0}
    with PeerPolicy(python, env.worker, path, settings, tmp_path / "log") as policy:
        assert policy.info["versions"]["d3rlpy"] == "2.8.1"
        index = PeerController(policy, task.actions).act_index(data.state[:7])
        assert index.shape == (7,) and set(index.tolist()) <= set(range(len(task.actions)))


@pytest.mark.skipif(not _ready("mushroom"), reason="no .venv-peers/mushroom")
def test_mushroom_fqi_fits_mountaincar_data_and_answers_valid_actions(tmp_path):
    from loopfit.bench.executors import random_episodes
    from loopfit.tasks import make_task

    task = make_task("mountaincar")
    data = random_episodes(task, 0, 5, of=5)
    path = write_peer_dataset(tmp_path / "d.npz", data, len(task.actions), task.gamma, 1.0)
    env = PEER_ENVIRONMENTS["mushroom"]
    python = env.python(Path(__file__).parents[2] / DEFAULT_ROOT)
    with PeerPolicy(python, env.worker, path, {"n_iterations": 3}, tmp_path / "log") as policy:
        assert policy.info["versions"]["mushroom-rl"] == "1.10.2"
        index = policy.act_index(data.state[:5])
        assert set(index.tolist()) <= set(range(len(task.actions)))
