"""Any Gymnasium environment as a loopfit task, so NFQ and the baselines run on it unchanged.

A Gymnasium environment is a stateful simulator, not a pure plant. :class:`GymPlant` makes it one
by setting the environment's state before every step and reading it back: classic control
(``unwrapped.state``: CartPole, MountainCar, Acrobot, Pendulum), toy text (``unwrapped.s``:
Taxi) and MuJoCo (``set_state(qpos, qvel)``). The plant state of a row is laid out as

    [environment state (n_s) | observation (n_o) | reward of the step into it | terminated]

so that the task's cost, failure and goal are functions of stored transitions like every other
task's (a dataset of a Gymnasium task can be relabelled and reused), and the batched closed loop
runs on it (one environment call per row; Gymnasium environments do not step batches).

The reward becomes a cost (``RewardCost``: ``cost = offset - scale * reward``, floored), or a
user-given cost on the observations replaces it (``observation_cost``). ``terminated`` means
failure (CartPole, InvertedPendulum) or reaching the goal (MountainCar, Acrobot, Taxi: TG),
as the ``terminated_is`` argument says.

Limits: stochastic environments (Taxi with ``is_rainy``) draw from the environment's own
generator, seeded once per plant, not from the loop's; ``linearize`` and ``derivatives`` do not
exist for a simulator whose equations loopfit does not see.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium
import numpy as np
from gymnasium import spaces

from loopfit.plants.base import Integrator, Plant, Variable
from loopfit.tasks.base import Task
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import register_task

ObservationCostFn = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def taxi_env_id() -> str:
    """``Taxi-v4`` from Gymnasium 1.3 on, ``Taxi-v3`` before (the environment was renamed)."""
    return "Taxi-v4" if "Taxi-v4" in gymnasium.envs.registry else "Taxi-v3"


class _StateAccess:
    """Reads and writes the state of one unwrapped environment as a float vector."""

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        self.env = env
        if hasattr(env, "set_state") and hasattr(env, "data"):
            self.kind = "mujoco"
            self.n = int(env.data.qpos.size + env.data.qvel.size)  # type: ignore[attr-defined]
        elif hasattr(env, "s") and isinstance(env.observation_space, spaces.Discrete):
            self.kind, self.n = "toy_text", 1
        elif getattr(env, "state", None) is not None:
            self.kind, self.n = "classic", int(np.asarray(env.state).size)  # type: ignore[attr-defined]
        else:
            raise TypeError(
                f"cannot read the state of {env}: loopfit supports environments with "
                "unwrapped.state (classic control), unwrapped.s (toy text) or set_state "
                "(MuJoCo)"
            )

    def get(self) -> np.ndarray:
        env: Any = self.env
        if self.kind == "mujoco":
            return np.concatenate([env.data.qpos, env.data.qvel]).astype(np.float64)
        if self.kind == "toy_text":
            return np.array([float(env.s)])
        return np.asarray(env.state, dtype=np.float64).ravel()

    def set(self, state: np.ndarray) -> None:
        env: Any = self.env
        if self.kind == "mujoco":
            nq = env.data.qpos.size
            env.set_state(state[:nq], state[nq:])
        elif self.kind == "toy_text":
            env.s = int(np.rint(state[0]))
        else:
            env.state = np.array(state, dtype=np.float64)
            if hasattr(env, "steps_beyond_terminated"):
                env.steps_beyond_terminated = None  # CartPole warns when stepped after the end


def _observation_size(space: spaces.Space[Any]) -> int:
    if isinstance(space, spaces.Discrete):
        return 1
    if isinstance(space, spaces.Box):
        return int(np.prod(space.shape))
    raise TypeError(f"observation space {space} is not supported; valid: Box, Discrete")


class GymPlant(Plant):
    """A Gymnasium environment stepped row by row from given states (see module doc)."""

    def __init__(self, env_id: str, seed: int = 0, **make_kwargs: Any) -> None:
        self.env_id = env_id
        try:
            self.env = gymnasium.make(env_id, **make_kwargs).unwrapped
        except gymnasium.error.Error as error:
            raise ValueError(f"cannot make Gymnasium environment {env_id!r}: {error}") from error
        self.max_episode_steps = gymnasium.spec(env_id).max_episode_steps
        self.env.reset(seed=seed)
        self.access = _StateAccess(self.env)
        self.obs_space = self.env.observation_space
        self.action_space = self.env.action_space
        self.n_state = self.access.n
        self.n_obs = _observation_size(self.obs_space)
        self.name = f"gym:{env_id}"
        self.state_variables = (
            *(Variable(f"s{i}", "", "environment state") for i in range(self.n_state)),
            *(Variable(f"o{i}", "", "observation") for i in range(self.n_obs)),
            Variable("reward", "", "reward of the step into this state"),
            Variable("terminated", "", "1 when the environment reported terminated"),
        )
        m = 1 if isinstance(self.action_space, spaces.Discrete) else self.action_space.shape[0]
        self.input_variables = tuple(Variable(f"a{j}", "", "environment action") for j in range(m))
        dt = float(getattr(self.env, "dt", getattr(self.env, "tau", 1.0)))
        super().__init__(None, dt, Integrator("euler", 1))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        raise TypeError(
            "a Gymnasium environment has no continuous-time derivatives; use GymPlant.step"
        )

    def linearize(
        self, x0: np.ndarray, u0: np.ndarray, eps: float = 1e-6
    ) -> tuple[np.ndarray, np.ndarray]:
        raise TypeError(f"{self.name} is a black-box simulator and cannot be linearised")

    def _action(self, u: np.ndarray) -> Any:
        if isinstance(self.action_space, spaces.Discrete):
            return int(np.rint(u[0]))
        return u.astype(self.action_space.dtype)

    def _row(self, obs: Any, reward: float, terminated: bool) -> np.ndarray:
        return np.concatenate(
            [self.access.get(), np.asarray(obs, dtype=np.float64).ravel(), [reward, terminated]]
        )

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = self.check_batch(x, u)
        out = np.empty_like(x)
        for i in range(len(x)):
            self.access.set(x[i, : self.n_state])
            obs, reward, terminated, _, _ = self.env.step(self._action(u[i]))
            out[i] = self._row(obs, float(reward), bool(terminated))
        return out

    def reset_states(self, rng: np.random.Generator, n: int, test: bool = False) -> np.ndarray:
        """n start states from the environment's own reset, seeded from ``rng``.

        Training and test starts come from the same reset distribution (``test`` is ignored).
        """
        rows = []
        for seed in rng.integers(0, 2**31 - 1, size=n):
            obs, _ = self.env.reset(seed=int(seed))
            rows.append(self._row(obs, 0.0, False))
        return np.array(rows).reshape(n, self.state_dim)


@dataclass(frozen=True)
class RewardCost:
    """cost = offset - scale * reward of the step into s', floored at ``floor`` if given."""

    reward_index: int
    scale: float = 1.0
    offset: float = 0.0
    floor: float | None = None

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        cost = self.offset - self.scale * next_state[:, self.reward_index]
        return cost if self.floor is None else np.maximum(cost, self.floor)


@dataclass(frozen=True)
class _ObservationCost:
    fn: ObservationCostFn
    observe: Callable[[np.ndarray], np.ndarray]

    def __call__(
        self, state: np.ndarray, action: np.ndarray, next_state: np.ndarray, goal: Box | None
    ) -> np.ndarray:
        return np.asarray(self.fn(self.observe(state), action, self.observe(next_state)))


@dataclass(frozen=True)
class _GymObservation:
    """The observation columns of a GymPlant state; one-hot for a Discrete observation space."""

    start: int
    size: int
    n_discrete: int | None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        obs = x[:, self.start : self.start + self.size]
        if self.n_discrete is None:
            return obs
        out = np.zeros((len(obs), self.n_discrete))
        out[np.arange(len(obs)), np.rint(obs[:, 0]).astype(np.int64)] = 1.0
        return out


def task_from_gym(
    env_id: str,
    *,
    name: str | None = None,
    terminated_is: Literal["failure", "goal"] = "failure",
    reward_scale: float = 1.0,
    reward_offset: float = 0.0,
    cost_floor: float | None = None,
    observation_cost: ObservationCostFn | None = None,
    actions: np.ndarray | None = None,
    gamma: float = 0.99,
    max_episode_steps: int | None = None,
    n_test_starts: int = 100,
    seed: int = 0,
    **make_kwargs: Any,
) -> Task:
    """A loopfit task around Gymnasium environment ``env_id`` (see module doc).

    ``actions`` is the discrete action set for a continuous action space (default: its low,
    zero if inside, and high per dimension); a Discrete space's actions are its indices.
    ``observation_cost(obs, action, next_obs) -> (B,)`` replaces the reward-derived cost.
    """
    if terminated_is not in ("failure", "goal"):
        raise ValueError(f"terminated_is must be 'failure' or 'goal', got {terminated_is!r}")
    plant = GymPlant(env_id, seed=seed, **make_kwargs)
    n = plant.state_dim
    term = n - 1
    space = plant.action_space
    if isinstance(space, spaces.Discrete):
        action_set = np.arange(space.n, dtype=np.float64)[:, None]
        if actions is not None:
            raise ValueError(f"{env_id} has a Discrete action space; do not pass actions")
        input_bounds = Box((0.0,), (float(space.n - 1),))
    else:
        low, high = space.low.astype(np.float64), space.high.astype(np.float64)
        if actions is None:
            levels = [low, np.clip(np.zeros_like(low), low, high), high]
            action_set = np.unique(np.array(levels), axis=0)
        else:
            action_set = np.asarray(actions, dtype=np.float64).reshape(-1, len(low))
        input_bounds = Box(tuple(low), tuple(high))
    observe = _GymObservation(
        plant.n_state,
        plant.n_obs,
        int(plant.obs_space.n) if isinstance(plant.obs_space, spaces.Discrete) else None,
    )
    flag_clear = [(-np.inf, np.inf)] * (n - 1) + [(-0.5, 0.5)]
    flag_set = [(-np.inf, np.inf)] * (n - 1) + [(0.5, 1.5)]
    unbounded = Box((-np.inf,) * n, (np.inf,) * n)

    def _box(bounds: list[tuple[float, float]]) -> Box:
        return Box(tuple(b[0] for b in bounds), tuple(b[1] for b in bounds))

    cost: Any = RewardCost(term - 1, reward_scale, reward_offset, cost_floor)
    if observation_cost is not None:
        cost = _ObservationCost(observation_cost, observe)
    steps = max_episode_steps or plant.max_episode_steps or 200
    return Task(
        name=name or f"gym/{env_id}",
        description=f"Gymnasium {env_id} as a loopfit task",
        plant=plant,
        actions=action_set,
        train_starts=unbounded,
        test_starts=unbounded,
        working=_box(flag_clear) if terminated_is == "failure" else unbounded,
        goal=_box(flag_set) if terminated_is == "goal" else None,
        terminate_at_goal=terminated_is == "goal",
        train_cycles=steps,
        test_cycles=steps,
        cost=cost,
        gamma=gamma,
        n_test_starts=n_test_starts,
        observe=observe,
        hint_states=np.zeros((0, n)),
        input_bounds=input_bounds,
        start_sampler=plant.reset_states,
    )


# -- the Gymnasium tasks the seeds and peers use, with costs in loopfit's convention ------------


@register_task("gym/CartPole-v1")
def gym_cartpole() -> Task:
    """CartPole-v1: reward 1 per step becomes cost 0; falling is failure (avoidance, C- = 1)."""
    return task_from_gym("CartPole-v1", reward_offset=1.0, gamma=0.95)


@register_task("gym/MountainCar-v0")
def gym_mountaincar() -> Task:
    """MountainCar-v0: reward -1 per step becomes cost 0.01; reaching the flag is the goal (TG)."""
    return task_from_gym("MountainCar-v0", terminated_is="goal", reward_scale=0.01)


@register_task("gym/Acrobot-v1")
def gym_acrobot() -> Task:
    """Acrobot-v1: reward -1 per step becomes cost 0.01; swinging the tip up is the goal (TG)."""
    return task_from_gym("Acrobot-v1", terminated_is="goal", reward_scale=0.01)


@register_task("gym/Pendulum-v1")
def gym_pendulum() -> Task:
    """Pendulum-v1: cost = -reward / 16.27 in [0, 1] (16.27 is the largest possible -reward)."""
    worst = np.pi**2 + 0.1 * 8.0**2 + 0.001 * 2.0**2
    return task_from_gym("Pendulum-v1", reward_scale=1.0 / worst, gamma=0.98)


@register_task("gym/Taxi")
def gym_taxi() -> Task:
    """Taxi (v3, v4 from Gymnasium 1.3): cost 0.01 per step, 0.1 per illegal move, 0 at drop-off.

    The reward is -1 per step, -10 for an illegal pick-up or drop-off, +20 for the drop-off that
    ends the episode (the goal, TG). Observations are one-hot over the 500 states.
    """
    return task_from_gym(
        taxi_env_id(), name="gym/Taxi", terminated_is="goal", reward_scale=0.01, cost_floor=0.0
    )


@register_task("gym/InvertedPendulum-v5")
def gym_inverted_pendulum() -> Task:
    """MuJoCo InvertedPendulum-v5 (needs the mujoco extra): reward 1 per step becomes cost 0."""
    return task_from_gym("InvertedPendulum-v5", reward_offset=1.0, actions=[[-3.0], [0.0], [3.0]])


@register_task("gym/InvertedDoublePendulum-v5")
def gym_inverted_double_pendulum() -> Task:
    """MuJoCo InvertedDoublePendulum-v5 (mujoco extra): cost = (10 - reward) / 10, in [0, 1]."""
    return task_from_gym(
        "InvertedDoublePendulum-v5",
        reward_scale=0.1,
        reward_offset=1.0,
        cost_floor=0.0,
        actions=[[-1.0], [0.0], [1.0]],
    )
