"""The learned value function and policy over two state variables, and policy maps of
finite Markov tasks (Taxi).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

from loopfit.control.base import Controller
from loopfit.learn.nfqca import critic_values
from loopfit.report.figures import (
    FAILURE_STYLE,
    GOAL_STYLE,
    _axis_label,
    _box_outline,
    _controller_label,
    _input_label,
    _state_index,
    _subplots,
    save_figure,
)
from loopfit.tasks.base import Task


# -- value function and policy ----------------------------------------------------------------
@dataclass(frozen=True)
class ValuePolicy:
    """The value function and the policy of a controller at a batch of states.

    value
        V(s) (B,), costs (lower is better), or ``None`` for a controller without one.
    value_label
        How V was obtained (mathtext), e.g. ``$V(s) = \\min_a Q(s, a)$``.
    inputs
        The plant inputs (B, m) the policy chooses.
    action_index
        Index (B,) into ``actions`` of a discrete policy's choice, else ``None``.
    actions
        The discrete action set (K, m) of a discrete policy, else ``None``.
    """

    value: np.ndarray | None
    value_label: str
    inputs: np.ndarray
    action_index: np.ndarray | None
    actions: np.ndarray | None


def _q_function(controller: Any) -> Any:
    """A function observations -> Q (B, K) of a discrete controller or learner, or None."""
    if hasattr(controller, "q_values"):
        return controller.q_values
    if hasattr(controller, "action_values"):  # one-step look-ahead (NFVI, NFPI)
        return controller.action_values
    table, discretiser = (
        getattr(controller, "table", None),
        getattr(controller, "discretiser", None),
    )
    if isinstance(table, np.ndarray) and callable(discretiser):  # TabularPolicy
        return lambda obs: table[discretiser(obs)]
    return None


def value_and_policy(
    task: Task, controller: Any, states: np.ndarray, critic: Any = None
) -> ValuePolicy:
    """V(s) and the policy of ``controller`` at plant ``states`` (B, n), noise-free.

    The states are mapped to observations with ``task.observation`` (never the task's
    observation noise, which the closed loop adds separately). ``controller`` may be

    * a learner with a critic and an actor (NFQCA, DDPG: ``critic`` and ``policy``):
      V(s) = Q(s, pi(s)), the policy pi(s) continuous;
    * a controller or learner with Q values over the discrete actions (NFQ's
      ``GreedyQController``, tabular ``TabularPolicy`` or learner, ``RBFQController``, the
      look-ahead controller of NFVI/NFPI): V(s) = min_a Q(s, a), the greedy action;
    * any other controller: its inputs, no value function (unless ``critic``, a Q(o, u)
      network such as NFQCA's ``critic``, is given: then V(s) = Q(s, u(s)));
    * any other learner: its greedy ``controller()``.
    """
    states = np.asarray(states, dtype=np.float64)
    obs = task.observation(states)
    if (
        critic is None
        and hasattr(controller, "critic")
        and callable(getattr(controller, "policy", None))
    ):
        critic, inputs = controller.critic, np.asarray(controller.policy(obs), dtype=np.float64)
        return ValuePolicy(
            _critic_value(critic, obs, inputs), r"$V(s) = Q(s, \pi(s))$", inputs, None, None
        )
    q = _q_function(controller)
    if q is not None:
        values = np.asarray(q(obs), dtype=np.float64)
        actions = np.asarray(getattr(controller, "actions", task.actions), dtype=np.float64)
        if values.shape != (len(states), len(actions)):
            raise ValueError(
                f"{type(controller).__name__} gave Q values of shape {values.shape}, "
                f"expected ({len(states)}, {len(actions)})"
            )
        index = values.argmin(axis=1)
        inputs = actions[index]
        if critic is not None:
            return ValuePolicy(
                _critic_value(critic, obs, inputs), r"$V(s) = Q(s, u(s))$", inputs, index, actions
            )
        return ValuePolicy(values.min(axis=1), r"$V(s) = \min_a Q(s, a)$", inputs, index, actions)
    if isinstance(controller, Controller) or callable(getattr(controller, "act", None)):
        controller.reset(len(states))
        inputs = np.asarray(controller.act(obs), dtype=np.float64).reshape(len(states), -1)
        index = actions = None
        if callable(getattr(controller, "act_index", None)) and hasattr(controller, "actions"):
            actions = np.asarray(controller.actions, dtype=np.float64)
            index = np.asarray(controller.act_index(obs), dtype=np.int64)
        value = None if critic is None else _critic_value(critic, obs, inputs)
        return ValuePolicy(value, r"$V(s) = Q(s, u(s))$", inputs, index, actions)
    if callable(getattr(controller, "controller", None)):
        return value_and_policy(task, controller.controller(), states, critic)
    raise TypeError(
        f"cannot evaluate a {type(controller).__name__}: give a controller (with act) or a "
        "learner (with q_values, or critic and policy, or controller())"
    )


def _critic_value(critic: Any, obs: np.ndarray, inputs: np.ndarray) -> np.ndarray:

    width = obs.shape[1] + inputs.shape[1]
    spec = getattr(critic, "spec", None)
    if spec is not None and spec.inputs != width:
        raise ValueError(
            f"the critic takes {spec.inputs} inputs; observation ({obs.shape[1]}) and "
            f"input ({inputs.shape[1]}) make {width}"
        )
    return critic_values(critic, obs, inputs)


def _grid_bounds(
    task: Task,
    names: tuple[str, str],
    indices: tuple[int, int],
    bounds: Mapping[str, tuple[float, float]] | Sequence[tuple[float, float]] | None,
) -> list[tuple[float, float]]:
    if bounds is None:
        given: dict[str, tuple[float, float]] = {}
    elif isinstance(bounds, Mapping):
        unknown = set(bounds) - set(names)
        if unknown:
            raise ValueError(
                f"bounds name {sorted(unknown)}; the grid spans {names[0]!r} and {names[1]!r}"
            )
        given = dict(bounds)
    else:
        pairs = list(bounds)
        if len(pairs) != 2:
            raise ValueError(f"bounds must be two (low, high) pairs for (x, y), got {bounds!r}")
        given = dict(zip(names, pairs, strict=True))
    out = []
    for name, i in zip(names, indices, strict=True):
        if name in given:
            lo, hi = (float(v) for v in given[name])
        else:
            lo = hi = np.nan
            for box in (task.working, task.train_starts):
                b_lo, b_hi = float(box.low[i]), float(box.high[i])
                if np.isfinite(b_lo) and np.isfinite(b_hi) and b_lo < b_hi:
                    lo, hi = b_lo, b_hi
                    break
            if not np.isfinite(lo):
                raise ValueError(
                    f"task {task.name!r}: {name!r} is unbounded in the working set and the "
                    f"train-start box; pass bounds={{{name!r}: (low, high)}}"
                )
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds of {name!r} must be finite with low < high, got {lo, hi}")
        out.append((lo, hi))
    return out


def _fixed_state(
    task: Task, fixed: Mapping[str, float] | None, varied: tuple[str, str]
) -> np.ndarray:
    """The values of the state variables the grid does not vary: ``fixed``, else the goal's
    midpoint where it is bounded, else 0."""
    n = task.plant.state_dim
    state = np.zeros(n)
    if task.goal is not None:
        lo, hi = np.asarray(task.goal.low, float), np.asarray(task.goal.high, float)
        bounded = np.isfinite(lo) & np.isfinite(hi)
        state[bounded] = (lo[bounded] + hi[bounded]) / 2
    for name, value in (fixed or {}).items():
        i = _state_index(task, name)
        if name in varied:
            raise ValueError(f"fixed names {name!r}, which the grid varies; leave it out")
        state[i] = float(value)
    return state


def _action_colours(actions: np.ndarray, j: int) -> list[Any]:
    """One colour per action, ordered along input ``j`` (blue: low, red: high)."""
    k = len(actions)
    order = np.argsort(actions[:, j], kind="stable")
    cmap = matplotlib.colormaps["coolwarm"]
    colours: list[Any] = [None] * k
    for rank, a in enumerate(order):
        colours[a] = cmap(0.5 if k == 1 else 0.08 + 0.84 * rank / (k - 1))
    return colours


def _action_text(task: Task, action: np.ndarray) -> str:
    variables = task.plant.input_variables
    if len(action) == 1:
        v = variables[0]
        return f"{v.name} = {action[0]:g}" + (f" {v.unit}" if v.unit else "")
    return "u = (" + ", ".join(f"{a:g}" for a in action) + ")"


def plot_value_map(
    task: Task,
    controller: Any,
    out: str | Path,
    x: str,
    y: str,
    fixed: Mapping[str, float] | None = None,
    resolution: int = 61,
    bounds: Mapping[str, tuple[float, float]] | Sequence[tuple[float, float]] | None = None,
    title: str = "",
    *,
    critic: Any = None,
    input_name: str | None = None,
) -> Path:
    """The value function and the policy over state variables ``x`` and ``y``, side by side.

    Figure 7 of Riedmiller et al. 2009 is the model: the value function V(s) (costs: lower is
    better) as a filled contour with its colour bar, and the greedy policy, over two state variables
    with the others fixed.

    Parameters
    ----------
    task
        The task; states are plant states, mapped to observations with ``task.observation``
        (noise-free: the observation noise is the closed loop's, not the task's map).
    controller
        A controller or learner (see :func:`value_and_policy`): with Q values over the
        discrete actions V(s) = min_a Q(s, a) and the policy panel shows the greedy action's
        input with a discrete colour legend; with a critic and an actor (an NFQCA or DDPG
        learner) V(s) = Q(s, pi(s)) and the panel shows pi(s) continuously; any other
        controller gets the policy panel only, the value panel saying "no value function".
    out
        Path stem or ``.png`` path; ``<stem>.png`` and ``<stem>.svg`` are written.
    x, y
        Names of the plant state variables along the horizontal and vertical axis.
    fixed
        Values of the other state variables; default: the goal's midpoint where the goal is
        bounded in that variable, else 0.
    resolution
        Grid points per axis.
    bounds
        ``{x: (low, high), y: (low, high)}`` (either may be left out) or ``((low, high),
        (low, high))``; default: the working set where it is finite, else the train-start box.
    title
        The title; default: the task and the controller.
    critic
        A Q(o, u) network (an NFQCA or DDPG ``critic``) valuing the controller's inputs:
        V(s) = Q(s, u(s)), e.g. for an actor's ``PolicyController`` loaded from a run.
    input_name
        The plant input shown in the policy panel (default: the first).

    The goal set is outlined (its projection onto the two variables), the failure set
    (outside the working set, or inside a failure box) at the grid's states is shaded.
    """
    if resolution < 2:
        raise ValueError(f"resolution must be >= 2, got {resolution!r}")
    ix, iy = _state_index(task, x), _state_index(task, y)
    if ix == iy:
        raise ValueError(f"x and y must be two different state variables, got {x!r} twice")
    inputs = [v.name for v in task.plant.input_variables]
    if input_name is not None and input_name not in inputs:
        raise ValueError(f"task {task.name!r} has no input {input_name!r}; valid: {inputs}")
    j = 0 if input_name is None else inputs.index(input_name)
    base = _fixed_state(task, fixed, (x, y))
    (x_lo, x_hi), (y_lo, y_hi) = _grid_bounds(task, (x, y), (ix, iy), bounds)
    gx, gy = np.linspace(x_lo, x_hi, resolution), np.linspace(y_lo, y_hi, resolution)
    XX, YY = np.meshgrid(gx, gy)
    states = np.tile(base, (XX.size, 1))
    states[:, ix], states[:, iy] = XX.ravel(), YY.ravel()
    vp = value_and_policy(task, controller, states, critic)
    failed = task.is_failure(states).reshape(XX.shape)

    fig, (ax_v, ax_p) = _subplots(1, 2, figsize=(12, 5.2), layout="constrained")
    xlim, ylim = (x_lo, x_hi), (y_lo, y_hi)
    if vp.value is not None:
        V = vp.value.reshape(XX.shape)
        lo, hi = float(np.nanmin(V)), float(np.nanmax(V))
        if hi - lo <= 1e-9 * max(1.0, abs(lo)):
            lo, hi = lo - 1e-6 * (1 + abs(lo)), hi + 1e-6 * (1 + abs(hi))
        levels = MaxNLocator(20).tick_values(lo, hi)
        levels = levels[(levels > lo) & (levels < hi)]
        levels = np.unique(np.concatenate([[lo], levels, [hi]]))
        filled = ax_v.contourf(XX, YY, V, levels=levels, cmap="viridis")
        bar = fig.colorbar(filled, ax=ax_v, ticks=MaxNLocator(7))
        bar.set_label(f"{vp.value_label}  [path cost, lower is better]")
        ax_v.set_title("value function")
    else:
        ax_v.text(
            0.5,
            0.5,
            "no value function",
            transform=ax_v.transAxes,
            ha="center",
            va="center",
            fontsize=14,
            color="0.3",
        )
        ax_v.set_title("value function")
    if vp.action_index is not None and vp.actions is not None:
        actions = vp.actions
        colours = _action_colours(actions, j)
        k = len(actions)
        ax_p.pcolormesh(
            gx,
            gy,
            vp.action_index.reshape(XX.shape),
            shading="nearest",
            cmap=ListedColormap(colours),
            norm=BoundaryNorm(np.arange(k + 1) - 0.5, k),
        )
        order = np.argsort(actions[:, j], kind="stable")
        handles = [Patch(color=colours[a], label=_action_text(task, actions[a])) for a in order]
        ax_p.legend(
            handles=handles,
            title="chosen action",
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=9,
        )
        ax_p.set_title("greedy policy")
    else:
        u = vp.inputs[:, j].reshape(XX.shape)
        low = task.input_bounds.low[j] if task.input_bounds is not None else np.nan
        high = task.input_bounds.high[j] if task.input_bounds is not None else np.nan
        ok = np.isfinite(low) and np.isfinite(high) and low < high
        mesh = ax_p.pcolormesh(
            gx,
            gy,
            u,
            shading="nearest",
            cmap="coolwarm",
            vmin=low if ok else None,
            vmax=high if ok else None,
        )
        bar = fig.colorbar(mesh, ax=ax_p)
        bar.set_label(f"policy input {_input_label(task, j)}")
        ax_p.set_title("policy")
    for ax in (ax_v, ax_p):
        if failed.any():
            ax.contourf(
                XX,
                YY,
                failed.astype(float),
                levels=[0.5, 1.5],
                colors=["0.55"],
                alpha=0.45,
                hatches=["//"],
            )
        _box_outline(ax, task.goal, ix, iy, xlim, ylim, **GOAL_STYLE)
        ax.set_xlim(xlim)
        ax.set_ylim(ylim)
        ax.set_xlabel(_axis_label(task, ix))
        ax.set_ylabel(_axis_label(task, iy))
    legend = []
    if task.goal is not None:
        legend.append(Patch(fill=False, label="goal set S+", **GOAL_STYLE))
    if failed.any():
        legend.append(Patch(label="failure set S- (outside the working set)", **FAILURE_STYLE))
    if legend:
        fig.legend(handles=legend, loc="outside lower center", ncols=len(legend), fontsize=9)
    others = [
        f"{name} = {base[i]:.3g}"
        for i, name in enumerate(task.plant.state_names)
        if i not in (ix, iy)
    ]
    heading = title or f"{task.name}: {_controller_label(controller)}"
    if others:
        heading += "\n(other state variables fixed: " + ", ".join(others) + ")"
    fig.suptitle(heading)
    return save_figure(fig, out)


# -- finite Markov tasks ----------------------------------------------------------------------
TAXI_ACTIONS = ("south", "north", "east", "west", "pick up", "drop off")
TAXI_LANDMARKS = ("R", "G", "Y", "B")
_TAXI_COLOURS = ("tab:red", "tab:green", "goldenrod", "tab:blue")


def _toy_text_env(task: Task) -> Any:
    plant = task.plant
    access = getattr(plant, "access", None)
    if getattr(access, "kind", None) != "toy_text" or getattr(plant, "n_state", None) != 1:
        raise ValueError(
            f"task {task.name!r} is not a finite Markov task; plot_policy_map_discrete needs "
            "a Gymnasium toy-text task with a Discrete state (gym/Taxi)"
        )
    return plant.env  # type: ignore[attr-defined]


def _toy_text_states(task: Task, s: np.ndarray) -> np.ndarray:
    """Plant states of a toy-text GymPlant for environment states ``s``: the layout is
    [environment state | observation | reward | terminated], and a toy-text observation is the
    environment state itself."""
    n_state = task.plant.n_state  # type: ignore[attr-defined]
    rows = np.zeros((len(s), task.plant.state_dim))
    rows[:, :n_state] = np.asarray(s, dtype=np.float64)[:, None]
    rows[:, n_state] = s
    return rows


def _discrete_choice(task: Task, vp: ValuePolicy) -> np.ndarray:
    if vp.action_index is not None and (
        vp.actions is None or np.array_equal(vp.actions, task.actions)
    ):
        return vp.action_index
    return task.action_index(np.rint(vp.inputs))


def plot_policy_map_discrete(
    task: Task,
    controller: Any,
    out: str | Path,
    title: str = "",
    *,
    passenger: int = 0,
    destination: int = 1,
) -> Path:
    """The greedy action of every state of a finite Markov task.

    For ``gym/Taxi`` (figure 3.3 of the quadrotor altitude thesis is the model): the 5 x 5 taxi map
    with its walls and the landmarks R, G, Y, B, and in each cell the action the controller takes
    with the taxi there, for one configuration: the passenger at landmark ``passenger`` (0-3: R, G,
    Y, B; 4: in the taxi) and the destination landmark ``destination`` (0-3). Moves are arrows,
    pick-up and drop-off the letters P and D; with a value function (Q values) the cells are shaded
    by V(s) = min_a Q(s, a).

    For any other Gymnasium toy-text task (FrozenLake, CliffWalking: no map decoding here) the
    generic version: the states as rows against the actions, the chosen action marked, over
    the Q values where the controller has them.

    ``controller`` is a controller or learner as in :func:`value_and_policy` (a tabular
    ``TabularPolicy``, NFQ's ``GreedyQController``, ...).
    """
    env = _toy_text_env(task)
    label = _controller_label(controller)
    if hasattr(env, "encode") and hasattr(env, "locs") and env.observation_space.n == 500:
        return _plot_taxi(task, env, controller, out, title, passenger, destination, label)
    n = int(env.observation_space.n)
    vp = value_and_policy(task, controller, _toy_text_states(task, np.arange(n)))
    choice = _discrete_choice(task, vp)
    k = task.n_actions
    fig, ax = _subplots(figsize=(1.2 * k + 3, min(14.0, 1.5 + 0.25 * n)), layout="constrained")
    q = _q_function(controller)
    if q is not None:
        values = np.asarray(q(task.observation(_toy_text_states(task, np.arange(n)))))
        image = ax.imshow(values, aspect="auto", cmap="viridis", interpolation="nearest")
        fig.colorbar(image, ax=ax).set_label("Q(s, a)  [path cost, lower is better]")
    ax.plot(
        choice, np.arange(n), "o", color="white", mec="black", ms=6, ls="", label="chosen action"
    )
    ax.set_xlim(-0.5, k - 0.5)
    ax.set_ylim(n - 0.5, -0.5)
    ax.set_xticks(range(k), [f"{a:g}" for a in task.actions[:, 0]])
    ax.set_xlabel("action (environment action index)")
    if n <= 40:
        ax.set_yticks(range(n))
    ax.set_ylabel("state (environment state index)")
    ax.legend(loc="upper right", bbox_to_anchor=(1.0, -0.08 if n < 20 else -0.02), fontsize=9)
    fig.suptitle(title or f"{task.name}: {label}, greedy action per state")
    return save_figure(fig, out)


def _plot_taxi(
    task: Task,
    env: Any,
    controller: Any,
    out: str | Path,
    title: str,
    passenger: int,
    destination: int,
    label: str,
) -> Path:
    if passenger not in range(5):
        raise ValueError(
            f"passenger must be 0-3 (R, G, Y, B) or 4 (in the taxi), got {passenger!r}"
        )
    if destination not in range(4):
        raise ValueError(f"destination must be 0-3 (R, G, Y, B), got {destination!r}")
    rows, cols = 5, 5
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    s = np.array([env.encode(r, c, passenger, destination) for r, c in cells])
    vp = value_and_policy(task, controller, _toy_text_states(task, s))
    choice = _discrete_choice(task, vp)
    fig, ax = _subplots(figsize=(7.5, 6.4), layout="constrained")
    if vp.value is not None:
        image = ax.imshow(
            vp.value.reshape(rows, cols),
            cmap="Blues_r",
            alpha=0.55,
            extent=(-0.5, cols - 0.5, rows - 0.5, -0.5),
            interpolation="nearest",
        )
        fig.colorbar(image, ax=ax, shrink=0.8).set_label(
            f"{vp.value_label}  [path cost, lower is better]"
        )
    for i in range(1, rows):
        ax.axhline(i - 0.5, color="0.7", lw=0.6)
    for i in range(1, cols):
        ax.axvline(i - 0.5, color="0.7", lw=0.6)
    desc = np.asarray(env.desc)
    for r in range(rows):
        for c in range(cols - 1):
            if desc[1 + r, 2 * c + 2] == b"|":
                ax.plot([c + 0.5, c + 0.5], [r - 0.5, r + 0.5], color="black", lw=4)
    ax.add_patch(Rectangle((-0.5, -0.5), cols, rows, fill=False, lw=4, edgecolor="black"))
    for (r, c), name, colour in zip(env.locs, TAXI_LANDMARKS, _TAXI_COLOURS, strict=True):
        ax.text(
            c - 0.42, r - 0.42, name, ha="left", va="top", fontsize=13, weight="bold", color=colour
        )
    dr, dc = env.locs[destination]
    ax.add_patch(
        Rectangle(
            (dc - 0.46, dr - 0.46), 0.92, 0.92, fill=False, lw=2.5, ls="--", edgecolor="magenta"
        )
    )
    if passenger < 4:
        pr, pc = env.locs[passenger]
        ax.plot(pc + 0.33, pr - 0.33, "o", ms=11, color="orange", mec="black")
    moves = {0: (0, 1), 1: (0, -1), 2: (1, 0), 3: (-1, 0)}
    for (r, c), a in zip(cells, choice, strict=True):
        a = int(a)
        if a in moves:
            dx, dy = moves[a]
            ax.annotate(
                "",
                xy=(c + 0.3 * dx, r + 0.3 * dy),
                xytext=(c - 0.3 * dx, r - 0.3 * dy),
                arrowprops={"arrowstyle": "-|>", "lw": 2.0, "color": "black", "mutation_scale": 18},
            )
        else:
            ax.text(
                c,
                r,
                {4: "P", 5: "D"}.get(a, "?"),
                ha="center",
                va="center",
                fontsize=16,
                weight="bold",
            )
    ax.set_xlim(-0.5, cols - 0.5)
    ax.set_ylim(rows - 0.5, -0.5)
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    ax.set_xlabel("taxi column [cell]")
    ax.set_ylabel("taxi row [cell]")
    ax.set_aspect("equal")
    handles = [
        Line2D([], [], marker=r"$\rightarrow$", ms=14, ls="", color="black", label="move"),
        Line2D([], [], marker="$P$", ms=10, ls="", color="black", label="pick up"),
        Line2D([], [], marker="$D$", ms=10, ls="", color="black", label="drop off"),
        Patch(fill=False, edgecolor="magenta", ls="--", lw=2, label="destination"),
    ]
    if passenger < 4:
        handles.append(
            Line2D([], [], marker="o", ms=10, ls="", color="orange", mec="black", label="passenger")
        )
    handles.append(Line2D([], [], color="black", lw=4, label="wall"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9)
    where = "in the taxi" if passenger == 4 else f"at {TAXI_LANDMARKS[passenger]}"
    fig.suptitle(
        (title or f"{task.name}: {label}, greedy action per taxi position")
        + f"\n(passenger {where}, destination {TAXI_LANDMARKS[destination]})"
    )
    return save_figure(fig, out)
