"""`loopfit learn`: a controller learned online, or offline from stored transitions."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import typer
import yaml
from rich.table import Table

from loopfit.cli.common import console, fail, single_thread, task_named
from loopfit.cli.report import report_or_fail, trajectory_plot, write_plots
from loopfit.experiment import LearnConfig, learn, learn_offline
from loopfit.experiment.config import merged_settings
from loopfit.progress import default_columns, progress_display


def _parse_hidden(text: str) -> tuple[int, ...]:
    try:
        hidden = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        fail(f"--hidden must be comma-separated layer sizes such as 5,5; got {text!r}")
    if not hidden or any(h < 1 for h in hidden):
        fail(f"--hidden needs at least one layer size >= 1; got {text!r}")
    return hidden


_SCIENTIFIC = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _parse_settings(items: list[str]) -> dict:
    """``["critic_hidden=[20, 20]", "rprop.epochs=100"]`` as a nested dict (YAML values)."""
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
    try:
        settings = yaml.safe_load(path.read_text())
    except OSError as e:
        fail(f"cannot read --config {path}: {e.strerror or e}")
    except yaml.YAMLError as e:
        fail(f"--config {path} is not valid YAML: {e}")
    settings = settings or {}
    if not isinstance(settings, dict):
        fail(f"--config {path} must hold a mapping of LearnConfig settings, got {settings!r}")
    named = settings.pop("task", task)
    if named != task:
        fail(f"--config {path} is for task {named!r}, but the command names {task!r}")
    return settings


def _learn_settings(
    ctx: typer.Context, flags: dict[str, object], file_settings: dict, options: dict
) -> dict:
    """LearnConfig settings from the flags, a config file and ``--set``, in rising precedence.

    Flags left at their defaults give way to the file; flags given on the command line
    override it; ``--set`` values override both (for NFQ inside ``nfq``, for the other
    learners inside ``options``).
    """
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
    single_thread()
    task_obj = task_named(task)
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
        fail(str(e))
    if data is None and (select != "test" or candidates is not None):
        fail("--select and --candidates choose among offline iterations: they need --data")
    if data is not None:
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
            fail(str(e))
        _print_summary(summary)
        if summary.selection is not None:
            _print_selection(summary.selection)
        if report and plots:
            console.print(f"report: {report_or_fail(out)}")
        elif plots:
            console.print("plots: " + str(trajectory_plot(out)))
        console.print(f"run directory: {out}")
        return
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
            fail(str(e))
        except ImportError as e:
            fail(f"{e}; install the extra with: pip install 'loopfit[tensorboard]'")
    _print_summary(summary)
    if report and plots:
        console.print(f"report: {report_or_fail(out)}")
    elif plots:
        paths = write_plots(out)
        console.print("plots: " + ", ".join(str(p) for p in paths))
    console.print(f"run directory: {out}")


def _parse_candidates(text: str) -> list[int]:
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        fail(f"--candidates must be iteration numbers separated by commas, got {text!r}")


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
