"""NFQ 2005's iterative-learning tables (Table 2 mountain car, Table 3 cart-pole regulator).

The protocol of both tables: N trials, each one ``loopfit learn`` run with its own seed in its
own worker process, writing a full run directory ``<out>/trial-NNN``; per trial the first
successful and the best policy (episode, cycles, interaction time, cost); over the trials the
mean / best / worst episode and the mean cycles, time and cost, beside the paper's row, with the
task's designed controllers measured on the same test set. A trial whose run directory holds a
finished summary is not run again (an interrupted benchmark resumes); one that raises is
reported with its error and the others go on. The protocols' scripts
(:mod:`loopfit.bench.scripts.nfq_mountaincar` and the others of that family) hold the published
figures and their recorded settings and call :func:`main`; :func:`render` is their table.
"""

from __future__ import annotations

import argparse
import copy
import os
import re
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

from loopfit.bench import arithmetic
from loopfit.bench.executors import read_json, run_parallel, write_json
from loopfit.bench.store import default_out, publish
from loopfit.control.baselines import baseline_controllers
from loopfit.experiment import LearnConfig, RunDirectory
from loopfit.experiment.lockstep import learn_many
from loopfit.experiment.rundir import environment_info
from loopfit.metrics import evaluate
from loopfit.tasks import make_task

T = TypeVar("T")


def run_trials(task: str, seeds: list[int], episodes: int, out: str, overrides: dict) -> dict:
    """The learning runs of ``task`` with ``seeds``, in lockstep (one worker's batch).

    Each seed's run directory is ``<out>/trial-NNN``; a finished one (its summary covers
    ``episodes``) is reused, an interrupted one resumed. Returns ``{"trials": [{"seed",
    "summary", "reused"}, ...], "wall_s": ...}``, the batch's wall time covering every trial
    it ran (lockstep trials share it; each summary's own ``wall_s`` is its time in the batch).
    """
    started = time.perf_counter()
    records = {o["seed"]: o for o in finished_trials(Path(out), seeds, episodes)}
    todo = [seed for seed in seeds if seed not in records]
    if todo:
        runs = [RunDirectory(Path(out) / f"trial-{seed:03d}") for seed in todo]
        configs = [
            LearnConfig.from_dict({**overrides, "task": task, "episodes": episodes, "seed": seed})
            for seed in todo
        ]
        resume = [run.config.exists() and run.transitions.exists() for run in runs]
        summaries = learn_many(
            configs, [run.path for run in runs], resume=resume, force=[not r for r in resume]
        )
        for seed, summary in zip(todo, summaries, strict=True):
            records[seed] = {"seed": seed, "summary": summary.to_dict(), "reused": False}
    return {"trials": [records[seed] for seed in seeds], "wall_s": time.perf_counter() - started}


def batches(items: Sequence[T], size: int) -> list[list[T]]:
    """``items`` (seeds, trials) in consecutive lockstep batches of at most ``size``."""
    return [list(items[i : i + size]) for i in range(0, len(items), size)]


def finished_trials(out: Path, seeds: Sequence[int], episodes: int) -> list[dict]:
    """Summaries of the trials under ``out`` that ran all ``episodes``."""

    outcomes = []
    for seed in seeds:
        run = RunDirectory(out / f"trial-{seed:03d}")
        if run.summary.exists():
            summary = run.load_summary()
            if summary.episodes >= episodes:
                outcomes.append({"seed": seed, "summary": summary.to_dict(), "reused": True})
    return outcomes


def baseline_rows(task_name: str) -> dict[str, dict[str, Any]]:
    """The task's designed controllers on its test set."""

    task = make_task(task_name)
    rows = {}
    for name, controller in baseline_controllers(task).items():
        ev = evaluate(task, controller)
        rows[name] = {
            "success": ev.success,
            "failures": ev.failures,
            "mean_cycles_outside_goal": ev.mean_cycles_outside_goal,
        }
    return rows


def policy_statistics(records: list[dict]) -> dict | None:
    """Mean / best / worst episode and mean cycles, time and cost of policy records."""
    if not records:
        return None
    ep = np.array([r["episode"] for r in records], float)
    return {
        "episodes": (float(ep.mean()), int(ep.min()), int(ep.max())),
        "cycles": float(np.mean([r["cycles"] for r in records])),
        "time_s": float(np.mean([r["interaction_time_s"] for r in records])),
        "cost": float(np.mean([r["cost"] for r in records])),
    }


def _fmt_time(seconds: float) -> str:
    return f"{int(seconds // 60)} min {round(seconds % 60):02d} s"


def _paper_time(value: Any) -> str:
    """A published interaction time: seconds as "m min ss s", a phrase ("< 60 s") as given."""
    if value is None:
        return ""
    return value if isinstance(value, str) else _fmt_time(value)


def _paper_cell(value: Any, fmt: str = "{}") -> str:
    if value is None:
        return ""
    if isinstance(value, (tuple, list)):
        return " / ".join(str(v) for v in value)
    return fmt.format(value)


def table(results: dict, paper: dict) -> str:
    """The published rows beside ours, then the designed controllers, as Markdown.

    ``paper`` holds ``first`` and ``best`` rows (``episodes`` as avg / best / worst or one
    number, ``cycles``, ``time_s``, ``cost``; a missing figure is left blank or the row left
    out), an optional ``source`` label (default "NFQ 2005") and an optional
    ``linear_cycles_outside_goal``.
    """
    source = paper.get("source", "NFQ 2005")
    lines = [
        "| policy | source | episodes avg / best / worst | cycles | interaction time | cost |",
        "|---|---|---|---|---|---|",
    ]
    for key, label in (("first", "first successful policy"), ("best", "best policy")):
        p = paper.get(key)
        if p:
            time_s = p.get("time_s")
            lines.append(
                f"| {label} | {source} | {_paper_cell(p.get('episodes'))} | "
                f"{_paper_cell(p.get('cycles'))} | "
                f"{_paper_time(time_s)} | {_paper_cell(p.get('cost'))} |"
            )
        ours = results["ours"][key]
        if ours is None:
            lines.append(f"| {label} | loopfit | no successful trial | | | |")
        else:
            e = ours["episodes"]
            lines.append(
                f"| {label} | loopfit | {e[0]:.1f} / {e[1]} / {e[2]} | {ours['cycles']:.1f} | "
                f"{_fmt_time(ours['time_s'])} | {ours['cost']:.1f} |"
            )
    finished = results.get("finished_trials", results["trials"])
    of = "" if finished == results["trials"] else f" finished, of {results['trials']} requested"
    lines += [
        "",
        f"successful trials: {results['successful_trials']} / {finished}{of}"
        f" (failed to run: {len(results['errors'])})",
    ]
    if not results["baselines"] and "linear_cycles_outside_goal" not in paper:
        return "\n".join(lines)
    lines += [
        "",
        "| designed controller | success | failures | mean cycles outside goal |",
        "|---|---|---|---|",
    ]
    if "linear_cycles_outside_goal" in paper:
        lines.append(
            f"| linear, NFQ 2005 (paper) | yes | 0 | {paper['linear_cycles_outside_goal']} |"
        )
    for name, row in results["baselines"].items():
        lines.append(
            f"| {name} (loopfit) | {'yes' if row['success'] else 'no'} | "
            f"{row['failures']} | {row['mean_cycles_outside_goal']:.1f} |"
        )
    return "\n".join(lines)


def render(results: dict) -> str:
    """:func:`table` of stored results, beside the published rows they hold (``paper``), and
    the run's time against its arithmetic lower bound where it was measured."""
    text = table(results, results.get("paper") or {})
    bound = results.get("arithmetic")
    if not bound:
        return text
    return text + "\n\n" + bound_line(results["wall_s"], bound)


def bound_line(wall_s: float, bound: dict) -> str:
    """The run's wall time beside its lower bound (:mod:`loopfit.bench.arithmetic`)."""
    return (
        f"wall time {_fmt_time(wall_s)}; arithmetic lower bound on {bound['cores']} cores "
        f"{_fmt_time(bound['bound_s'])} (fits: {bound['fit_gflop']:,.0f} GFLOP at the "
        f"{bound['matmul_peak_gflop_s']:.1f} GFLOP/s matrix-product peak, "
        f"{_fmt_time(bound['fits_s'])}; complete tests: {bound['test_state_cycles']:.3g} plant "
        f"steps at {bound['plant_step_ns']:.0f} ns, {_fmt_time(bound['tests_s'])})"
    )


def measured_bound(task: str, out: Path, seeds: range, cores: int) -> dict | None:
    """The arithmetic lower bound of the finished NFQ trials under ``out``, with this
    machine's rates measured now (``None`` for other learners or without a finished trial)."""
    works = []
    for seed in seeds:
        run = RunDirectory(out / f"trial-{seed:03d}")
        if not run.summary.exists():
            continue
        config = LearnConfig.load(run.config)
        if config.learner != "nfq" or config.settings.optimiser != "rprop":
            return None
        works.append(arithmetic.trial_work(run.path))
    if not works:
        return None
    flop_s = arithmetic.matmul_peak(repeats=10)
    step_s = arithmetic.plant_step_seconds(make_task(task))
    return arithmetic.lower_bound(works, flop_s, step_s, cores)


def _leading_number(value: Any) -> float | None:
    """The first number of a published cell ("90 (good)", "70.95 / 10 / 243", 46), if any."""
    if isinstance(value, int | float):
        return float(value)
    match = re.search(r"[-+]?\d+(?:\.\d+)?", str(value)) if value is not None else None
    return float(match.group()) if match else None


def published_comparison(results: dict) -> tuple[list[dict], str]:
    """Episodes to the first successful policy, per trial, beside the published figure.

    The rows of :func:`loopfit.report.plots.plot_benchmark_vs_published` and its y label;
    trials without a successful policy are left out (the table counts them).
    """
    firsts = [
        t["summary"]["first_success"]["episode"]
        for t in results.get("per_trial", [])
        if t.get("summary", {}).get("first_success")
    ]
    paper = results.get("paper", {}).get("first") or {}
    if not firsts:
        return [], ""
    label = f"first successful policy ({len(firsts)} of {len(results['per_trial'])} trials)"
    row = {
        "label": label,
        "ours": firsts,
        "published": _leading_number(paper.get("episodes")),
        "lower_is_better": True,
    }
    return [row], "training episodes"


def _report(batch: dict) -> None:
    if "error" in batch:
        print(f"trials {batch['key']}: FAILED {batch['error']}", flush=True)
        return
    for outcome in batch["trials"]:
        _report_trial(outcome)


def _report_trial(outcome: dict) -> None:
    s = outcome["summary"]
    first = s["first_success"]["episode"] if s["first_success"] else "-"
    best = f"{s['best']['cost']:.1f}@{s['best']['episode']}" if s["best"] else "-"
    print(
        f"trial {outcome['seed']}: first success {first}, best {best}, {s['wall_s']:.0f} s",
        flush=True,
    )


def main(
    benchmark: str,
    task: str,
    paper: dict,
    default_episodes: int,
    default_trials: int = 20,
    setting: dict | None = None,
    setting_file: str | None = None,
) -> None:
    """Command line of an iterative-table benchmark (see the module doc).

    ``setting`` holds the LearnConfig overrides used when ``--config`` is not given (the
    recorded setting of the benchmark), ``setting_file`` the YAML in the repository that
    records it with its reasons (named in ``--help``).
    """
    parser = argparse.ArgumentParser(description=f"iterative learning benchmark, {task}")
    parser.add_argument("--trials", type=int, default=default_trials)
    parser.add_argument("--episodes", type=int, default=default_episodes)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument(
        "--batch",
        type=int,
        default=None,
        help="trials per lockstep batch, one batch at a time per worker "
        "(default: the trials shared evenly over the workers)",
    )
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=default_out(benchmark))
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="YAML with LearnConfig overrides (learner, options, gamma, ...)"
        + (f"; default: the recorded setting, {setting_file}" if setting is not None else ""),
    )
    parser.add_argument("--quick", action="store_true", help="2 trials x 5 episodes, smoke test")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: tabulate the finished trials found under --out",
    )
    args = parser.parse_args()
    if args.quick:
        args.trials, args.episodes = 2, 5
        args.out = args.out.with_name(args.out.name + "-quick")
    if args.trials < 1 or args.episodes < 1 or args.workers < 1:
        parser.error("--trials, --episodes and --workers must be >= 1")
    if args.batch is not None and args.batch < 1:
        parser.error(f"--batch must be >= 1, got {args.batch}")
    overrides: dict = copy.deepcopy(setting or {})
    if args.config is not None:
        overrides = yaml.safe_load(args.config.read_text()) or {}
    # a configuration may name a variant of the benchmark's task (the same test set and
    # success criterion, another learning cost: double-cartpole-balance-tanh2, say)
    task = overrides.pop("task", task)
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    seeds = range(args.first_seed, args.first_seed + args.trials)
    size = args.batch or -(-args.trials // args.workers)
    if args.report_only:
        outcomes = finished_trials(args.out, seeds, args.episodes)
        stored = read_json(args.out / "results.json", {})
        batch_wall_s = stored.get("batch_wall_s", [])
        size = stored.get("batch", 1)
    else:
        jobs = [
            (f"{b[0]}-{b[-1]}", (task, b, args.episodes, str(args.out), overrides))
            for b in batches(seeds, size)
        ]
        done = run_parallel(run_trials, jobs, args.workers, on_result=_report)
        outcomes = [t for batch in done if "error" not in batch for t in batch["trials"]]
        outcomes += [batch for batch in done if "error" in batch]
        batch_wall_s = [batch["wall_s"] for batch in done if "error" not in batch]
    outcomes.sort(key=lambda o: (o.get("seed") is None, o.get("seed", 0), str(o.get("key"))))
    summaries = [o["summary"] for o in outcomes if "summary" in o]

    results = {
        "benchmark": benchmark,
        "task": task,
        "date": time.strftime("%Y-%m-%d"),
        "trials": args.trials,
        "episodes": args.episodes,
        "workers": args.workers,
        "batch": size,
        "batch_wall_s": batch_wall_s,
        "overrides": overrides,
        "environment": environment_info(),
        "wall_s": time.perf_counter() - started,
        "trial_wall_s": [s["wall_s"] for s in summaries],
        "finished_trials": len(summaries),
        "successful_trials": sum(s["first_success"] is not None for s in summaries),
        "ours": {
            "first": policy_statistics(
                [s["first_success"] for s in summaries if s["first_success"]]
            ),
            "best": policy_statistics([s["best"] for s in summaries if s["best"]]),
        },
        "paper": paper,
        "baselines": baseline_rows(task),
        "errors": [o for o in outcomes if "error" in o],
        "per_trial": outcomes,
    }
    if args.report_only:
        results["wall_s"] = stored.get("wall_s", results["wall_s"])
        if stored.get("arithmetic"):
            results["arithmetic"] = stored["arithmetic"]
    elif not args.quick:
        cores = min(args.workers, os.cpu_count() or 1)
        results["arithmetic"] = measured_bound(task, args.out, seeds, cores)
    write_json(args.out / "results.json", results)
    publish(args.out)
    print()
    print(render(results))
    print(
        f"\n{len(summaries)} finished trials in lockstep batches of {size}: "
        f"{sum(batch_wall_s):.0f} s of batch wall time together, "
        f"this command {results['wall_s']:.0f} s on {args.workers} workers"
    )
