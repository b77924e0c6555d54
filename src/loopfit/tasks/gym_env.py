"""Every loopfit task as a ``gymnasium.Env`` and a natively batched ``gymnasium.vector.VectorEnv``.

The boundary between loopfit's costs and Gymnasium's rewards (DESIGN.md conventions):

* ``reward = -cost`` for every transition; a failure (s' in S-) also pays the task's terminal
  failure cost C- (``reward = -(cost + failure_cost)``), which loopfit's learners see as the
  failure target, so both worlds optimise the same objective;
* ``terminated`` is True on failure and, under TG, on reaching the goal; ``truncated`` is True
  at the time limit (``max_episode_steps``, the task's training episode length by default);
* ``info`` holds the plant ``state``, the ``cost``, and the ``failure`` and ``goal`` flags.

Observations are what the task lets the controller see (``Task.observation``, with its noise),
as float64. Actions are indices into the task's discrete action set (``Discrete(K)``), or with
``continuous=True`` plant inputs in ``Task.input_bounds`` (clipped).

Rendering: ``render_mode="rgb_array"`` makes ``render()`` return a picture of the plant, an
(H, W, 3) uint8 array drawn by :func:`loopfit.tasks.picture.render_frame`, for the tasks
whose profile has a picture (cart-pole, double cart-pole, pole, pendulum, mountain car,
quadrotor); ``metadata["render_fps"]`` is the task's real-time rate 1 / dt. The vector
environment's ``render()`` returns a tuple of one frame per sub-environment (Gymnasium 1.x).

Each task is registered as ``loopfit/<Name>-v0`` with ``<Name>`` the task name in CamelCase
(``cartpole-regulator`` -> ``loopfit/CartpoleRegulator-v0``), with a vector entry point, so
``gymnasium.make("loopfit/CartpoleRegulator-v0")`` and
``gymnasium.make_vec("loopfit/CartpoleRegulator-v0", num_envs=64)`` work once ``loopfit`` is
imported (``gymnasium.make("loopfit:loopfit/CartpoleRegulator-v0")`` imports it for you).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from loopfit.tasks.base import Task
from loopfit.tasks.picture import has_picture, render_frame
from loopfit.tasks.registry import make_task, task_names

ENV_NAMESPACE = "loopfit"


def env_id(task_name: str) -> str:
    """Gymnasium id of a task: ``cartpole-regulator`` -> ``loopfit/CartpoleRegulator-v0``."""
    camel = "".join(part[:1].upper() + part[1:] for part in task_name.replace("_", "-").split("-"))
    return f"{ENV_NAMESPACE}/{camel}-v0"


def _resolve(task: Task | str) -> Task:
    return make_task(task) if isinstance(task, str) else task


def _spaces(task: Task, continuous: bool) -> tuple[spaces.Box, spaces.Space[Any]]:
    obs = task.observation(task.test_start_states(1, seed=0))
    # unbounded: the state that ends an episode by failure lies outside the working set
    observation_space = spaces.Box(-np.inf, np.inf, shape=(obs.shape[1],), dtype=np.float64)
    if continuous:
        bounds = task.input_bounds
        assert bounds is not None  # set by Task.__post_init__
        action_space: spaces.Space[Any] = spaces.Box(
            np.array(bounds.low), np.array(bounds.high), dtype=np.float64
        )
    else:
        action_space = spaces.Discrete(task.n_actions)
    return observation_space, action_space


RENDER_MODES = ("rgb_array",)


def _render_fps(task: Task) -> float:
    """Real-time frame rate of a task's frames [1/s]: one frame per control cycle."""
    fps = 1.0 / task.plant.dt_s
    return round(fps) if abs(fps - round(fps)) < 1e-6 else fps


def _check_render_mode(task: Task, render_mode: str | None) -> None:
    """Raise ValueError unless ``render_mode`` is None or a mode this task can render."""
    if render_mode is None:
        return
    if render_mode not in RENDER_MODES:
        raise ValueError(
            f"render_mode {render_mode!r} is not supported; valid: {list(RENDER_MODES)}"
        )
    if not has_picture(task):
        raise ValueError(
            f"render_mode {render_mode!r} is not supported for task {task.name!r}: its plant "
            f"{task.plant.name!r} has no picture (the task's profile sets none); valid: none"
        )


def _frame(task: Task, batch: _Batch, row: int) -> np.ndarray:
    u = batch.u[row]
    return render_frame(
        task,
        batch.x[row],
        None if np.isnan(u).any() else u,
        time_s=float(batch.t[row]) * task.plant.dt_s,
    )


class _Batch:
    """The state of B episodes of one task, stepped together (shared by both env classes)."""

    def __init__(self, task: Task, continuous: bool, max_episode_steps: int) -> None:
        self.task, self.continuous, self.max_steps = task, continuous, max_episode_steps
        self.allocate(0)

    def allocate(self, n: int) -> None:
        """Room for ``n`` episodes (states, cycle counters, last inputs; NaN: none yet)."""
        self.x = np.zeros((n, self.task.plant.state_dim))
        self.t = np.zeros(n, np.int64)
        self.u = np.full((n, self.task.plant.input_dim), np.nan)

    def inputs(self, actions: Any) -> np.ndarray:
        task = self.task
        if self.continuous:
            u = np.asarray(actions, dtype=np.float64).reshape(len(self.x), task.plant.input_dim)
            bounds = task.input_bounds
            assert bounds is not None
            return np.clip(u, bounds.low, bounds.high)
        index = np.asarray(actions).reshape(len(self.x))
        if (
            not np.issubdtype(index.dtype, np.integer)
            or ((index < 0) | (index >= task.n_actions)).any()
        ):
            raise ValueError(
                f"{task.name}: actions must be integers in [0, {task.n_actions}), got {actions!r}"
            )
        return task.actions[index]

    def observe(self, rng: np.random.Generator) -> np.ndarray:
        obs = self.task.observation(self.x)
        if self.task.observation_noise is not None:
            obs = self.task.observation_noise(obs, rng)
        return np.asarray(obs, dtype=np.float64)

    def start(self, rows: np.ndarray, starts: np.ndarray, rng: np.random.Generator) -> None:
        x = np.array(starts, dtype=np.float64).reshape(len(rows), self.task.plant.state_dim)
        if self.task.exogenous is not None:
            x = self.task.exogenous(x, 0, rng)
        self.x[rows], self.t[rows], self.u[rows] = x, 0, np.nan

    def apply_exogenous(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Exogenous updates at each row's own cycle index (rows of a vector env differ)."""
        exogenous = self.task.exogenous
        if exogenous is None:
            return x
        for t in np.unique(self.t):
            rows = self.t == t
            x[rows] = exogenous(x[rows], int(t), rng)
        return x

    def step(self, actions: Any, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        task = self.task
        u = self.inputs(actions)
        applied = u if task.input_noise is None else task.input_noise(u, rng)
        x_next = task.plant.step(self.x, applied)
        outcome = task.outcome(self.x, u, x_next)
        self.t += 1
        self.u = np.array(u, dtype=np.float64)
        truncated = ~outcome.terminal & (self.t >= self.max_steps)
        reward = -(outcome.cost + np.where(outcome.failure, task.failure_cost, 0.0))
        self.x = self.apply_exogenous(x_next, rng)
        return reward, outcome.terminal, truncated, outcome


class TaskEnv(gymnasium.Env[np.ndarray, Any]):
    """One episode of a loopfit task at a time, as a Gymnasium environment (see module doc).

    ``reset(options={"state": x0})`` starts from a given plant state instead of a drawn one.
    ``render_mode="rgb_array"`` (tasks whose plant has a picture): ``render()`` returns the
    current state as an (H, W, 3) uint8 image; ``metadata["render_fps"]`` is set per task.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": list(RENDER_MODES), "render_fps": None}

    def __init__(
        self,
        task: Task | str = "cartpole-regulator",
        continuous: bool = False,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.task = _resolve(task)
        _check_render_mode(self.task, render_mode)
        self.metadata = {**type(self).metadata, "render_fps": _render_fps(self.task)}
        self.render_mode = render_mode
        self.observation_space, self.action_space = _spaces(self.task, continuous)
        self._batch = _Batch(self.task, continuous, max_episode_steps or self.task.train_cycles)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        if "state" in options:
            start = np.asarray(options["state"], dtype=np.float64)[None, :]
        else:
            start = self.task.sample_train_starts(self.np_random, 1)
        self._batch.allocate(1)
        self._batch.start(np.array([0]), start, self.np_random)
        return self._batch.observe(self.np_random)[0], {"state": self._batch.x[0].copy()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if len(self._batch.x) == 0:
            raise RuntimeError("call reset() before step()")
        reward, terminated, truncated, outcome = self._batch.step([action], self.np_random)
        info = {
            "state": self._batch.x[0].copy(),
            "cost": float(outcome.cost[0]),
            "failure": bool(outcome.failure[0]),
            "goal": bool(outcome.goal[0]),
        }
        obs = self._batch.observe(self.np_random)[0]
        return obs, float(reward[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self) -> np.ndarray | None:
        """The current state as an RGB image (H, W, 3) under ``render_mode="rgb_array"``.

        Shows the time since the reset and the last input; ``None`` without a render mode.
        """
        if self.render_mode is None:
            return None
        if len(self._batch.x) == 0:
            raise RuntimeError("call reset() before render()")
        return _frame(self.task, self._batch, 0)


class TaskVectorEnv(VectorEnv[np.ndarray, Any, np.ndarray]):
    """``num_envs`` episodes of a task stepped as one batch through the plant (no env copies).

    Autoreset follows Gymnasium 1.x's default ``NEXT_STEP`` mode: the step after an episode ends
    resets that sub-environment and returns its first observation with reward 0.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": list(RENDER_MODES),
        "render_fps": None,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        task: Task | str = "cartpole-regulator",
        num_envs: int = 1,
        continuous: bool = False,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.task = _resolve(task)
        _check_render_mode(self.task, render_mode)
        self.metadata = {**type(self).metadata, "render_fps": _render_fps(self.task)}
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.single_observation_space, self.single_action_space = _spaces(self.task, continuous)
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, num_envs
        )
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, num_envs)
        self._batch = _Batch(self.task, continuous, max_episode_steps or self.task.train_cycles)
        self._needs_reset = np.zeros(num_envs, bool)

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if isinstance(seed, list):
            seed = seed[0]
        super().reset(seed=seed)
        n = self.num_envs
        self._batch.allocate(n)
        self._batch.start(
            np.arange(n), self.task.sample_train_starts(self.np_random, n), self.np_random
        )
        self._needs_reset[:] = False
        return self._batch.observe(self.np_random), {}

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if len(self._batch.x) == 0:
            raise RuntimeError("call reset() before step()")
        restart = self._needs_reset.copy()
        reward, terminated, truncated, outcome = self._batch.step(actions, self.np_random)
        if restart.any():
            rows = np.flatnonzero(restart)
            self._batch.start(
                rows, self.task.sample_train_starts(self.np_random, len(rows)), self.np_random
            )
            reward[rows], terminated[rows], truncated[rows] = 0.0, False, False
        self._needs_reset = terminated | truncated
        info = {"cost": outcome.cost, "failure": outcome.failure & ~restart, "goal": outcome.goal}
        return self._batch.observe(self.np_random), reward, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB image (H, W, 3) per sub-environment under ``render_mode="rgb_array"``.

        A sub-environment whose episode just ended shows its last state until the next step
        resets it. ``None`` without a render mode.
        """
        if self.render_mode is None:
            return None
        if len(self._batch.x) == 0:
            raise RuntimeError("call reset() before render()")
        return tuple(_frame(self.task, self._batch, i) for i in range(self.num_envs))


def make_env(task: str, **kwargs: Any) -> TaskEnv:
    """Gymnasium entry point: ``TaskEnv(task, **kwargs)``."""
    return TaskEnv(task, **kwargs)


def make_vector_env(task: str, num_envs: int = 1, **kwargs: Any) -> TaskVectorEnv:
    """Gymnasium vector entry point: ``TaskVectorEnv(task, num_envs, **kwargs)``."""
    kwargs.pop("vectorization_mode", None)
    kwargs.pop("vector_kwargs", None)
    return TaskVectorEnv(task, num_envs=num_envs, **kwargs)


def register_envs() -> list[str]:
    """Register every loopfit task with Gymnasium (idempotent); returns the ids.

    Tasks that wrap a Gymnasium environment (``gym/...``) are not registered back.
    """
    ids = []
    for name in task_names():
        if name.startswith("gym/"):
            continue
        identifier = env_id(name)
        ids.append(identifier)
        if identifier in gymnasium.envs.registry:
            continue
        gymnasium.register(
            id=identifier,
            entry_point="loopfit.tasks.gym_env:make_env",
            vector_entry_point="loopfit.tasks.gym_env:make_vector_env",
            kwargs={"task": name},
        )
    return ids
