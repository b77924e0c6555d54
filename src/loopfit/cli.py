"""The ``loopfit`` command line: learn, evaluate, list tasks, run benchmarks."""

from __future__ import annotations

import os
import re
import runpy
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, NoReturn

import typer
from rich.console import Console
from rich.table import Table

if TYPE_CHECKING:
    from loopfit.tasks.base import Task

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)
# tables are wide; off a terminal (pipes, CI logs) rich would fold them at 80 columns
console = Console(width=None if sys.stdout.isatty() else 200)


def _fail(message: str) -> NoReturn:
    console.print(f"[bold red]error:[/] {message}", soft_wrap=True)
    raise typer.Exit(2)


def _task_named(name: str) -> Task:
    """The registered task ``name``, or a clear error (exit code 2) naming the valid ones."""
    from loopfit.tasks import make_task

    try:
        return make_task(name)
    except KeyError as e:
        _fail(str(e.args[0]))


def _single_thread() -> None:
    """One torch thread: the NFQ networks are too small to gain from more (docs/benchmarks.md)."""
    import torch

    torch.set_num_threads(1)


@app.command("tasks")
def tasks_command() -> None:
    """List the registered tasks, one line each."""
    from loopfit.tasks import make_task, task_names

    names = task_names()
    width = max(len(n) for n in names)
    for name in names:
        try:
            description = make_task(name).description
        except Exception as error:  # an optional dependency (MuJoCo) may be missing
            description = f"(unavailable here: {error})"
        typer.echo(f"{name:<{width}}  {description}")


def _parse_hidden(text: str) -> tuple[int, ...]:
    try:
        hidden = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        _fail(f"--hidden must be comma-separated layer sizes such as 5,5; got {text!r}")
    if not hidden or any(h < 1 for h in hidden):
        _fail(f"--hidden needs at least one layer size >= 1; got {text!r}")
    return hidden


_SCIENTIFIC = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _parse_settings(items: list[str]) -> dict:
    """``["critic_hidden=[20, 20]", "rprop.epochs=100"]`` as a nested dict (YAML values)."""
    import yaml

    settings: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise typer.BadParameter(f"--set expects KEY=VALUE, got {item!r}")
        *parents, leaf = key.split(".")
        node = settings
        for parent in parents:
            node = node.setdefault(parent, {})
        parsed = yaml.safe_load(value)
        # YAML 1.1 reads 1e-5 (no dot) as a string; a number is meant
        if isinstance(parsed, str) and _SCIENTIFIC.fullmatch(parsed.strip()):
            parsed = float(parsed)
        node[leaf] = parsed
    return settings


_FLAG_KEYS: dict[str, tuple[str, ...]] = {
    "episodes": ("episodes",),
    "seed": ("seed",),
    "iterations": ("iterations_per_episode",),
    "epsilon": ("epsilon",),
    "gamma": ("gamma",),
    "train_cycles": ("train_cycles",),
    "prior": ("prior",),
    "prior_episodes": ("prior_episodes",),
    "initial_data": ("initial_data",),
    "learner": ("learner",),
    "episodes_per_round": ("episodes_per_round",),
    "greedy_per_round": ("greedy_per_round",),
    "growing_starts": ("growing_starts",),
    "hidden": ("nfq", "hidden"),
    "epochs": ("nfq", "rprop", "epochs"),
    "htg": ("nfq", "hint_to_goal_repeat"),
    "qmin": ("nfq", "qmin"),
    "reinit": ("nfq", "reinitialise"),
}
"""Each `loopfit learn` flag's place in a LearnConfig mapping (``nfq.rprop.epochs``, ...)."""


def _read_config_file(path: Path, task: str) -> dict:
    """A YAML mapping of LearnConfig settings (bench/configs/*.yaml), checked against TASK."""
    import yaml

    try:
        settings = yaml.safe_load(path.read_text())
    except OSError as e:
        _fail(f"cannot read --config {path}: {e.strerror or e}")
    except yaml.YAMLError as e:
        _fail(f"--config {path} is not valid YAML: {e}")
    settings = settings or {}
    if not isinstance(settings, dict):
        _fail(f"--config {path} must hold a mapping of LearnConfig settings, got {settings!r}")
    named = settings.pop("task", task)
    if named != task:
        _fail(f"--config {path} is for task {named!r}, but the command names {task!r}")
    return settings


def _learn_settings(
    ctx: typer.Context, flags: dict[str, object], file_settings: dict, options: dict
) -> dict:
    """LearnConfig settings from the flags, a config file and ``--set``, in rising precedence.

    Flags left at their defaults give way to the file; flags given on the command line
    override it; ``--set`` values override both (for NFQ inside ``nfq``, for the other
    learners inside ``options``).
    """
    from loopfit.experiment.config import merged_settings

    defaults: dict = {}
    given: dict = {}
    for name, value in flags.items():
        source = ctx.get_parameter_source(name)  # click's ParameterSource (typer may vendor it)
        at_default = source is None or source.name in ("DEFAULT", "DEFAULT_MAP")
        target = defaults if at_default else given
        *parents, leaf = _FLAG_KEYS[name]
        node = target
        for parent in parents:
            node = node.setdefault(parent, {})
        node[leaf] = value
    settings = merged_settings(merged_settings(defaults, file_settings), given)
    key = "nfq" if settings["learner"] == "nfq" else "options"
    settings[key] = merged_settings(settings.get(key) or {}, options)
    if settings.get("prior") is not None:
        settings["prior_episodes"] = max(settings.get("prior_episodes") or 0, 1)
    return settings


@app.command("learn")
def learn_command(
    ctx: typer.Context,
    task: Annotated[str, typer.Argument(help="registered task, see `loopfit tasks`")],
    episodes: Annotated[int, typer.Option(min=1, help="training episodes")] = 500,
    seed: Annotated[int, typer.Option(help="seed of weights, starts and exploration")] = 0,
    out: Annotated[Path | None, typer.Option(help="run directory (default runs/<task>)")] = None,
    force: Annotated[bool, typer.Option(help="overwrite an existing run directory")] = False,
    resume: Annotated[bool, typer.Option(help="continue the run stored in --out")] = False,
    hidden: Annotated[str, typer.Option(help="hidden layer sizes, e.g. 5,5")] = "5,5",
    iterations: Annotated[int, typer.Option(min=1, help="NFQ iterations per episode")] = 3,
    epochs: Annotated[int, typer.Option(min=1, help="Rprop epochs per NFQ iteration")] = 300,
    epsilon: Annotated[float, typer.Option(min=0.0, max=1.0, help="random-action rate")] = 0.0,
    gamma: Annotated[
        float | None, typer.Option(min=0.0, max=1.0, help="discount (default: the task's)")
    ] = None,
    train_cycles: Annotated[
        int | None,
        typer.Option(min=1, help="training episode length in cycles (default: the task's)"),
    ] = None,
    htg: Annotated[int, typer.Option(min=0, help="hint-to-goal repeat factor (0: off)")] = 100,
    qmin: Annotated[bool, typer.Option(help="use the Qmin heuristic")] = False,
    reinit: Annotated[bool, typer.Option(help="re-initialise weights every iteration")] = False,
    plots: Annotated[bool, typer.Option(help="write plots at the end")] = True,
    report: Annotated[
        bool, typer.Option(help="write report.html with all plots at the end (needs --plots)")
    ] = True,
    tensorboard: Annotated[
        Path | None,
        typer.Option(help="also log the per-episode metrics for TensorBoard into this folder"),
    ] = None,
    data: Annotated[
        Path | None,
        typer.Option(help="learn offline from stored transitions (a .parquet or a run folder)"),
    ] = None,
    offline_iterations: Annotated[
        int, typer.Option(min=1, help="NFQ iterations when learning offline (--data)")
    ] = 30,
    select: Annotated[
        str,
        typer.Option(
            help="with --data: test every iteration on the task's test set (test), or rank a "
            "few candidate iterations by Fitted Q Evaluation on the data (fqe)"
        ),
    ] = "test",
    candidates: Annotated[
        str | None,
        typer.Option(help="with --select fqe: the candidate iterations, e.g. 10,20,30"),
    ] = None,
    fqe_iterations: Annotated[
        int, typer.Option(min=1, help="with --select fqe: Fitted Q Evaluation iterations")
    ] = 60,
    prior: Annotated[
        str | None, typer.Option(help="collect the first episodes with lqr, pid, run:DIR, ...")
    ] = None,
    prior_episodes: Annotated[int, typer.Option(min=0, help="episodes collected by --prior")] = 0,
    initial_data: Annotated[
        Path | None, typer.Option(help="start from stored transitions (a .parquet or run folder)")
    ] = None,
    learner: Annotated[
        str,
        typer.Option(
            help="nfq, nfqca, nfvi, nfpi (batch); qlearning, sarsa, rbfq, reinforce, ddpg"
        ),
    ] = "nfq",
    option: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="a learner setting KEY=VALUE (YAML value, dotted keys): an NFQConfig field "
            "for nfq (average=3, rprop.weight_decay=1e-5, q_form=per_action), the learner's "
            "settings otherwise; it overrides the flags above",
        ),
    ] = None,
    episodes_per_round: Annotated[
        int, typer.Option(min=1, help="episodes collected between relearning (batch sampling)")
    ] = 1,
    greedy_per_round: Annotated[
        int, typer.Option(min=0, help="of those, how many run greedily (the rest explore)")
    ] = 0,
    growing_starts: Annotated[
        int, typer.Option(min=0, help="episodes over which the start set grows to full size")
    ] = 0,
    config_file: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="YAML of LearnConfig settings (as bench/configs/*.yaml); flags given on the "
            "command line and --set override it",
        ),
    ] = None,
) -> None:
    """Learn a controller for TASK with a batch learner and iterative collection (or offline)."""
    from loopfit.experiment import LearnConfig, learn

    _single_thread()
    task_obj = _task_named(task)
    out = out or Path("runs") / task
    flags = {
        "episodes": episodes,
        "seed": seed,
        "iterations": iterations,
        "epsilon": epsilon,
        "gamma": gamma,
        "train_cycles": train_cycles,
        "prior": prior,
        "prior_episodes": prior_episodes,
        "initial_data": None if initial_data is None else str(initial_data),
        "learner": learner,
        "episodes_per_round": episodes_per_round,
        "greedy_per_round": greedy_per_round,
        "growing_starts": growing_starts,
        "hidden": list(_parse_hidden(hidden)),
        "epochs": epochs,
        "htg": htg,
        "qmin": qmin,
        "reinit": reinit,
    }
    file_settings = {} if config_file is None else _read_config_file(config_file, task)
    settings = _learn_settings(ctx, flags, file_settings, _parse_settings(option or []))
    try:
        config = LearnConfig.from_dict({**settings, "task": task})
    except (TypeError, ValueError) as e:
        _fail(str(e))
    if data is None and (select != "test" or candidates is not None):
        _fail("--select and --candidates choose among offline iterations: they need --data")
    if data is not None:
        from loopfit.experiment import learn_offline

        try:
            summary = learn_offline(
                config,
                data,
                out,
                offline_iterations,
                force=force,
                select=select,
                candidates=None if candidates is None else _parse_candidates(candidates),
                fqe_iterations=fqe_iterations,
            )
        except (FileExistsError, FileNotFoundError, FloatingPointError, ValueError) as e:
            _fail(str(e))
        _print_summary(summary)
        if summary.selection is not None:
            _print_selection(summary.selection)
        if report and plots:
            console.print(f"report: {_write_report(out)}")
        elif plots:
            console.print("plots: " + str(_trajectory_plot(out)))
        console.print(f"run directory: {out}")
        return
    from loopfit.progress import default_columns, progress_display

    successes = 0
    with progress_display(*default_columns("cost", "successes", "first", "best")) as progress:
        bar = None
        if progress is not None:
            bar = progress.add_task(
                "episode", total=config.episodes, cost="-", successes="0", first="-", best="-"
            )

        def on_episode(r) -> None:
            nonlocal successes
            successes += bool(r.evaluation and r.evaluation.success)
            if progress is None or bar is None:
                return
            s = r.summary
            progress.update(
                bar,
                completed=r.episode,
                cost=f"{r.episode_cost:.2f}",
                successes=str(successes),
                first=str(s.first_success.episode) if s.first_success else "-",
                best=f"{s.best.cost:.1f}@{s.best.episode}" if s.best else "-",
            )

        try:
            summary = learn(
                config,
                out,
                force=force,
                resume=resume,
                callback=on_episode,
                task=task_obj,
                tensorboard=tensorboard,
            )
        except (FileExistsError, FileNotFoundError, FloatingPointError, ValueError) as e:
            _fail(str(e))
        except ImportError as e:
            _fail(f"{e}; install the extra with: pip install 'loopfit[tensorboard]'")
    _print_summary(summary)
    if report and plots:
        console.print(f"report: {_write_report(out)}")
    elif plots:
        paths = write_plots(out)
        console.print("plots: " + ", ".join(str(p) for p in paths))
    console.print(f"run directory: {out}")


def _write_report(path: Path) -> Path:
    from loopfit.report.reports import write_report

    try:
        return write_report(path)
    except (FileNotFoundError, ValueError) as e:
        _fail(str(e))
    raise AssertionError  # unreachable


@app.command("report")
def report_command(
    path: Annotated[
        Path, typer.Argument(help="a run directory, a compare folder or a benchmark's results")
    ],
    out: Annotated[
        Path | None, typer.Option(help="where to write (default: PATH/report.html)")
    ] = None,
) -> None:
    """Write report.html for a run, a comparison or a benchmark: one self-contained page."""
    from loopfit.report.reports import write_report

    _single_thread()
    try:
        page = write_report(path, out)
    except (FileNotFoundError, ValueError) as e:
        _fail(str(e))
    console.print(f"report: {page}")


def write_plots(run_dir: Path) -> list[Path]:
    """Learning curve and test trajectories (learned beside LQR) of a run directory."""
    from loopfit.experiment import LearnConfig, RunDirectory
    from loopfit.report import plot_learning_curve

    run = RunDirectory(run_dir)
    run.plots.mkdir(exist_ok=True)
    task_name = LearnConfig.load(run.config).task
    curve = plot_learning_curve(run.metrics, run.plots / "learning_curve.png", task_name)
    return [curve, _trajectory_plot(run_dir)]


def _trajectory_plot(run_dir: Path) -> Path:
    """Test trajectories of a run's policy beside LQR (where the plant has one)."""
    from loopfit.control.baselines import baseline_controllers
    from loopfit.experiment import LearnConfig, RunDirectory
    from loopfit.report import plot_test_trajectories
    from loopfit.tasks import make_task

    run = RunDirectory(run_dir)
    run.plots.mkdir(exist_ok=True)
    task = make_task(LearnConfig.load(run.config).task)
    config = LearnConfig.load(run.config)
    which = "best" if run.best_network.exists() else "latest"
    controllers = {f"{config.learner.upper()} ({which})": run.load_controller("best")}
    baselines = baseline_controllers(task)
    if "LQR" in baselines:
        controllers["LQR"] = baselines["LQR"]
    starts = task.test_start_states(3)
    return plot_test_trajectories(
        task, controllers, starts, min(task.test_cycles, 300), run.plots / "test_trajectories.png"
    )


def _parse_candidates(text: str) -> list[int]:
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        _fail(f"--candidates must be iteration numbers separated by commas, got {text!r}")


def _print_selection(selection: dict) -> None:
    table = Table(title="policy chosen by Fitted Q Evaluation (no test used)")
    for col in ("iteration", "FQE path cost", "chosen"):
        table.add_column(col)
    for iteration, cost in sorted(selection["ranking"]):
        mark = "yes" if iteration == selection["chosen_iteration"] else ""
        table.add_row(str(iteration), f"{cost:.4g}", mark)
    console.print(table)
    test = selection["test"]
    if test["cost"] is None:  # the test stopped in the cycle of the first failure
        outcome = (
            f"no success, stopped at the first failure ({test['failures']} starts failed in "
            "that cycle)"
        )
    else:
        verdict = "success" if test["success"] else "no success"
        outcome = f"{verdict}, {test['failures']} failures, cost {test['cost']:.4g}"
        outcome += " (as in the table above)"
    console.print(f"check on the test set: {outcome}")


def _print_summary(summary) -> None:
    table = Table(
        title=f"{summary.task}, seed {summary.seed}: {summary.episodes} episodes, "
        f"{summary.cycles_total} cycles, {summary.wall_s:.0f} s wall"
    )
    for col in ("policy", "episode", "cycles", "interaction time", "cost"):
        table.add_column(col)
    for label, rec in (("first successful", summary.first_success), ("best", summary.best)):
        if rec is None:
            table.add_row(label, "none", "", "", "")
        else:
            table.add_row(
                label,
                str(rec.episode),
                str(rec.cycles),
                f"{rec.interaction_time_s:.1f} s",
                f"{rec.cost:.1f}",
            )
    console.print(table)


@app.command("collect")
def collect_command(
    task: Annotated[str, typer.Argument(help="registered task name (see `loopfit tasks`)")],
    episodes: Annotated[
        int | None,
        typer.Option(
            min=1, help="training episodes to collect (default 50; with --resume: as started)"
        ),
    ] = None,
    controller: Annotated[
        str,
        typer.Option(
            help="random (uniform over the actions), uniform (over the input bounds, "
            "continuous), pid, lqr, run:DIR[:which], ..."
        ),
    ] = "random",
    epsilon: Annotated[
        float, typer.Option(min=0.0, max=1.0, help="share of random actions beside it")
    ] = 0.0,
    seed: Annotated[int, typer.Option(help="seed of the start states and random actions")] = 0,
    cycles: Annotated[
        int | None, typer.Option(min=1, help="cycles per episode (default: the task's)")
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="folder for the data (default: data/TASK)")
    ] = None,
    force: Annotated[bool, typer.Option(help="replace a non-empty output folder")] = False,
    resume: Annotated[
        bool, typer.Option(help="continue the collection in the output folder (same settings)")
    ] = False,
) -> None:
    """Collect episodes under a fixed controller, without learning, for `learn --data`."""
    from loopfit.experiment import collect

    _single_thread()
    task_obj = _task_named(task)
    out = out or Path("data") / task
    try:
        done = collect(task_obj, out, episodes, controller, seed, epsilon, cycles, force, resume)
    except (FileExistsError, FileNotFoundError, ValueError) as e:
        _fail(str(e))
    console.print(
        f"{done.episodes} episodes of {task} under {controller}: {done.cycles} cycles "
        f"({done.interaction_time_s:.1f} s of interaction), {done.failures} ended in failure"
    )
    console.print(
        f"data: {out / 'transitions.parquet'} (learn from it: loopfit learn {task} --data {out})"
    )


@app.command("eval")
def eval_command(
    run_dir: Annotated[Path, typer.Argument(help="a run directory written by `loopfit learn`")],
    which: Annotated[str, typer.Option(help="best or latest network")] = "best",
) -> None:
    """Evaluate a run's policy on its task's test set, beside the designed controllers."""
    from loopfit.control.baselines import baseline_controllers
    from loopfit.experiment import LearnConfig, RunDirectory
    from loopfit.metrics import evaluate
    from loopfit.tasks import make_task

    _single_thread()
    run = RunDirectory(run_dir)
    if not run.config.exists():
        _fail(f"{run_dir} is not a run directory (no config.yaml)")
    try:
        learned = run.load_controller(which)
    except (FileNotFoundError, ValueError) as e:
        _fail(str(e))
    config = LearnConfig.load(run.config)
    task = make_task(config.task)
    table = Table(
        title=f"{task.name}: {task.n_test_starts} test starts x {task.test_cycles} cycles"
    )
    for col in ("controller", "success", "failures", "ended in goal", "mean cycles outside goal"):
        table.add_column(col)
    for label, controller in {
        f"{config.learner.upper()} ({which})": learned,
        **baseline_controllers(task),
    }.items():
        ev = evaluate(task, controller)
        table.add_row(
            label,
            "yes" if ev.success else "no",
            str(ev.failures),
            str(ev.ended_in_goal),
            f"{ev.mean_cycles_outside_goal:.1f}",
        )
    console.print(table)


@app.command("compare")
def compare_command(
    task_name: Annotated[str, typer.Argument(help="registered task, see `loopfit tasks`")],
    controllers: Annotated[
        str, typer.Option(help="comma-separated: lqr, linear, pid, pid:FILE.json, run:DIR")
    ] = "lqr,linear",
    starts: Annotated[int | None, typer.Option(help="test starts (default: all)")] = None,
    cycles: Annotated[int | None, typer.Option(help="cycles per episode")] = None,
    variable: Annotated[
        str | None, typer.Option(help="state variable for errors and step-response figures")
    ] = None,
    target: Annotated[float | None, typer.Option(help="its target (default: goal centre)")] = None,
    after_cycle: Annotated[int, typer.Option(help="errors counted from this cycle on")] = 0,
    discrete: Annotated[
        bool, typer.Option(help="map continuous controllers onto the task's action set")
    ] = False,
    plots: Annotated[int, typer.Option(help="overlay plots of the first N test starts")] = 3,
    out: Annotated[Path, typer.Option(help="folder for comparison.json and plots")] = Path(
        "runs/compare"
    ),
    report: Annotated[bool, typer.Option(help="write report.html into --out")] = True,
) -> None:
    """Run controllers on a task's test set side by side: statistics table and overlay plots."""
    import json

    from loopfit.experiment.compare import compare, resolve_controller
    from loopfit.report import plot_comparison
    from loopfit.tasks import make_task

    _single_thread()
    try:
        task = make_task(task_name)
        resolved = dict(resolve_controller(task, spec.strip()) for spec in controllers.split(","))
        if variable is not None:
            task.plant.state_index(variable)
        test_starts = task.test_start_states(starts)
        rows = compare(task, resolved, test_starts, cycles, variable, target, after_cycle, discrete)
    except (KeyError, ValueError, FileNotFoundError) as e:
        _fail(str(e).strip("'\""))
    table = Table(title=f"{task.name}: {len(test_starts)} test starts")
    columns = ["controller", "failure rate", "ended in goal", "cycles outside goal", "mean cost"]
    if variable is not None:
        columns += [
            f"{variable} error mean / max",
            "rise [s]",
            "settling [s]",
            "overshoot [%]",
            "steady-state error",
            "input variation",
        ]
    for col in columns:
        table.add_column(col)
    for row in rows:
        s = row.statistics
        cells = [
            row.label,
            f"{s.failure_rate:.3f}",
            f"{s.ended_in_goal:.3f}",
            f"{s.mean_cycles_outside_goal:.1f}",
            f"{s.mean_cost:.3f}",
        ]
        if variable is not None:
            r = row.response
            cells += [
                f"{s.error_mean:.3g} / {s.error_max:.3g}",
                f"{r['rise_time_s']:.2f}",
                f"{r['settling_time_s']:.2f}",
                f"{r['overshoot_percent']:.1f}",
                f"{r['steady_state_error']:.3g}",
                f"{r['input_total_variation']:.3g}",
            ]
        table.add_row(*cells)
    console.print(table)
    out.mkdir(parents=True, exist_ok=True)
    record = {
        "task": task.name,
        "starts": len(test_starts),
        "variable": variable,
        "controllers": {r.label: {**r.statistics.as_dict(), **r.response} for r in rows},
    }
    (out / "comparison.json").write_text(json.dumps(record, indent=2))
    trajectories = {r.label: r.trajectories for r in rows}
    paths = [
        plot_comparison(task, trajectories, k, out / f"compare_start{k}.png")
        for k in range(min(plots, len(test_starts)))
    ]
    console.print(f"written: {out / 'comparison.json'}" + "".join(f", {p}" for p in paths))
    if report:
        console.print(f"report: {_write_report(out)}")


def _find_bench_script(name: str) -> Path:
    from loopfit.bench.executors import find_bench_script

    try:
        return find_bench_script(name)
    except FileNotFoundError as e:
        _fail(str(e))
    raise AssertionError  # unreachable


@app.command("bench", context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
def bench_command(
    ctx: typer.Context,
    name: Annotated[
        str, typer.Argument(help="list, run NAME, or a benchmark's NAME (its script's options)")
    ],
) -> None:
    """Benchmarks: `bench list`, `bench run NAME [--trials N] [--workers K] [--out DIR]
    [--quick] [--ray [ADDRESS]]`, `bench report [--check]` (docs/benchmarks.md's tables from
    the stored results), or `bench NAME ...` with the script's own options."""
    if name == "list":
        _bench_list()
        return
    args = list(ctx.args)
    if name == "report":
        _bench_report(args)
        return
    if name == "run":
        if not args or args[0].startswith("-"):
            _fail("bench run needs a benchmark name; `loopfit bench list` names them")
        name, args = args[0], _bench_run_arguments(args[0], args[1:])
    script = _find_bench_script(name)
    sys.argv = [str(script), *args]
    os.environ.setdefault("PYTHONHASHSEED", "0")
    runpy.run_path(str(script), run_name="__main__")


def _bench_report(args: list[str]) -> None:
    """`bench report [--check] [DOC]`: regenerate DOC's tables from the stored results."""
    from loopfit.bench.tables import blocks, update

    check = "--check" in args
    rest = [a for a in args if a != "--check"]
    if any(a.startswith("-") for a in rest) or len(rest) > 1:
        _fail(f"bench report takes [--check] [DOC], got {' '.join(args)}")
    doc = Path(rest[0]) if rest else Path("docs/benchmarks.md")
    if not doc.exists():
        _fail(f"no document {doc}")
    try:
        stale = update(doc, check=check)
    except (FileNotFoundError, ValueError) as e:
        _fail(str(e))
    n = len(blocks(doc.read_text()))
    if check:
        if stale:
            console.print(f"{doc}: tables differ from the stored results; run loopfit bench report")
            raise typer.Exit(1)
        console.print(f"{doc}: all {n} generated tables match the stored results")
    else:
        console.print(f"{doc}: {n} tables " + ("rewritten" if stale else "already current"))


def _bench_list() -> None:
    from loopfit.bench.protocols import PROTOCOLS

    table = Table(title=f"{len(PROTOCOLS)} benchmark protocols (loopfit bench run NAME)")
    for column in ("name", "published figure", "what", "trials"):
        table.add_column(column)
    for p in PROTOCOLS:
        table.add_row(p.name, p.source, p.summary, p.trials_option or "-")
    console.print(table)


def _bench_run_arguments(name: str, args: list[str]) -> list[str]:
    """The script's arguments for `bench run NAME`'s uniform options (the rest pass on)."""
    from loopfit.bench.protocols import protocol, script_arguments

    try:
        p = protocol(name)
    except KeyError as e:
        _fail(str(e.args[0]))
    values: dict[str, object] = {"quick": False}
    extra: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        key, _, inline = arg.partition("=")
        if key in ("--trials", "--workers", "--out"):
            value = inline if inline else (args[i + 1] if i + 1 < len(args) else None)
            if value is None:
                _fail(f"{key} needs a value")
            i += 1 if inline else 2
            try:
                values[key[2:]] = value if key == "--out" else int(value)
            except ValueError:
                _fail(f"{key} must be an integer, got {value!r}")
            continue
        if arg == "--quick":
            values["quick"] = True
        elif key == "--ray":
            address = inline or (
                args[i + 1] if i + 1 < len(args) and not args[i + 1].startswith("-") else ""
            )
            if address and not inline:
                i += 1
            from loopfit.bench.executors import EXECUTOR_ENV

            os.environ[EXECUTOR_ENV] = f"ray:{address}" if address else "ray"
        else:
            extra.append(arg)
        i += 1
    try:
        return script_arguments(p, extra=extra, **values)  # type: ignore[arg-type]
    except ValueError as e:
        _fail(str(e))
    raise AssertionError  # unreachable


@app.command("tune")
def tune_command(
    task: Annotated[str, typer.Argument(help="task to tune on, e.g. pole-balance")],
    learner: Annotated[str, typer.Option(help="learner whose settings are searched")] = "nfq",
    trials: Annotated[int, typer.Option(min=1, help="settings to try (finished, in all)")] = 20,
    episodes: Annotated[int, typer.Option(min=1, help="episodes per learning run")] = 50,
    seeds: Annotated[int, typer.Option(min=1, help="learning runs per setting")] = 1,
    workers: Annotated[int, typer.Option(min=1, help="worker processes")] = 1,
    seed: Annotated[int, typer.Option(help="seed of the sampler")] = 0,
    out: Annotated[
        Path | None, typer.Option(help="study folder (default runs/tune/<task>)")
    ] = None,
    executor: Annotated[
        str, typer.Option(help="local (worker processes), ray, or ray:ADDRESS")
    ] = "local",
) -> None:
    """Search a learner's settings with Optuna: minimise the episodes to the first success."""
    from loopfit.bench.tune import tune

    _single_thread()
    _task_named(task)
    out = out or Path("runs") / "tune" / task
    try:
        result = tune(
            task,
            learner,
            trials,
            out,
            episodes=episodes,
            seeds=seeds,
            workers=workers,
            seed=seed,
            executor=executor,
        )
    except (ValueError, ImportError) as e:
        _fail(str(e))
    table = Table(title=f"{task}, {learner}: {result.finished} trials in {out / 'study.db'}")
    for column in ("trial", "episodes to first success (mean)", "settings"):
        table.add_column(column)
    ranked = sorted((t for t in result.study.trials if t.value is not None), key=lambda t: t.value)
    for t in ranked[:10]:
        table.add_row(
            str(t.number), f"{t.value:.1f}", ", ".join(f"{k}={v}" for k, v in t.params.items())
        )
    console.print(table)
    if result.best_overrides:
        console.print(f"best setting: {out / 'best.yaml'} (value {result.best_value:.1f})")


@app.command("peers")
def peers_command(
    install: Annotated[
        list[str] | None,
        typer.Option("--install", help="build this peer's environment (repeatable): d3rlpy, ..."),
    ] = None,
    root: Annotated[Path, typer.Option(help="where the peer environments live")] = Path(
        ".venv-peers"
    ),
) -> None:
    """List the peers that run in environments of their own, or build them (--install)."""
    from loopfit.peers.env import PEER_ENVIRONMENTS, peer_environment

    for name in install or []:
        try:
            env = peer_environment(name)
        except ValueError as e:
            _fail(str(e))
        console.print(f"building {env.path(root)} (pip, several minutes the first time) ...")
        try:
            console.print(f"ready: {env.ensure(root)}")
        except (RuntimeError, OSError) as e:
            _fail(str(e))
    table = Table(title=f"peer environments under {root}")
    for column in ("peer", "installs", "state"):
        table.add_column(column)
    for name, env in PEER_ENVIRONMENTS.items():
        installs = "; ".join(" ".join(step) for step in env.steps)
        table.add_row(name, installs, "ready" if env.is_ready(root) else "not built")
    console.print(table)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
