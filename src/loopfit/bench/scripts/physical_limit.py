"""The physical limit of a box-goal task: per test start, the fewest cycles outside the goal.

Run with ``loopfit bench physical-limit [--task cartpole-regulator] [--starts 1000]
[--hold 50] [--out DIR]``. For each of the first ``--starts`` test starts of the task,
:class:`loopfit.control.min_time.MinimumTime` solves two minimum-time problems over the plant's
own discrete-time map (its RK4 with substeps, on casadi symbols; multiple shooting, ipopt; the
input within the task's bound, the working set kept): ``first_entry``, the fewest cycles to the
first entry into the goal box, and ``enter_and_hold``, the fewest cycles to an entry that stays
``--hold`` more cycles. Every controller is outside the goal until its first entry, so the true
minimum first entry bounds every controller's cycles outside the goal from below; the one found
is an upper bound on that minimum (a trajectory reaching the goal then was found and checked in
the plant's own step) whose optimality rests on ipopt's local infeasibility verdict one cycle
earlier (the module doc of :mod:`loopfit.control.min_time` says precisely which figure bounds
what). Beside them: the task's LQR (:func:`loopfit.control.baselines.lqr_baseline`), its
cycles outside the goal from the same starts over the test episode, the quality table's figure.

Sources: minimum-time control with a bounded input is bang-bang (Pontryagin, Boltyanskii,
Gamkrelidze & Mishchenko 1962, "The Mathematical Theory of Optimal Processes"); the cart-pole
regulator task is Riedmiller 2005, "Neural fitted Q iteration" (ECML), Table 3.

With ``--out`` the per-start figures are stored in ``DIR/results.json`` after every start (with
the wall time of all passes together), and a run with the same settings continues from the
starts already there. ``--quick`` is a smoke test: one start, a 10-cycle hold, no extra tries below.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import read_json, write_json
from loopfit.bench.store import publish
from loopfit.control.baselines import lqr_baseline
from loopfit.control.min_time import MinimumTime
from loopfit.experiment.rundir import environment_info
from loopfit.loop import run_episodes
from loopfit.metrics import evaluate
from loopfit.tasks import make_task

BENCHMARK = "physical-limit"


def lqr_cycles_outside_goal(task, starts: np.ndarray) -> tuple[str, list[int], float]:
    """The task's LQR: its label, its cycles outside the goal from each start over the test
    episode, and their mean as :func:`loopfit.metrics.evaluate` gives it (the quality table's
    figure)."""
    found = lqr_baseline(task)
    if found is None:
        raise ValueError(f"task {task.name!r} has no LQR to compare with")
    label, controller = found
    stats = run_episodes(task, controller, starts, task.test_cycles, record_transitions=False)
    per_start = [int(c) for c in stats.stats.cycles_outside_goal]
    mean = evaluate(task, controller, starts).mean_cycles_outside_goal
    return label, per_start, float(mean)


def _mean(values: list) -> float | None:
    found = [v for v in values if v is not None]
    return float(np.mean(found)) if found else None


def summary(results: dict) -> str:
    per_start = results["per_start"]
    first = _mean([r["first_entry"] for r in per_start])
    held = _mean([r["enter_and_hold"] for r in per_start])
    lqr = _mean([r["lqr_cycles_outside_goal"] for r in per_start])

    def f(v: float | None) -> str:
        return "-" if v is None else f"{v:.2f}"

    return (
        f"{len(per_start)} starts: mean first entry {f(first)}, mean enter-and-hold "
        f"({results['settings']['hold']} cycles) {f(held)}, LQR mean cycles outside goal {f(lqr)}"
    )


def table(results: dict) -> str:
    """The stored run (``--out``'s results.json): the limits beside the LQR on the same starts."""
    per_start = results["per_start"]
    settings = results["settings"]

    def figure(key: str) -> str:
        values = np.array([r[key] for r in per_start if r[key] is not None], dtype=np.float64)
        if len(values) == 0:
            return "-"
        if len(values) == 1:
            return f"{values[0]:.0f}"
        sem = values.std(ddof=1) / np.sqrt(len(values))
        return f"{values.mean():.2f} ({sem:.2f})"

    verified = sum(bool(r["first_entry_verified"] and r["hold_verified"]) for r in per_start)
    return "\n".join(
        [
            f"| task | test starts | first entry: mean (standard error) "
            f"| enter and hold {settings['hold']} cycles | {results['lqr_label']} "
            "cycles outside goal | verified in the plant | wall time |",
            "|---|---|---|---|---|---|---|",
            f"| {settings['task']} | first {len(per_start)} | {figure('first_entry')} "
            f"| {figure('enter_and_hold')} | {figure('lqr_cycles_outside_goal')} "
            f"| {verified} of {len(per_start)} | {results['wall_s']:.0f} s |",
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="cartpole-regulator", help="a task with a goal box")
    parser.add_argument("--starts", type=int, default=None, help="the first N test starts")
    parser.add_argument("--hold", type=int, default=None, help="cycles kept in the goal (50)")
    parser.add_argument("--confirm", type=int, default=None, help="extra cycles tried below (2)")
    parser.add_argument("--out", help="store and resume the per-start figures in DIR")
    parser.add_argument("--quick", action="store_true", help="one start, a 10-cycle hold")
    args = parser.parse_args()
    task = make_task(args.task)
    starts = task.test_start_states()
    n_starts = args.starts or (1 if args.quick else len(starts))
    hold = args.hold if args.hold is not None else (10 if args.quick else 50)
    confirm = args.confirm if args.confirm is not None else (0 if args.quick else 2)
    for name, value, low, high in (
        ("--starts", n_starts, 1, len(starts)),
        ("--hold", hold, 0, task.test_cycles),
        ("--confirm", confirm, 0, 100),
    ):
        if not low <= value <= high:
            parser.error(f"{name} must be in {low}..{high}, got {value}")
    settings = {"task": task.name, "hold": hold, "confirm": confirm}
    path = Path(args.out) / "results.json" if args.out else None
    stored = read_json(path) if path else None
    per_start: list[dict] = []
    earlier_s = 0.0
    if stored is not None:
        if stored["settings"] != settings:
            parser.error(f"{path} holds another run ({stored['settings']}); use another --out")
        per_start = stored["per_start"][:n_starts]
        earlier_s = stored.get("wall_s", 0.0)
    started = time.perf_counter()
    environment = environment_info()  # once: it is the same for every start's save
    label, lqr_per_start, lqr_mean = lqr_cycles_outside_goal(task, starts[:n_starts])
    solver = MinimumTime(task, hold=hold, confirm=confirm)

    def results() -> dict:
        return {
            "benchmark": BENCHMARK,
            "date": time.strftime("%Y-%m-%d"),
            "settings": settings,
            "environment": environment,
            "wall_s": earlier_s + time.perf_counter() - started,
            "lqr_label": label,
            "lqr_mean_cycles_outside_goal": lqr_mean,
            "per_start": per_start,
        }

    def save() -> None:
        if path:
            data = results()
            data["summary"] = summary(data)
            write_json(path, data)

    stored_count = len(per_start)
    for k in range(stored_count, n_starts):
        found = solver.solve(starts[k])
        per_start.append(
            {"index": k, **found.as_dict(), "lqr_cycles_outside_goal": lqr_per_start[k]}
        )
        print(
            f"start {k}: first entry {found.first_entry}, enter and hold {found.enter_and_hold}, "
            f"LQR {lqr_per_start[k]}, verified {found.verified} ({found.wall_s:.1f} s)",
            flush=True,
        )
        save()
    if len(per_start) == stored_count:  # nothing new: the stored record gets this run's metadata
        save()
    if path:
        publish(args.out)
    print(summary(results()), f"({time.perf_counter() - started:.0f} s)")


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
