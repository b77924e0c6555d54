"""The physical limit of a box-goal task: the fewest cycles any bounded input needs to the goal.

For one start state of a task with a goal box on a smooth plant this module solves two
minimum-time problems over the *same discrete-time map as the plant* (its integrator with its
substeps, on casadi symbols, :func:`casadi_step`), with the input held over each cycle and
bounded by ``task.input_bounds`` and the working set kept at every cycle:

``first_entry``
    the fewest cycles N such that the state s_N after N cycles lies in the goal box.
``enter_and_hold``
    the fewest cycles N such that s_N, s_(N+1), ..., s_(N+H) all lie in the goal box (it
    enters and stays H more cycles; H is ``hold``).

Each N is decided by one nonlinear program (multiple shooting: the states of every cycle are
variables, tied by s_(k+1) = step(s_k, u_k); ipopt through casadi's Opti) that maximises the
goal margin m, the distance of the goal-constrained states inside the box in units of each
bounded dimension's half-width (m >= 0: inside; m < 0: the best miss ipopt found). N is
feasible when ipopt converges with m > 0. The search over N is a bisection between a proven
upper bound (an input sequence that reaches the goal: by default the task's LQR, rolled out)
and 0, each program warm-started from the nearest feasible solution stretched to the new
length, followed by a few extra tries below the result (feasibility in N need not be
monotone).

What is a bound and why
    Let T* be the true minimum first-entry time over all input sequences within the bound.
    Every controller's episode from this start (a state feedback, a learned Q-function, any
    sequence of bounded inputs) is outside the goal at least until its first entry, so its
    cycles outside the goal (``loopfit.loop``'s count of s_0 .. s_(T-1) outside S+) are at
    least T*: **T* is a lower bound on the cycles outside the goal of every controller**, and
    no controller can do better. The enter-and-hold minimum T*_H >= T* is no bound for every
    controller (one may dip into the goal early, leave and return), but it is one for every
    controller that never leaves the goal once inside, for H up to the rest of the episode; it
    is the closer figure to what a controller can reach.

    What ipopt delivers is weaker than T*: it finds *local* solutions. A feasible N comes with
    an input sequence, checked by simulating it through the plant's own step (``verified``),
    so the returned N is an **upper bound** on the true minimum of its problem (``first_entry``
    >= T*, ``enter_and_hold`` >= T*_H). That no trajectory reaches the goal at N - 1 is only
    *local* evidence: ipopt, started from the stretched solution, ended with a negative margin
    (recorded as ``margin_below``), which does not exclude a trajectory elsewhere. So
    ``first_entry`` equals T* when ipopt's infeasibility verdicts are right; it is the
    physical limit up to that caveat, and it is never below a figure some trajectory of the
    plant truly reaches.

    Minimum-time control with a bounded input is bang-bang (Pontryagin's maximum principle:
    Pontryagin, Boltyanskii, Gamkrelidze & Mishchenko 1962, "The Mathematical Theory of Optimal
    Processes"), so the solutions found sit on the bounds for most cycles.

Limits
    The plant's noise, exogenous changes and the task's failure boxes inside the working set
    are not modelled (the verification does test the failure boxes); goal dimensions that are
    angles are compared without wrapping (only the interval around 0 counts). The casadi map
    is the plant's generic integrator step; a plant whose ``step`` does something else
    (clipping, an integrating input) is refused by the check in :func:`casadi_step`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from loopfit.control.base import Controller
from loopfit.control.baselines import lqr_baseline
from loopfit.plants.base import Plant
from loopfit.tasks.base import Task

__all__ = [
    "Attempt",
    "MinimumTime",
    "MinimumTimeResult",
    "casadi_step",
    "hold_start",
    "reaches",
    "rollout",
]

MARGIN_TOLERANCE = 1e-6
"""A program is feasible when its goal margin (units of half-widths) exceeds this."""
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""ipopt's return statuses whose solutions are taken."""
IPOPT_OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-10,
    "constr_viol_tol": 1e-10,
    "max_iter": 500,
}
"""ipopt's settings: tight constraint tolerance, so the open-loop inputs reproduce the states
in the plant's own step (the verification) even on an unstable plant."""


def casadi_step(plant: Plant, probes: np.ndarray | None = None) -> ca.Function:
    """The plant's one-cycle map ``x_next = step(x, u)`` as a casadi Function of (n,) and (m,).

    The plant's own ``integrator.step(derivatives, ...)`` evaluated on a (1, n) numpy object
    array of casadi SX scalars: numpy's elementwise functions call the scalars' own methods
    (``np.sin`` of an object array calls ``SX.sin``), so the plant's ``derivatives`` and the
    integrator's RK4 substeps run unchanged and no equation is written twice. The Function is
    checked against :meth:`Plant.step` at ``probes`` (states (k, n); default: a few around the
    origin) under random inputs, and refused (ValueError) when the two differ, as they do for
    a plant whose ``step`` is not its integrator's.
    """
    n, m = plant.state_dim, plant.input_dim
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
    xs = np.array([[x[i] for i in range(n)]], dtype=object)
    us = np.array([[u[j] for j in range(m)]], dtype=object)
    try:
        nxt = plant.integrator.step(plant.derivatives, xs, us, plant.params, plant.dt_s)
        out = ca.vertcat(*[ca.SX(v) for v in np.asarray(nxt, dtype=object).reshape(-1)])
    except Exception as error:  # an operation with no casadi counterpart (np.where, np.clip)
        raise ValueError(
            f"plant {plant.name!r}: its derivatives cannot be evaluated on casadi symbols "
            f"({error!r})"
        ) from error
    if out.shape != (n, 1):
        raise ValueError(f"plant {plant.name!r}: the symbolic step has shape {out.shape}")
    step = ca.Function("step", [x, u], [out], ["x", "u"], ["x_next"])
    rng = np.random.default_rng(0)
    probes = rng.uniform(-0.5, 0.5, (4, n)) if probes is None else np.atleast_2d(probes)
    inputs = rng.uniform(-1.0, 1.0, (len(probes), m))
    expected = plant.step(np.array(probes, dtype=np.float64), inputs)
    got = np.array(step.map(len(probes))(probes.T, inputs.T)).T
    if not np.allclose(got, expected, rtol=1e-9, atol=1e-9):
        worst = float(np.abs(got - expected).max())
        raise ValueError(
            f"plant {plant.name!r}: the integrator's step on casadi symbols differs from the "
            f"plant's step by {worst:.3g}; its step is not the generic integrator's"
        )
    return step


def rollout(
    task: Task, controller: Controller, start: np.ndarray, cycles: int
) -> tuple[np.ndarray, np.ndarray]:
    """States (cycles + 1, n) and inputs (cycles, m) of ``controller`` from ``start``, on the
    noise-free plant, inputs clipped to ``task.input_bounds``; stops at a failure."""
    plant, bounds = task.plant, task.input_bounds
    x = np.array(start, dtype=np.float64).reshape(1, plant.state_dim)
    controller.reset(1)
    states, inputs = [x[0]], []
    for _ in range(cycles):
        u = np.asarray(controller.act(task.observation(x)), dtype=np.float64)
        u = np.clip(u.reshape(1, plant.input_dim), bounds.low, bounds.high)
        x = plant.step(x, u)
        states.append(x[0])
        inputs.append(u[0])
        if task.is_failure(x)[0]:
            break
    return np.array(states), np.array(inputs).reshape(-1, plant.input_dim)


def hold_start(task: Task, states: np.ndarray, hold: int) -> int | None:
    """The first cycle N with states N .. N + hold all in the goal (None: there is none)."""
    inside = task.is_goal(states)
    for k in range(len(states) - hold):
        if inside[k : k + hold + 1].all():
            return k
    return None


def reaches(task: Task, start: np.ndarray, inputs: np.ndarray, entry: int, hold: int) -> bool:
    """Whether ``inputs`` applied from ``start`` through the plant's own step reach the goal at
    cycle ``entry`` and keep it through ``entry + hold``, with no failure on the way."""
    inputs = np.asarray(inputs, dtype=np.float64).reshape(-1, task.plant.input_dim)
    if len(inputs) < entry + hold:
        return False
    x = np.array(start, dtype=np.float64).reshape(1, -1)
    states = [x[0]]
    for u in inputs[: entry + hold]:
        x = task.plant.step(x, np.ascontiguousarray(u[None]))
        states.append(x[0])
    states = np.array(states)
    if task.is_failure(states[1:]).any():
        return False
    return bool(task.is_goal(states[entry : entry + hold + 1]).all())


@dataclass(frozen=True)
class Attempt:
    """One program: reach the goal at cycle ``cycles`` and hold it ``hold`` more cycles."""

    cycles: int
    hold: int
    margin: float
    """Goal margin of the solution, units of half-widths (> 0: inside the goal)."""
    status: str
    iterations: int
    states: np.ndarray
    """(cycles + hold + 1, n)"""
    inputs: np.ndarray
    """(cycles + hold, m)"""
    wall_s: float

    @property
    def feasible(self) -> bool:
        return self.status in ACCEPTED and self.margin > MARGIN_TOLERANCE


@dataclass(frozen=True)
class MinimumTimeResult:
    """The two minimum times of one start (module doc: which is a bound on what).

    ``None`` figures: no feasible program was found up to ``max_cycles``.
    """

    start: np.ndarray
    hold: int
    first_entry: int | None
    enter_and_hold: int | None
    first_entry_inputs: np.ndarray | None
    hold_inputs: np.ndarray | None
    first_entry_verified: bool
    """The first-entry inputs, run through the plant's own step, reach the goal at
    ``first_entry`` without failing."""
    hold_verified: bool
    """Likewise the hold inputs, in the goal from ``enter_and_hold`` through + ``hold``."""
    margin_below: float | None
    """The best goal margin ipopt found one cycle earlier than ``first_entry`` (negative: the
    local evidence that ``first_entry`` is the minimum; None for a start in the goal)."""
    hold_margin_below: float | None
    """Likewise for ``enter_and_hold`` (None when N - 1 was not tried: below first_entry)."""
    guess_first_entry: int | None
    """The first entry of the guess controller (LQR) that gave the upper bound."""
    guess_hold: int | None
    solves: int
    wall_s: float
    attempts: tuple[Attempt, ...] = field(default=(), repr=False)

    @property
    def verified(self) -> bool:
        """Both figures were found and both input sequences check out in the plant."""
        return self.first_entry_verified and self.hold_verified

    def as_dict(self) -> dict:
        """The figures as JSON-ready values (no trajectories)."""
        return {
            "start": [float(v) for v in self.start],
            "hold": self.hold,
            "first_entry": self.first_entry,
            "enter_and_hold": self.enter_and_hold,
            "first_entry_verified": self.first_entry_verified,
            "hold_verified": self.hold_verified,
            "margin_below": self.margin_below,
            "hold_margin_below": self.hold_margin_below,
            "guess_first_entry": self.guess_first_entry,
            "guess_hold": self.guess_hold,
            "solves": self.solves,
            "wall_s": self.wall_s,
        }


def _stretch(attempt: Attempt, cycles: int) -> tuple[np.ndarray, np.ndarray]:
    """A warm start for ``cycles`` from a solution for ``attempt.cycles``: its approach,
    resampled in time to the new length, then its hold segment as it was."""
    old = attempt.cycles
    grid = np.arange(cycles + 1) * (old / cycles) if cycles else np.zeros(1)
    index = np.concatenate([grid, old + np.arange(1, attempt.hold + 1)])
    states = np.stack(
        [np.interp(index, np.arange(len(attempt.states)), c) for c in attempt.states.T], 1
    )
    u_index = np.concatenate(
        [np.arange(cycles) * (old / max(cycles, 1)), old + np.arange(attempt.hold)]
    )
    inputs = attempt.inputs[np.clip(np.floor(u_index).astype(int), 0, len(attempt.inputs) - 1)]
    return states, inputs


class MinimumTime:
    """Minimum-time programs of one task (module doc); :meth:`solve` one start at a time.

    Parameters
    ----------
    task
        A task with a goal box, on a plant whose step is its integrator's (:func:`casadi_step`).
    hold
        H, the cycles the goal is kept after entering for ``enter_and_hold``.
    max_cycles
        The longest approach tried (default: the task's test episode length).
    confirm
        Extra cycles below each bisection result that are tried too (feasibility need not be
        monotone in N); a feasible one restarts the bisection below it.
    guess
        The controller whose roll-out gives the first upper bound and warm start (default: the
        task's LQR; without one, the search starts from zero input at ``max_cycles``).
    ipopt
        ipopt options over :data:`IPOPT_OPTIONS`.
    """

    def __init__(
        self,
        task: Task,
        hold: int = 50,
        *,
        max_cycles: int | None = None,
        confirm: int = 2,
        guess: Controller | None = None,
        ipopt: dict | None = None,
    ) -> None:
        if task.goal is None:
            raise ValueError(f"task {task.name!r} has no goal: no minimum time to it")
        if hold < 0 or confirm < 0:
            raise ValueError(f"hold and confirm must be >= 0, got {hold} and {confirm}")
        self.task, self.hold, self.confirm = task, int(hold), int(confirm)
        self.max_cycles = int(max_cycles or task.test_cycles)
        probes = task.test_start_states(4, seed=0) if task.test_starts.is_bounded else None
        self.step = casadi_step(task.plant, probes)
        if guess is None:
            found = lqr_baseline(task)
            guess = found[1] if found is not None else None
        self.guess = guess
        self.ipopt = {**IPOPT_OPTIONS, **(ipopt or {})}
        self._goal = self._bounded(task.goal)
        self._working = self._bounded(task.working)

    @staticmethod
    def _bounded(box) -> list[tuple[int, float, float, float]]:
        """(dimension, low, high, half-width or 1 for a one-sided bound) of the bounded ones."""
        out = []
        for i, (lo, hi) in enumerate(zip(box.low, box.high, strict=True)):
            if np.isfinite(lo) or np.isfinite(hi):
                half = 0.5 * (hi - lo) if np.isfinite(lo) and np.isfinite(hi) else 1.0
                out.append((i, lo, hi, half))
        return out

    # -- one program -----------------------------------------------------------------------
    def attempt(
        self,
        start: np.ndarray,
        cycles: int,
        hold: int,
        states: np.ndarray | None = None,
        inputs: np.ndarray | None = None,
    ) -> Attempt:
        """Maximise the goal margin of s_cycles .. s_(cycles + hold) from ``start`` (warm
        start: ``states`` (K + 1, n), ``inputs`` (K, m), K = cycles + hold)."""
        n, m = self.task.plant.state_dim, self.task.plant.input_dim
        K = cycles + hold
        if K < 1:
            raise ValueError("a program needs at least one cycle (cycles + hold >= 1)")
        bounds = self.task.input_bounds
        opti = ca.Opti()
        X, U, margin = opti.variable(n, K + 1), opti.variable(m, K), opti.variable()
        opti.subject_to(X[:, 0] == np.asarray(start, dtype=np.float64))
        opti.subject_to(X[:, 1:] == self.step.map(K)(X[:, :-1], U))
        for j in range(m):
            opti.subject_to(opti.bounded(bounds.low[j], U[j, :], bounds.high[j]))
        for i, lo, hi, _ in self._working:
            if np.isfinite(lo):
                opti.subject_to(X[i, 1:] >= lo)
            if np.isfinite(hi):
                opti.subject_to(X[i, 1:] <= hi)
        for i, lo, hi, half in self._goal:
            if np.isfinite(lo):
                opti.subject_to(X[i, cycles:] >= lo + margin * half)
            if np.isfinite(hi):
                opti.subject_to(X[i, cycles:] <= hi - margin * half)
        opti.subject_to(opti.bounded(-100.0, margin, 1.0))
        opti.minimize(-margin)
        if states is not None:
            opti.set_initial(X, np.asarray(states).T)
        else:
            opti.set_initial(X, np.repeat(np.asarray(start, dtype=np.float64)[:, None], K + 1, 1))
        if inputs is not None:
            opti.set_initial(U, np.asarray(inputs).reshape(K, m).T)
        opti.set_initial(margin, 0.0)
        opti.solver("ipopt", {"print_time": False}, self.ipopt)
        began = time.perf_counter()
        try:
            solution = opti.solve()
        except RuntimeError:  # not converged: the last iterate, judged by its status
            solution = opti.debug
        stats = opti.stats()
        return Attempt(
            cycles=cycles,
            hold=hold,
            margin=float(solution.value(margin)),
            status=str(stats["return_status"]),
            iterations=int(stats["iter_count"]),
            states=np.array(solution.value(X)).reshape(n, K + 1).T,
            inputs=np.array(solution.value(U)).reshape(m, K).T,
            wall_s=time.perf_counter() - began,
        )

    # -- the search ------------------------------------------------------------------------
    def _search(
        self,
        start: np.ndarray,
        hold: int,
        floor: int,
        upper: tuple[int, np.ndarray, np.ndarray] | None,
        log: list[Attempt],
    ) -> tuple[Attempt | None, dict[int, Attempt]]:
        """The smallest feasible N > ``floor`` (known or taken as infeasible) by bisection
        below ``upper`` (N, states, inputs of a sequence that reaches the goal there)."""
        tried: dict[int, Attempt] = {}

        def run(cycles: int, warm: tuple[np.ndarray, np.ndarray] | None) -> Attempt:
            a = self.attempt(start, cycles, hold, *(warm or (None, None)))
            tried[cycles] = a
            log.append(a)
            return a

        if upper is None or upper[0] > self.max_cycles:
            best = run(self.max_cycles, None)
        else:
            N, states, inputs = upper
            K = N + hold
            best = run(N, (states[: K + 1], inputs[:K]))
        if not best.feasible:
            return None, tried
        while True:
            lo = max([k for k, a in tried.items() if k < best.cycles and not a.feasible] + [floor])
            if best.cycles - lo > 1:
                a = run((lo + best.cycles) // 2, _stretch(best, (lo + best.cycles) // 2))
                best = a if a.feasible else best
                continue
            below = [
                k
                for k in range(best.cycles - 2, best.cycles - 2 - self.confirm, -1)
                if k > floor and k not in tried
            ]
            found = None
            for k in below:
                a = run(k, _stretch(best, k))
                if a.feasible:
                    found = a
                    break
            if found is None:
                return best, tried
            best = found

    def solve(self, start: np.ndarray, guess: Controller | None = None) -> MinimumTimeResult:
        """Both minimum times from ``start`` (module doc), verified in the plant's own step."""
        began = time.perf_counter()
        task, H = self.task, self.hold
        start = np.asarray(start, dtype=np.float64).reshape(task.plant.state_dim)
        log: list[Attempt] = []
        guess = guess or self.guess
        g_states = g_inputs = None
        g_first = g_hold = None
        if guess is not None:
            g_states, g_inputs = rollout(task, guess, start, self.max_cycles + H)
            inside = np.flatnonzero(task.is_goal(g_states))
            g_first = int(inside[0]) if len(inside) else None
            g_hold = hold_start(task, g_states, H)
        in_goal = bool(task.is_goal(start[None])[0])

        # first entry
        if in_goal:
            first, first_inputs, margin_below = 0, np.zeros((0, task.plant.input_dim)), None
        else:
            upper = None if g_first is None else (g_first, g_states, g_inputs)
            best, tried = self._search(start, 0, 0, upper, log)
            first = None if best is None else best.cycles
            first_inputs = None if best is None else best.inputs
            below = tried.get(first - 1) if first is not None else None
            margin_below = None if below is None else below.margin

        # enter and hold: at least the first entry (a held entry at N is an entry at N)
        floor = -1 if first is None else first - 1
        upper = None if g_hold is None else (g_hold, g_states, g_inputs)
        best_h, tried_h = self._search(start, H, floor, upper, log)
        held = None if best_h is None else best_h.cycles
        below_h = tried_h.get(held - 1) if held is not None else None
        return MinimumTimeResult(
            start=start,
            hold=H,
            first_entry=first,
            enter_and_hold=held,
            first_entry_inputs=first_inputs,
            hold_inputs=None if best_h is None else best_h.inputs,
            first_entry_verified=first is not None
            and (first == 0 or reaches(task, start, first_inputs, first, 0)),
            hold_verified=held is not None and reaches(task, start, best_h.inputs, held, H),
            margin_below=margin_below,
            hold_margin_below=None if below_h is None else below_h.margin,
            guess_first_entry=g_first,
            guess_hold=g_hold,
            solves=len(log),
            wall_s=time.perf_counter() - began,
            attempts=tuple(log),
        )

    def solve_many(self, starts: Sequence[np.ndarray]) -> list[MinimumTimeResult]:
        """:meth:`solve` of each start in turn."""
        return [self.solve(s) for s in starts]
