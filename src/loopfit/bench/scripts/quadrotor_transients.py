"""Which step responses the quadrotor's pwm increments allow, beside the GA-tuned PID's.

Run with ``loopfit bench quadrotor-transients [--out DIR]`` (about 30 s; ``--quick`` for a coarse
grid). Issue 6 asks for a learned controller better than the PID on all five figures of the
quadrotor altitude thesis' two step cases (z_err(0) = -1 and +1 m at rest, held by the hover pwm
121). The learners that come closest (docs/benchmarks.md, the quadrotor study) choose pwm increments
of at most 10 per 10 ms cycle (``quadrotor-altitude-delta``), and they lose on the rise time and the
input's total variation. This search asks whether any input within that rate limit beats the PID on
both together, and on the overshoot.

The family searched: two-level pulses through the rate limit. From the hover pwm the pwm
ramps at 10 per cycle to a level P and holds it until cycle n1 (counted from the start), ramps
to a level D and holds it for 130 cycles, then ramps back to the hover pwm and holds it. (From
below P accelerates and D brakes; from above the other way round.) Every pulse of the grid is
flown on ``quadrotor-altitude`` in one batch; rise time (10-90 %) and overshoot come from
:func:`loopfit.metrics.response_metrics` on the first 3 s, the total variation over the
whole input, its first change counted from the hover pwm, as in the study.

Reported per case: the fastest rise among pulses whose overshoot and total variation are both
below the PID's, and the least total variation among pulses whose rise and overshoot are both
below the PID's. An open-loop pulse does not settle or hold the set-point (the last hold drifts
by millimetres per second), so settling and steady-state error are not searched: a controller
that flew such a transient would still have to finish it in closed loop, as the learned ones
do (settling 1.0-1.5 s, offsets under 2 mm against the PID's 1.6-2.1 s and 1.6-7.6 mm).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import write_results
from loopfit.bench.store import default_out
from loopfit.control.presets import HOVER_PWM, pid_preset
from loopfit.experiment.compare import compare
from loopfit.metrics import response_metrics, smaller, total_variation, trajectory_metrics
from loopfit.tasks import make_task
from loopfit.tasks.quadrotor import PWM_INCREMENTS

HOVER_HOLD_PWM = 121.0
"""The pwm that holds each case's start state and ends every pulse (the study's hover pwm)."""
BRAKE_CYCLES = 130
"""How long each pulse aims at its second level D: longer than any brake of the grid needs
(the PID's pwm stays below hover for about 100 cycles from below)."""
WINDOW_CYCLES = 300
"""Rise and overshoot are read from the first 3 s (the PID rises within 0.6 s)."""


def pulses(
    levels_up: np.ndarray, levels_down: np.ndarray, holds: np.ndarray, rate: float, cycles: int
) -> tuple[np.ndarray, np.ndarray]:
    """Every pulse of the grid as pwm series (K, cycles) and its parameters (K, 3): level P,
    the cycle n1 (from ``holds``) at which the pwm turns to level D, and D. D is aimed at for
    :data:`BRAKE_CYCLES`, then the pwm returns to the hover pwm; every change is at most
    ``rate`` per cycle."""
    grid = np.array(
        [(p, n1, d) for p in levels_up for n1 in holds for d in levels_down], dtype=np.float64
    )
    targets = np.full((len(grid), cycles), HOVER_HOLD_PWM)
    k = np.arange(cycles)
    first = k[None, :] < grid[:, 1:2]
    second = ~first & (k[None, :] < grid[:, 1:2] + BRAKE_CYCLES)
    targets = np.where(first, grid[:, 0:1], np.where(second, grid[:, 2:3], targets))
    pwm = np.empty_like(targets)
    held = np.full(len(grid), HOVER_HOLD_PWM)
    for t in range(cycles):
        held = held + np.clip(targets[:, t] - held, -rate, rate)
        pwm[:, t] = held
    return pwm, grid


def fly(task, start: np.ndarray, pwm: np.ndarray) -> np.ndarray:
    """z_err (K, cycles + 1) of each pwm series from ``start``."""
    x = np.repeat(start[None], len(pwm), 0)
    z = task.plant.state_index("z_err")
    out = [x[:, z].copy()]
    for t in range(pwm.shape[1]):
        x = task.plant.step(x, pwm[:, t : t + 1])
        out.append(x[:, z].copy())
    return np.stack(out, axis=1)


def pid_figures(task) -> list[dict]:
    """The GA-tuned PID's figures in the three cases (as the quadrotor study computes them)."""

    (row,) = compare(task, {"PID": pid_preset(task)})
    metrics = trajectory_metrics(task, row.trajectories, "z_err", 0.0, input_before=HOVER_PWM)
    return [m.as_dict() for m in metrics]


def search_case(task, start: np.ndarray, pid: dict, grid_axes: tuple, rate: float) -> dict:
    """The two extreme pulses of one case (see the module docstring)."""

    pwm, grid = pulses(*grid_axes, rate=rate, cycles=task.test_cycles)
    z = fly(task, start, pwm)
    t = np.arange(WINDOW_CYCLES + 1) * task.plant.dt_s
    found = []
    for k in range(len(grid)):
        m = response_metrics(
            t, z[k, : WINDOW_CYCLES + 1], 0.0, pwm[k, :WINDOW_CYCLES], input_before=HOVER_HOLD_PWM
        )
        whole_input = total_variation(pwm[k], input_before=HOVER_HOLD_PWM)  # all 5 s
        if np.isfinite(m.rise_time_s):
            found.append(
                {
                    "rise_time_s": m.rise_time_s,
                    "overshoot_percent": m.overshoot_percent,
                    "input_total_variation": whole_input,
                    "pulse": {"P": grid[k, 0], "n1": int(grid[k, 1]), "D": grid[k, 2]},
                }
            )

    def under(f: dict, key: str) -> bool:  # a tie to rounding is not under
        return smaller(f[key], pid[key])

    calmer = [f for f in found if under(f, "overshoot_percent")]
    fastest = [f for f in calmer if under(f, "input_total_variation")]
    calmest = [f for f in calmer if under(f, "rise_time_s")]
    return {
        "pulses": len(grid),
        "fastest_rise_below_pid_overshoot_and_tv": min(
            fastest, key=lambda f: (f["rise_time_s"], f["input_total_variation"]), default=None
        ),
        "least_tv_below_pid_rise_and_overshoot": min(
            calmest, key=lambda f: (f["input_total_variation"], f["rise_time_s"]), default=None
        ),
    }


def grids(quick: bool) -> dict[int, tuple]:
    """The grid per step case (index of the task's fixed test start): accelerating levels,
    braking levels and the first level's hold in cycles."""
    step = 3 if quick else 1
    return {
        0: (np.arange(180, 256, 5 * step), np.arange(0, 110, 4 * step), np.arange(5, 50, step)),
        2: (
            np.array([0, 5, 10, 20, 30, 40, 60])[:: 2 if quick else 1],
            np.arange(130, 256, 5 * step),
            np.arange(15, 90, step),
        ),
    }


def table(rows: list[dict]) -> str:
    lines = [
        "| case | controller | rise [s] | overshoot [%] | input TV [pwm] | pulse (P, n1, D) |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        pid = row["pid"]
        lines.append(
            f"| {row['case']} | PID (GA-tuned) | {pid['rise_time_s']:.2f} | "
            f"{pid['overshoot_percent']:.1f} | {pid['input_total_variation']:.0f} | |"
        )
        for key, label in (
            (
                "fastest_rise_below_pid_overshoot_and_tv",
                "pulse with the fastest rise (overshoot, TV under the PID's)",
            ),
            (
                "least_tv_below_pid_rise_and_overshoot",
                "pulse with the least TV (rise, overshoot under the PID's)",
            ),
        ):
            f = row[key]
            if f is None:
                lines.append(f"| {row['case']} | {label} | none | | | |")
                continue
            p = f["pulse"]
            lines.append(
                f"| {row['case']} | {label} | {f['rise_time_s']:.2f} | "
                f"{f['overshoot_percent']:.1f} | {f['input_total_variation']:.0f} | "
                f"({p['P']:.0f}, {p['n1']}, {p['D']:.0f}) |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=default_out("quadrotor-transients"))
    parser.add_argument("--quick", action="store_true", help="a coarse grid (a smoke test)")
    args = parser.parse_args()
    started = time.perf_counter()
    task = make_task("quadrotor-altitude")
    rate = max(abs(step) for step in PWM_INCREMENTS)
    pid = pid_figures(task)
    cases = {0: "below (z_err(0) = -1 m)", 2: "above (z_err(0) = +1 m)"}
    rows = []
    for index, axes in grids(args.quick).items():
        found = search_case(task, task.fixed_test_starts[index], pid[index], axes, rate)
        rows.append({"case": cases[index], "pid": pid[index], **found})
    print(table(rows))
    write_results(
        Path(args.out),
        "quadrotor-transients",
        {"rate_pwm_per_cycle": rate, "window_cycles": WINDOW_CYCLES, "quick": args.quick},
        rows,
        started,
    )


def render(results: dict) -> str:
    """The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""
    return table(results["trials"])


if __name__ == "__main__":
    main()
