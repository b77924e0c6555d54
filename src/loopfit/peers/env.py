"""Peers that cannot share loopfit's environment, each in a virtual environment of its own.

d3rlpy 2.8.1 pins gymnasium 1.0.0 and MushroomRL 1.10.2 pins torch 2.5.1 and numpy 1.24.4, so
neither installs beside loopfit. :class:`PeerEnvironment` creates ``.venv-peers/NAME`` once
(the CPU torch that lies on this disk first, so that nothing pulls a CUDA build), and a
*worker script* from :mod:`loopfit.peers.workers` (standard library, numpy and the peer's own
package only) runs in it as a subprocess:

1. loopfit writes the training data as an ``.npz`` (:func:`write_peer_dataset`: the stored
   transitions with reward = -cost, failures rewarded -C-, and the absorbing flags);
2. the worker fits the peer's learner on it and prints one JSON line (fit wall time, the
   versions it ran with);
3. then it serves the greedy policy over its stdin/stdout: loopfit sends a batch of
   observations, the worker answers one action index per row (:class:`PeerPolicy`).

So evaluation runs in loopfit, on loopfit's plant and the task's own test starts, and the peer
never has to know the task: the data, the budgets and the test set are the same by
construction.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.control.base import DiscreteController
from loopfit.data.transitions import Transitions

WORKERS = Path(__file__).parent / "workers"
"""The worker scripts; each runs with only numpy and its peer library importable."""

DEFAULT_ROOT = Path(".venv-peers")
TORCH_CPU = "torch==2.13.0"
"""The CPU build on this disk (the Makefile's pin): installed first in every peer environment."""


@dataclass(frozen=True)
class PeerEnvironment:
    """A named virtual environment for one peer: the pip installs that build it, in order.

    Each step is one ``pip install`` argument list; a step may carry ``--no-deps`` where the
    peer's own pins would pull what cannot be installed here (MushroomRL's torch 2.5.1, a CUDA
    build of several GB). ``worker`` is the script of :mod:`loopfit.peers.workers` it runs.
    """

    name: str
    steps: tuple[tuple[str, ...], ...]
    worker: str
    module: str

    def path(self, root: Path = DEFAULT_ROOT) -> Path:
        return Path(root) / self.name

    def python(self, root: Path = DEFAULT_ROOT) -> Path:
        return self.path(root) / "bin" / "python"

    @property
    def stamp(self) -> str:
        """A digest of the steps: an environment built by other steps is rebuilt."""
        return hashlib.sha256(json.dumps(self.steps).encode()).hexdigest()[:16]

    def is_ready(self, root: Path = DEFAULT_ROOT) -> bool:
        stamp = self.path(root) / ".loopfit-installed"
        return stamp.exists() and stamp.read_text().strip() == self.stamp

    def ensure(self, root: Path = DEFAULT_ROOT, quiet: bool = True) -> Path:
        """Create (or reuse) the environment; returns its python. Needs the package index."""
        if self.is_ready(root):
            return self.python(root)
        target = self.path(root)
        if not self.python(root).exists():
            subprocess.run([sys.executable, "-m", "venv", str(target)], check=True)
        pip = [str(self.python(root)), "-m", "pip", "install"] + (["--quiet"] if quiet else [])
        for step in self.steps:
            done = subprocess.run(pip + list(step), capture_output=True, text=True)
            if done.returncode != 0:
                raise RuntimeError(
                    f"building the {self.name} peer environment failed at "
                    f"'pip install {' '.join(step)}':\n{done.stderr[-2000:]}"
                )
        (target / ".loopfit-installed").write_text(self.stamp + "\n")
        return self.python(root)


PEER_ENVIRONMENTS: dict[str, PeerEnvironment] = {
    "d3rlpy": PeerEnvironment(
        name="d3rlpy",
        steps=((TORCH_CPU,), ("d3rlpy==2.8.1",)),
        worker="d3rlpy_offline.py",
        module="d3rlpy",
    ),
    "mushroom": PeerEnvironment(
        name="mushroom",
        steps=(
            (TORCH_CPU,),
            ("--no-deps", "mushroom-rl==1.10.2"),
            # mushroom-rl's own pins, less torch 2.5.1 (FQI does not use torch) and with the
            # headless OpenCV; contourpy and pygame are what its imports need at numpy 1.24
            (
                "numpy==1.24.4",
                "scipy==1.15.2",
                "scikit-learn==1.6.1",
                "joblib==1.4.2",
                "tqdm==4.67.1",
                "matplotlib==3.10.1",
                "contourpy==1.3.0",
                "pygame==2.6.1",
                "opencv-python-headless==4.11.0.86",
            ),
        ),
        worker="mushroom_fqi.py",
        module="mushroom_rl",
    ),
}


def peer_environment(name: str) -> PeerEnvironment:
    try:
        return PEER_ENVIRONMENTS[name]
    except KeyError:
        raise ValueError(
            f"unknown peer environment {name!r}; known: {', '.join(sorted(PEER_ENVIRONMENTS))}"
        ) from None


def prepare_or_skip(name: str, learners: list[str], quick: bool) -> dict[str, str]:
    """Make peer environment ``name`` ready for ``learners`` (those that need it), or skip.

    A full benchmark run builds the environment (:meth:`PeerEnvironment.ensure`); a ``quick``
    smoke run does not build one of a gigabyte and returns the learners to skip, each with the
    reason and the command that builds it. Returns ``{}`` when nothing is skipped.
    """
    if not learners:
        return {}
    env = peer_environment(name)
    if quick and not env.is_ready():
        why = f"{name} environment not built; `loopfit peers --install {name}` builds it"
        return dict.fromkeys(learners, why)
    print(f"{name} environment:", env.ensure(), flush=True)
    return {}


def write_peer_dataset(
    path: str | Path, data: Transitions, n_actions: int, gamma: float, failure_cost: float
) -> Path:
    """The transitions as the workers read them, in reward form (peers maximise).

    reward = -cost, and -``failure_cost`` (C-) on a failing transition, as NFQ's target C-
    there (:mod:`loopfit.learn.nfq`); ``absorbing`` is the transition's ``terminal`` flag
    (failure, or the goal of a terminating task: no bootstrapping), ``last`` marks the final
    transition of each episode (absorbing or cut by the time limit).
    """
    if (data.action_index < 0).any():
        raise ValueError("peer datasets need discrete actions: action_index has entries < 0")
    reward = -np.where(data.failure, failure_cost, data.cost)
    last = np.r_[data.episode[1:] != data.episode[:-1], True] if len(data) else np.zeros(0, bool)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(
        path,
        state=data.state.astype(np.float64),
        action=data.action_index.astype(np.int64),
        reward=reward.astype(np.float64),
        next_state=data.next_state.astype(np.float64),
        absorbing=data.terminal.astype(bool),
        last=last,
        episode=data.episode.astype(np.int64),
        n_actions=np.int64(n_actions),
        gamma=np.float64(gamma),
    )
    return path


class PeerPolicy:
    """A worker process that has fitted a peer learner and now serves its greedy actions.

    ``info`` is the worker's last JSON line (``fit_s``, ``transitions``, ``versions``);
    :meth:`refit` fits again on a grown dataset. Use as a context
    manager, or call :meth:`close`; the worker's stderr goes to ``log`` (a file path).
    """

    def __init__(
        self,
        python: str | Path,
        worker: str,
        dataset: str | Path,
        settings: dict[str, Any],
        log: str | Path,
        timeout_s: float = 3600.0,
    ) -> None:
        script = Path(worker) if Path(worker).is_absolute() else WORKERS / worker
        if not script.exists():
            raise ValueError(f"no peer worker {worker!r} in {WORKERS}")
        if not Path(python).exists():
            raise FileNotFoundError(
                f"no python at {python}: build the peer's environment first "
                "(loopfit peers --install NAME)"
            )
        self.log_path = Path(log)
        self._log = open(self.log_path, "w")  # noqa: SIM115 - closed in close()
        env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
        started = time.perf_counter()
        self._process = subprocess.Popen(
            [str(python), str(script), str(dataset), json.dumps(settings)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            env=env,
        )
        self.info: dict[str, Any] = self._read_report(timeout_s, f"{worker} failed to fit")
        self.wall_s = time.perf_counter() - started

    def _read_report(self, timeout_s: float, failure: str) -> dict[str, Any]:
        """The worker's JSON line after a fit; a worker that died instead raises with its log."""
        line = self._read_line(timeout_s)
        try:
            return json.loads(line)
        except json.JSONDecodeError:
            self.close()
            raise RuntimeError(
                f"peer worker {failure} (exit {self._process.returncode}); its log "
                f"{self.log_path}:\n{self.log_path.read_text()[-3000:]}"
            ) from None

    def _read_line(self, timeout_s: float) -> str:
        import selectors

        selector = selectors.DefaultSelector()
        selector.register(self._process.stdout, selectors.EVENT_READ)
        if not selector.select(timeout_s):
            self._process.kill()
            raise TimeoutError(f"peer worker did not finish fitting within {timeout_s:.0f} s")
        return self._process.stdout.readline().decode()

    def refit(self, dataset: str | Path, timeout_s: float = 3600.0) -> dict[str, Any]:
        """Fit again from scratch on the dataset at ``dataset``; returns the worker's report."""
        path = str(Path(dataset).resolve()).encode()
        self._process.stdin.write(struct.pack("<qq", -1, len(path)) + path)
        self._process.stdin.flush()
        self.info = self._read_report(timeout_s, "failed to refit")
        return self.info

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        obs = np.ascontiguousarray(observations, dtype=np.float64)
        if obs.ndim != 2:
            raise ValueError(f"observations must be (B, n), got shape {obs.shape}")
        header = struct.pack("<qq", *obs.shape)
        self._process.stdin.write(header + obs.tobytes())
        self._process.stdin.flush()
        raw = self._process.stdout.read(8 * len(obs))
        if len(raw) != 8 * len(obs):
            raise RuntimeError(
                f"peer worker stopped answering (exit {self._process.poll()}); "
                f"log {self.log_path}:\n{self.log_path.read_text()[-2000:]}"
            )
        return np.frombuffer(raw, dtype="<i8").astype(np.int64)

    def close(self) -> None:
        if self._process.poll() is None:
            try:
                self._process.stdin.write(struct.pack("<qq", 0, 0))
                self._process.stdin.flush()
                self._process.wait(timeout=30)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                self._process.kill()
        self._log.close()

    def __enter__(self) -> PeerPolicy:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class PeerController(DiscreteController):
    """A :class:`PeerPolicy` over a task's discrete actions, as a loopfit controller."""

    def __init__(self, policy: PeerPolicy, actions: np.ndarray) -> None:
        super().__init__(actions)
        self.policy = policy

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        index = self.policy.act_index(observations)
        if index.min(initial=0) < 0 or index.max(initial=0) >= len(self.actions):
            raise RuntimeError(
                f"peer answered action indices outside [0, {len(self.actions)}): "
                f"{np.unique(index)[:10]}"
            )
        return index
