"""The closed loop: a task's plant under a controller, B episodes at once.

Every cycle advances all still-running episodes together: observe, act, integrate, then classify
each successor as failure (S-), goal, goal-terminal (TG) or time-limit truncation. Episodes that
end drop out of the batch, so a batch of mostly failing policies costs little.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np

from loopfit.control.base import Controller, DiscreteController
from loopfit.data.transitions import Transitions
from loopfit.progress import track
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class EpisodeStats:
    """Per-episode outcome of a batch of B episodes (all arrays of shape (B,))."""

    length: np.ndarray  # control cycles run
    failed: np.ndarray  # ended in S-
    goal_terminal: np.ndarray  # ended by reaching S+ under TG
    truncated: np.ndarray  # ran into the time limit
    touched_goal: np.ndarray  # some visited state lay in S+
    ended_in_goal: np.ndarray  # final state in S+ and not failed
    cycles_outside_goal: np.ndarray  # visited states s_0 .. s_{T-1} outside S+
    total_cost: np.ndarray  # sum of immediate costs (without the failure's terminal cost)

    def __len__(self) -> int:
        return len(self.length)

    def __getitem__(self, index: slice | np.ndarray) -> EpisodeStats:
        """The statistics of the episodes ``index`` selects (a slice: views, no copies)."""
        return EpisodeStats(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


@dataclass(frozen=True)
class Trajectories:
    """States (B, T+1, n) and inputs (B, T, m) per episode, NaN after an episode ended."""

    states: np.ndarray
    actions: np.ndarray
    lengths: np.ndarray
    dt_s: float

    @property
    def time_s(self) -> np.ndarray:
        return np.arange(self.states.shape[1]) * self.dt_s


@dataclass(frozen=True)
class Step:
    """One control cycle of the B' still-running episodes, as an online learner sees it.

    ``observation`` is what the controller acted on (with the task's observation noise, if
    any); ``next_observation`` is the noise-free observation of the successor (the next cycle
    draws fresh noise). ``failure`` (S-, terminal with target C-), ``terminal`` (failure, or
    goal under TG) and ``truncated`` (time limit: bootstrap through it) are kept apart as
    everywhere in loopfit. ``action_index`` is ``None`` when the inputs are not from the
    task's action set.
    """

    episode: np.ndarray  # (B',) episode ids
    time: int  # cycle index within the episodes
    observation: np.ndarray  # (B', d)
    action: np.ndarray  # (B', m) inputs applied (before input noise)
    action_index: np.ndarray | None  # (B',) index into task.actions, or None
    cost: np.ndarray  # (B',)
    next_observation: np.ndarray  # (B', d)
    failure: np.ndarray  # (B',)
    terminal: np.ndarray  # (B',)
    truncated: np.ndarray  # (B',)


@dataclass(frozen=True)
class Rollout:
    """What a batch of closed-loop episodes returns."""

    stats: EpisodeStats
    transitions: Transitions | None
    trajectories: Trajectories | None


def run_episodes(
    task: Task,
    controller: Controller,
    starts: np.ndarray,
    max_cycles: int,
    *,
    record_transitions: bool = True,
    record_trajectories: bool = False,
    first_episode_id: int = 0,
    stop_on_failure: bool = False,
    rng: np.random.Generator | Sequence[np.random.Generator] | None = None,
    groups: Sequence[int] | None = None,
    on_step: Callable[[Step], None] | None = None,
    progress: str | None = None,
) -> Rollout:
    """Run ``len(starts)`` episodes of at most ``max_cycles`` cycles each, batched.

    Parameters
    ----------
    task, controller
        What to control and how.
    starts
        Start states, shape (B, n).
    max_cycles
        Time limit; an episode that reaches it is *truncated*, not terminal.
    record_transitions, record_trajectories
        What to keep beside the per-episode statistics.
    first_episode_id
        Episode id of ``starts[0]``; the others follow consecutively.
    stop_on_failure
        Stop the whole batch (each group, with ``groups``) at its first failure (evaluation
        that only asks whether a policy succeeds); statistics then describe the cycles run so
        far.
    rng
        Source of the task's noise and exogenous changes (``task.stochastic``); ``None``
        seeds one from ``task.test_seed``, so an unseeded run is still reproducible. With
        ``groups``: one Generator per group (or ``None``: each seeded from ``task.test_seed``).
    groups
        Sizes of consecutive blocks of ``starts`` that are independent runs, e.g. K policies'
        test sets under a :class:`~loopfit.control.base.StackedController`. Each group stops at
        its own first failure (its rows drop out, the others go on) and draws the task's noise
        from its own Generator, on its own rows: every group gets the episodes it would get in
        a run of its own. ``None``: one group of all ``len(starts)`` episodes.
    on_step
        Called after every cycle with its :class:`Step` (how online learners learn while they
        act), before the next observation is taken.
    progress
        Label of a progress bar over the cycles, shown only inside an active
        :func:`loopfit.progress.progress_display` (the command line's).

    Raises
    ------
    FloatingPointError
        When a state or cost becomes NaN or infinite, naming the episode and the cycle.
    """
    plant = task.plant
    x = np.array(starts, dtype=np.float64, copy=True)
    if x.ndim != 2 or x.shape[1] != plant.state_dim:
        raise ValueError(
            f"start states must have shape (B, {plant.state_dim}) "
            f"({', '.join(plant.state_names)}), got {np.shape(starts)}"
        )
    if not isinstance(max_cycles, int | np.integer) or max_cycles < 1:
        raise ValueError(f"max_cycles must be an integer >= 1, got {max_cycles!r}")
    if not np.all(np.isfinite(x)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(x), axis=1))[0])
        raise FloatingPointError(f"start state of episode {first_episode_id + bad} is not finite")
    B, n, m = len(x), plant.state_dim, plant.input_dim
    sizes = [B] if groups is None else [int(g) for g in groups]
    if any(g < 0 for g in sizes) or sum(sizes) != B:
        raise ValueError(
            f"groups must be sizes >= 0 that add up to len(starts) = {B}, got {groups}"
        )
    G = len(sizes)
    if rng is None:
        rngs = [np.random.default_rng(task.test_seed) for _ in range(G)]
    elif isinstance(rng, np.random.Generator):
        if G != 1:
            raise ValueError(
                f"with {G} groups give one Generator per group (or None), not a single one"
            )
        rngs = [rng]
    else:
        rngs = list(rng)
        if len(rngs) != G:
            raise ValueError(f"need one Generator per group: {G}, got {len(rngs)}")
    group = np.repeat(np.arange(G), sizes)  # group of every episode

    length = np.zeros(B, np.int64)
    failed = np.zeros(B, bool)
    goal_terminal = np.zeros(B, bool)
    truncated = np.zeros(B, bool)
    touched = np.zeros(B, bool)
    outside = np.zeros(B, np.int64)
    total_cost = np.zeros(B)
    final_in_goal = np.zeros(B, bool)

    discrete = isinstance(controller, DiscreteController)
    same_actions = discrete and np.array_equal(controller.actions, task.actions)
    parts: list[dict[str, np.ndarray]] = []
    if record_trajectories:
        traj_x = np.full((B, max_cycles + 1, n), np.nan)
        traj_u = np.full((B, max_cycles, m), np.nan)
        traj_x[:, 0] = x

    noisy = G > 1 and task.stochastic
    controller.reset(B)
    ids = np.arange(B)
    in_goal = task.is_goal(x)
    for t in track(range(max_cycles), progress):
        if len(ids) == 0:
            break
        if noisy:
            bounds = np.searchsorted(group[ids], np.arange(G + 1))  # rows of each group
        if task.exogenous is not None:
            x = (
                _per_group(lambda y, r, t=t: task.exogenous(y, t, r), x, rngs, bounds)
                if noisy
                else task.exogenous(x, t, rngs[0])
            )
        obs = task.observation(x)
        if task.observation_noise is not None:
            obs = (
                _per_group(task.observation_noise, obs, rngs, bounds)
                if noisy
                else task.observation_noise(obs, rngs[0])
            )
        if same_actions:
            a_index = controller.act_index(obs)  # type: ignore[union-attr]
            u = task.actions[a_index]
        else:
            u = np.asarray(controller.act(obs), dtype=np.float64).reshape(len(ids), -1)
            if u.shape != (len(ids), m):
                raise ValueError(
                    f"controller returned inputs of shape {u.shape}, expected ({len(ids)}, {m})"
                )
            a_index = task.action_index(u) if record_transitions or on_step is not None else None
        if task.input_noise is None:
            applied = u
        elif noisy:
            applied = _per_group(task.input_noise, u, rngs, bounds)
        else:
            applied = task.input_noise(u, rngs[0])
        x_next = plant.step(x, applied)
        outcome = task.outcome(x, u, x_next)
        cost = outcome.cost
        if not (np.isfinite(x_next).all() and np.isfinite(cost).all()):
            finite = np.all(np.isfinite(x_next), axis=1) & np.isfinite(cost)
            bad = int(np.flatnonzero(~finite)[0])
            raise FloatingPointError(
                f"episode {first_episode_id + int(ids[bad])}, cycle {t}: the state or cost became "
                f"non-finite (state {x[bad].tolist()}, input {u[bad].tolist()} -> "
                f"{x_next[bad].tolist()}, cost {cost[bad]})"
            )
        fail, goal_next, terminal = outcome.failure, outcome.goal, outcome.terminal
        trunc = ~terminal & (t + 1 == max_cycles)
        if on_step is not None:
            on_step(
                Step(
                    episode=ids + first_episode_id,
                    time=t,
                    observation=obs,
                    action=u,
                    action_index=a_index,
                    cost=cost,
                    next_observation=task.observation(x_next),
                    failure=fail,
                    terminal=terminal,
                    truncated=trunc,
                )
            )

        if len(ids) == B:  # no episode has ended yet: whole arrays, no gather and scatter
            outside += ~in_goal
            touched |= in_goal | goal_next
            total_cost += cost
            length += 1
        else:
            outside[ids] += ~in_goal
            touched[ids] |= in_goal | goal_next
            total_cost[ids] += cost
            length[ids] += 1
        if record_transitions:
            parts.append(
                dict(
                    state=x,
                    action=u,
                    action_index=a_index,
                    next_state=x_next,
                    cost=cost,
                    failure=fail,
                    goal=goal_next,
                    terminal=terminal,
                    truncated=trunc,
                    episode=ids + first_episode_id,
                    time=np.full(len(ids), t, np.int64),
                )
            )
        if record_trajectories:
            traj_x[ids, t + 1] = x_next
            traj_u[ids, t] = u

        ended = terminal | trunc
        if ended.any():
            e = ids[ended]
            failed[e] = fail[ended]
            goal_terminal[e] = terminal[ended] & ~fail[ended]
            truncated[e] = trunc[ended]
            final_in_goal[e] = goal_next[ended] & ~fail[ended]
            keep = ~ended
            if stop_on_failure and fail.any():
                if G == 1:
                    break
                stopped = np.zeros(G, bool)
                stopped[group[ids[fail]]] = True  # these groups end here, all their rows
                keep &= ~stopped[group[ids]]
            ids, x, in_goal = ids[keep], x_next[keep], goal_next[keep]
            controller.select(keep)
        else:
            x, in_goal = x_next, goal_next

    stats = EpisodeStats(
        length=length,
        failed=failed,
        goal_terminal=goal_terminal,
        truncated=truncated,
        touched_goal=touched,
        ended_in_goal=final_in_goal,
        cycles_outside_goal=outside,
        total_cost=total_cost,
    )
    transitions = None
    if record_transitions:
        transitions = _join_sorted(parts) if parts else Transitions.empty(n, m)
    trajectories = None
    if record_trajectories:
        trajectories = Trajectories(traj_x, traj_u, length, plant.dt_s)
    return Rollout(stats, transitions, trajectories)


def split_rollout(
    rollout: Rollout, sizes: Sequence[int], first_episode_ids: Sequence[int]
) -> list[Rollout]:
    """The rollout of one batch of consecutive independent groups (``run_episodes`` with
    ``groups=sizes`` and ``first_episode_id=0``) as one rollout per group, group g's
    episodes renumbered from ``first_episode_ids[g]``: what each group's run of its own
    returns."""
    if len(sizes) != len(first_episode_ids) or sum(sizes) != len(rollout.stats):
        raise ValueError(
            f"split_rollout needs one first episode id per group and group sizes adding up to "
            f"the {len(rollout.stats)} episodes, got sizes {list(sizes)} and ids "
            f"{list(first_episode_ids)}"
        )
    ends = np.cumsum(sizes)
    starts = ends - np.asarray(sizes, np.int64)
    data = rollout.transitions
    cuts = None if data is None else np.searchsorted(data.episode, np.append(starts, ends[-1:]))
    out = []
    for g, (lo, hi) in enumerate(zip(starts, ends, strict=True)):
        transitions = None
        if data is not None:
            part = data.select(slice(cuts[g], cuts[g + 1]))
            shift = int(first_episode_ids[g]) - int(lo)
            transitions = dataclasses.replace(part, episode=part.episode + shift)
        trajectories = None
        if rollout.trajectories is not None:
            t = rollout.trajectories
            trajectories = Trajectories(t.states[lo:hi], t.actions[lo:hi], t.lengths[lo:hi], t.dt_s)
        out.append(Rollout(rollout.stats[lo:hi], transitions, trajectories))
    return out


def _per_group(
    f: Callable[[np.ndarray, np.random.Generator], np.ndarray],
    a: np.ndarray,
    rngs: list[np.random.Generator],
    bounds: np.ndarray,
) -> np.ndarray:
    """``f`` on each group's rows ``a[bounds[g]:bounds[g + 1]]`` with that group's Generator,
    rejoined; groups without rows draw nothing (as a run of their own that has ended)."""
    parts = [
        f(a[lo:hi], r) for lo, hi, r in zip(bounds[:-1], bounds[1:], rngs, strict=True) if hi > lo
    ]
    return np.concatenate(parts)


def _join_sorted(parts: list[dict[str, np.ndarray]]) -> Transitions:
    """Join per-cycle columns and order them by (episode, time)."""
    columns = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    order = np.lexsort((columns["time"], columns["episode"]))
    return Transitions(**{k: v[order] for k, v in columns.items()})
