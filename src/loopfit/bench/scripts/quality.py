"""The quality table: per task, the best designed controller beside loopfit's best learned one.

Run with ``loopfit bench run quality [--tasks a,b] [--trials 5] [--workers 2]
[--learn/--no-learn] [--starts N] [--quick]``. For every task of
:data:`loopfit.bench.quality.QUALITY_TASKS` (or those ``--tasks`` names):

1. *learn* (``--learn``, the default) the missing trials of the task's recorded setting
   (``bench/configs/quality-<task>.yaml``; tasks without one are "not learned yet"), seeds
   1000, 1001, ... (:data:`~loopfit.bench.quality.RECORD_SEEDS`; settings are chosen on pilot
   seeds 0..99), in lockstep batches (:func:`loopfit.bench.nfq_tables.run_trials`), one batch
   per worker at a time; each trial's run directory is ``<out>/<task>/trial-<seed>``, and a
   finished one is reused, an interrupted one resumed;
2. *measure*, one task per worker, the task's designed controllers
   (:func:`loopfit.control.baselines.baseline_controllers`) and the best policy of every
   finished trial on the task's fixed test set and on its robustness variants (main parameter
   +-30 %, sensor noise 1 %, one cycle of input delay; the controllers built for the nominal
   task), :func:`loopfit.bench.quality.measure_task`;
3. write ``<out>/results.json`` (and, for the store's results set, the compact file
   ``bench/results/quality.json``) and print :func:`render`'s table: per task a row for the
   best designed controller and one for the learned (median [min-max] over the trials), and
   a line per task saying in words where learned beats designed.

``--no-learn`` measures only the trials already finished under ``--out``. ``--quick`` is a
smoke test: cartpole-regulator (learned) and dcmotor-speed (designed only), 1 trial of 2
episodes, the first 3 test starts.

Sources: the designed and learned controllers of the tasks (Riedmiller 2005, Neural fitted Q
iteration (ECML), Table 3's cart-pole regulator and its linear controller; Riedmiller, Neural RL
for Control (lecture slides): the CSTR, maglev and double cart-pole with NFQ and NFQCA); the
robustness variants and figures are loopfit's own (:mod:`loopfit.tasks.robustness`).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from loopfit.bench import quality
from loopfit.bench.executors import run_parallel, write_json
from loopfit.bench.nfq_tables import batches, run_trials
from loopfit.bench.store import default_out, publish
from loopfit.experiment.rundir import environment_info

BENCHMARK = "quality"
QUICK_TASKS = ("cartpole-regulator", "dcmotor-speed")
"""The tasks of ``--quick``: one with a learned setting, one with only a designed PID."""

render = quality.render
"""The table of stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


def _tasks(text: str | None, quick: bool, parser: argparse.ArgumentParser) -> list[str]:
    if text is None:
        return list(QUICK_TASKS) if quick else [q.task for q in quality.QUALITY_TASKS]
    names = [n.strip() for n in text.split(",") if n.strip()]
    valid = [q.task for q in quality.QUALITY_TASKS]
    unknown = [n for n in names if n not in valid]
    if unknown or not names:
        parser.error(f"--tasks: unknown {', '.join(unknown) or '(none given)'}; valid: {valid}")
    return names


def _report_batch(batch: dict) -> None:
    if "error" in batch:
        print(f"learning {batch['key']}: FAILED {batch['error']}", flush=True)
        return
    for trial in batch["trials"]:
        s = trial["summary"]
        best = f"{s['best']['cost']:.1f}@{s['best']['episode']}" if s["best"] else "-"
        state = "reused" if trial["reused"] else f"{s['wall_s']:.0f} s"
        print(f"{batch['key']} seed {trial['seed']}: best {best} ({state})", flush=True)


def _report_task(record: dict) -> None:
    if "error" in record:
        print(f"measuring {record['key']}: FAILED {record['error']}", flush=True)
    else:
        print(f"measured {record['task']}", flush=True)


def main() -> None:
    """The protocol's command line (module doc)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", help="comma-separated task names (default: all)")
    parser.add_argument("--trials", type=int, default=len(quality.RECORD_SEEDS))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument(
        "--learn",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="learn the missing trials first (--no-learn: measure the finished ones only)",
    )
    parser.add_argument("--starts", type=int, default=None, help="the first N test starts only")
    parser.add_argument("--out", type=Path, default=default_out(BENCHMARK))
    parser.add_argument(
        "--quick", action="store_true", help="2 tasks, 1 trial x 2 episodes, 3 test starts"
    )
    args = parser.parse_args()
    episodes: int | None = None
    if args.quick:
        args.trials, episodes = 1, 2
        args.starts = args.starts or 3
        args.out = args.out.with_name(args.out.name + "-quick")
    if args.trials < 1 or args.workers < 1:
        parser.error("--trials and --workers must be >= 1")
    if args.starts is not None and args.starts < 1:
        parser.error(f"--starts must be >= 1, got {args.starts}")
    names = _tasks(args.tasks, args.quick, parser)
    first = quality.RECORD_SEEDS[0]
    seeds = list(range(first, first + args.trials))
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()

    learning: dict[str, list[dict]] = {}
    if args.learn:
        jobs = []
        size = -(-args.trials // args.workers)
        for name in names:
            q = quality.quality_task(name)
            if not q.learned:
                continue
            learn_task, overrides = q.learn_overrides()
            n = episodes or q.episodes
            out = str(args.out / name)
            for b in batches(range(seeds[0], seeds[-1] + 1), size):
                jobs.append((f"{name} {b[0]}-{b[-1]}", (learn_task, b, n, out, overrides)))
        for batch in run_parallel(run_trials, jobs, args.workers, on_result=_report_batch):
            name = str(batch["key"]).split(" ")[0] if "error" in batch else None
            if name is not None:
                learning.setdefault(name, []).append({"batch": batch["key"], **batch})

    jobs = [(name, (name, str(args.out), seeds, episodes, args.starts)) for name in names]
    measured = {
        r.get("task", r.get("key")): r
        for r in run_parallel(quality.measure_task, jobs, args.workers, on_result=_report_task)
    }
    tasks = {}
    failed = {}
    for name in names:
        record = measured[name]
        record.pop("key", None)
        if "error" in record:
            failed[name] = record
            continue
        record["errors"] += [f"learning {b['batch']}: {b['error']}" for b in learning.get(name, [])]
        tasks[name] = record
    results = {
        "benchmark": BENCHMARK,
        "date": time.strftime("%Y-%m-%d"),
        "settings": {
            "tasks": names,
            "trials": args.trials,
            "seeds": seeds,
            "starts": args.starts,
            "episodes": episodes,
            "learn": args.learn,
            "quick": args.quick,
        },
        "workers": args.workers,
        "environment": environment_info(),
        "wall_s": time.perf_counter() - started,
        "order": [n for n in names if n in tasks],
        "tasks": tasks,
        "failed_tasks": failed,
    }
    write_json(args.out / "results.json", results)
    publish(args.out)
    print()
    print(render(results))
    for name, error in failed.items():
        print(f"\n{name}: measurement failed: {error['traceback']}")
    workers = f"{args.workers} worker{'s' if args.workers != 1 else ''}"
    print(f"\n{len(tasks)} tasks in {results['wall_s']:.0f} s on {workers}")


if __name__ == "__main__":
    main()
