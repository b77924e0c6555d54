"""GA-tuned PIDs (the quadrotor altitude thesis, sect. 4.3.2): cart-pole, quadrotor, DC motor,
underwater vehicle, mobile robot.

Run with ``loopfit bench pid-tuning``. For each task: population 50, 60 generations, seed 0,
fitness the mean squared error of the controlled variable from its set-point over the
evaluation cases (the thesis' three altitude cases; 20 of the cart-pole's test starts over 1000
cycles). Writes ``bench/results/pid-tuning.json`` and one ``bench/results/pid-<task>.json`` per
task (readable by ``loopfit compare TASK --controllers pid:FILE``); the gains go into the task's
profile (``Task.profile.pid``, :class:`loopfit.tasks.profile.PIDPreset`) by hand, with this
command as their source.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from loopfit.control.presets import pid_setup, save_pid
from loopfit.experiment.rundir import environment_info
from loopfit.learn.pid_tuning import GAConfig, tune_pid
from loopfit.tasks import make_task
from loopfit.tasks.underwater_vehicle import SET_POINT_M_S

CASES = {
    # task: (variable, its set-point, evaluation starts, cycles, initial genome range)
    "quadrotor-altitude": ("z_err", 0.0, None, 500, (0.0, 1.0)),
    "cartpole-regulator": ("x", 0.0, 20, 1000, (0.0, 1.5)),
    "dcmotor-speed": ("E", 0.0, 20, 300, (0.0, 1.0)),
    # half the 800-cycle test episode: the PIDs settle within 200 cycles, the rest adds time
    "underwater-vehicle": ("v", SET_POINT_M_S, 20, 400, (0.0, 1.0)),
    "mobile-robot-positioning": ("e", 0.0, 20, 300, (0.0, 1.0)),
}


def table(results: dict) -> str:
    """The GA's result per task as Markdown: the gains per loop (K_P, K_I, K_D), the fitness
    (mean squared error of the controlled variable) before and after, the cases, the time."""
    lines = [
        "| task | controlled variable | gains (K_P, K_I, K_D) per loop | fitness: first generation "
        "-> best | cases x cycles | wall time [s] |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in results["tasks"].items():
        gains = "; ".join("(" + ", ".join(f"{g:.4g}" for g in loop) + ")" for loop in r["gains"])
        lines.append(
            f"| {name} | {r['variable']} | {gains} | {r['fitness_first_generation']:.4g} -> "
            f"{r['fitness']:.4g} | {r['cases']} x {r['cycles']} | {r['wall_s']:.0f} |"
        )
    ga = results["ga"]
    lines += [
        "",
        f"(GA population {ga['population']}, {ga['generations']} generations, seed "
        f"{results['seed']}; {results['date']})",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="population 10, 5 generations")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument(
        "--tasks", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)}"
    )
    args = parser.parse_args()
    names = [n for n in args.tasks.split(",") if n]
    unknown = sorted(set(names) - set(CASES))
    if unknown:
        parser.error(f"unknown task(s) {unknown}; valid: {', '.join(CASES)}")
    config = GAConfig(population=10, generations=5) if args.quick else GAConfig()
    args.out.mkdir(parents=True, exist_ok=True)
    summary_path = args.out / ("pid-tuning-quick.json" if args.quick else "pid-tuning.json")
    earlier = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    results = {
        "benchmark": "pid-tuning",
        "date": time.strftime("%Y-%m-%d"),
        "environment": environment_info(),
        "ga": vars(config),
        "seed": args.seed,
        "tasks": earlier.get("tasks", {}),  # tasks tuned before (not in --tasks) are kept
    }
    for name in names:
        variable, target, n_starts, cycles, (low, high) = CASES[name]
        task = make_task(name)
        starts = task.test_start_states(n_starts)
        start = time.perf_counter()
        ga, gains = tune_pid(
            task,
            pid_setup(task),
            variable,
            starts=starts,
            cycles=cycles,
            target=target,
            config=config,
            seed=args.seed,
            init_low=low,
            init_high=high,
        )
        wall = time.perf_counter() - start
        suffix = "-quick" if args.quick else ""
        save_pid(
            args.out / f"pid-{name}{suffix}.json",
            pid_setup(task),
            gains,
            command="loopfit bench pid-tuning",
            seed=args.seed,
            fitness=ga.best_fitness,
        )
        results["tasks"][name] = {
            "gains": gains.tolist(),
            "fitness_first_generation": float(ga.history_best[0]),
            "fitness": ga.best_fitness,
            "wall_s": wall,
            "variable": variable,
            "cases": len(starts),
            "cycles": cycles,
        }
        print(
            f"{name}: gains {np.round(gains, 4).tolist()}, fitness "
            f"{ga.history_best[0]:.4g} -> {ga.best_fitness:.4g}, {wall:.0f} s",
            flush=True,
        )
    summary_path.write_text(json.dumps(results, indent=2))


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
