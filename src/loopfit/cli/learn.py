"""`loopfit learn`: a controller learned online, or offline from stored transitions.

The options that land in the :class:`~loopfit.experiment.LearnConfig` are written once, in
:data:`SHORTHANDS` (a flag and its place in the configuration mapping), and generated into the
command's options; the learner's other settings come through ``--set KEY=VALUE`` (dotted keys
into its settings dataclass) and ``--config FILE``.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
from collections.abc import Callable
from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Annotated, Any

import typer
import yaml
from rich.table import Table

from loopfit.cli.common import (
    OUTPUT_ERRORS,
    console,
    fail,
    parse_settings,
    put_setting,
    single_thread,
    task_named,
)
from loopfit.cli.report import report_or_fail, trajectory_plot, write_plots
from loopfit.experiment import LearnConfig, learn, learn_many, learn_offline
from loopfit.experiment.config import merged_settings, setting_differences, upgraded
from loopfit.experiment.lockstep import seeds_summary
from loopfit.experiment.recommended import RECOMMENDATIONS, Recommendation, recommendation
from loopfit.experiment.rundir import atomic_write_text
from loopfit.experiment.verdict import versus_designed
from loopfit.progress import default_columns, progress_display
from loopfit.report.reports import REPORT_STARTS


def _parse_hidden(text: str) -> tuple[int, ...]:
    try:
        hidden = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        fail(f"--hidden must be comma-separated layer sizes such as 5,5; got {text!r}")
    if not hidden or any(h < 1 for h in hidden):
        fail(f"--hidden needs at least one layer size >= 1; got {text!r}")
    return hidden


@dataclass(frozen=True)
class Shorthand:
    """A `loopfit learn` flag that sets one place of the LearnConfig mapping.

    ``path`` is dotted from the mapping's top: a LearnConfig field (``iterations_per_episode``)
    or a place in the learner's settings (``settings.rprop.epochs``), which a learner without it
    refuses, naming its valid settings. A flag left out sets nothing: the file of ``--config``
    or the dataclass's default holds.
    """

    flag: str
    path: str
    type: Any
    help: str
    min: float | None = None
    max: float | None = None
    convert: Callable[[Any], Any] | None = None

    @property
    def name(self) -> str:
        return self.flag.replace("-", "_")


SHORTHANDS: tuple[Shorthand, ...] = (
    Shorthand("episodes", "episodes", int, "training episodes", min=1),
    Shorthand("seed", "seed", int, "run seed (weights, starts, exploration, Adam's shuffling)"),
    Shorthand(
        "learner",
        "learner",
        str,
        "nfq, nfqca, nfvi, nfpi (batch); qlearning, sarsa, rbfq, reinforce, ddpg (online)",
    ),
    Shorthand("iterations", "iterations_per_episode", int, "learner iterations per round", min=1),
    Shorthand("epsilon", "epsilon", float, "exploration (random-action rate)", min=0.0, max=1.0),
    Shorthand("gamma", "gamma", float, "discount (default: the task's)", min=0.0, max=1.0),
    Shorthand(
        "train-cycles", "train_cycles", int, "training episode length (default: the task's)", min=1
    ),
    Shorthand("prior", "prior", str, "collect the first episodes with lqr, pid, run:DIR, ..."),
    Shorthand("prior-episodes", "prior_episodes", int, "episodes collected by --prior", min=0),
    Shorthand(
        "initial-data",
        "initial_data",
        Path,
        "start from stored transitions (.parquet or run)",
        convert=str,
    ),
    Shorthand(
        "episodes-per-round", "episodes_per_round", int, "episodes between relearning", min=1
    ),
    Shorthand(
        "greedy-per-round", "greedy_per_round", int, "of those, how many run greedily", min=0
    ),
    Shorthand(
        "growing-starts", "growing_starts", int, "episodes over which the start set grows", min=0
    ),
    Shorthand(
        "hidden",
        "settings.hidden",
        str,
        "hidden layer sizes, e.g. 5,5 (NFQ: 5,5)",
        convert=_parse_hidden,
    ),
    Shorthand("epochs", "settings.rprop.epochs", int, "Rprop epochs per fit (NFQ: 300)", min=1),
    Shorthand(
        "htg",
        "settings.hint_to_goal_repeat",
        int,
        "hint-to-goal repeat, 0: off (NFQ: 100)",
        min=0,
    ),
    Shorthand("qmin", "settings.qmin", bool, "use the Qmin heuristic (NFQ: off)"),
    Shorthand("reinit", "settings.reinitialise", bool, "fresh weights every fit (NFQ: off)"),
)
"""Every `loopfit learn` flag that sets a LearnConfig value, with its place in the mapping."""


def _default_help(shorthand: Shorthand) -> str:
    """The flag's help, with the LearnConfig default for a top-level field."""
    known = {f.name: f for f in fields(LearnConfig)}
    field = known.get(shorthand.path)
    if field is None or field.default is MISSING or field.default is None:
        return shorthand.help
    default = field.default
    if isinstance(default, bool) or not isinstance(default, int | float | str):
        return shorthand.help
    return f"{shorthand.help} (default {default})"


def _option(shorthand: Shorthand) -> inspect.Parameter:
    """The typer option of ``shorthand``: not given, it is None (and sets nothing)."""
    decl = (
        f"--{shorthand.flag}/--no-{shorthand.flag}"
        if shorthand.type is bool
        else f"--{shorthand.flag}"
    )
    limits = {k: v for k, v in (("min", shorthand.min), ("max", shorthand.max)) if v is not None}
    option = typer.Option(decl, help=_default_help(shorthand), show_default=False, **limits)
    return inspect.Parameter(
        shorthand.name,
        inspect.Parameter.KEYWORD_ONLY,
        default=None,
        annotation=Annotated[shorthand.type | None, option],
    )


def _with_shorthands(command: Callable[..., None]) -> Callable[..., None]:
    """``command`` (taking the shorthands as ``**given``) with a signature that names each one
    as a typer option."""
    signature = inspect.signature(command, eval_str=True)
    fixed = [p for p in signature.parameters.values() if p.kind is not p.VAR_KEYWORD]
    command.__signature__ = signature.replace(  # type: ignore[attr-defined]
        parameters=[*fixed, *(_option(s) for s in SHORTHANDS)]
    )
    return command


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


def learn_settings(file_settings: dict, given: dict[str, Any], options: dict) -> dict:
    """The LearnConfig mapping of a config file, the shorthand flags given and ``--set``, in
    rising precedence: flags override the file, ``--set`` (the learner's settings) both.
    ``given`` maps a shorthand's name to its value (None: not given)."""
    try:
        settings = upgraded(file_settings)
    except ValueError as e:
        fail(str(e))
    for shorthand in SHORTHANDS:
        value = given.get(shorthand.name)
        if value is not None:
            put_setting(
                settings, shorthand.path, shorthand.convert(value) if shorthand.convert else value
            )
    settings["settings"] = merged_settings(dict(settings.get("settings") or {}), options)
    if settings.get("prior") is not None:
        settings["prior_episodes"] = max(settings.get("prior_episodes") or 0, 1)
    return settings


def names_a_setting(given: dict[str, Any], options: list[str]) -> bool:
    """Whether the command names a learner or a learner setting of its own (``--learner``, a
    flag into the learner's settings such as ``--hidden``, or ``--set``)."""
    if options or given.get("learner") is not None:
        return True
    return any(given.get(s.name) is not None for s in SHORTHANDS if s.path.startswith("settings."))


def chosen_recommendation(
    task: str,
    recommended: bool | None,
    *,
    config_file: Path | None,
    data: Path | None,
    given: dict[str, Any],
    options: list[str],
) -> Recommendation | None:
    """The recommendation that ``loopfit learn TASK`` starts from, ``None`` for none.

    ``recommended`` True takes it (flags and ``--set`` then change it), False never; ``None``
    (neither flag) takes it when the command names no setting of its own: no ``--config``, no
    ``--data``, no learner or learner setting (:func:`names_a_setting`).
    """
    found = recommendation(task)
    if recommended is None:
        own = config_file is not None or data is not None or names_a_setting(given, options)
        return None if own else found
    if not recommended:
        return None
    if config_file is not None:
        fail("give either --config or --recommended, not both")
    if found is None:
        having = ", ".join(r.task for r in RECOMMENDATIONS)
        fail(f"--recommended: task {task!r} has no recommended setting; tasks with one: {having}")
    return found


def _learn_command(
    task: Annotated[str, typer.Argument(help="registered task, see `loopfit tasks`")],
    out: Annotated[Path | None, typer.Option(help="run directory (default runs/<task>)")] = None,
    force: Annotated[bool, typer.Option(help="overwrite an existing run directory")] = False,
    resume: Annotated[bool, typer.Option(help="continue the run stored in --out")] = False,
    config_file: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="YAML of LearnConfig settings (as bench/configs/*.yaml); flags given on the "
            "command line and --set override it",
        ),
    ] = None,
    option: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="a setting of the learner, KEY=VALUE (YAML value, dotted keys into its "
            "settings dataclass): average=3, rprop.weight_decay=1e-5, q_form=per_action for "
            "nfq; it overrides the flags",
        ),
    ] = None,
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
        int, typer.Option(min=1, help="learner iterations when learning offline (--data)")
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
    seeds: Annotated[
        str | None,
        typer.Option(
            help="learn with these seeds in lockstep (0-9 or 0,3,5), one run directory "
            "<out>/seed-<k> each, and <out>/seeds.json over them"
        ),
    ] = None,
    recommended: Annotated[
        bool | None,
        typer.Option(
            "--recommended/--no-recommended",
            help="start from the task's recommended setting, the one of the quality table "
            "(default: when no --config, --data, --learner, learner flag or --set is given); "
            "--no-recommended: the learner's own defaults, as the papers",
            show_default=False,
        ),
    ] = None,
    **given: Any,
) -> None:
    """Learn a controller for TASK with a batch learner and iterative collection (or offline)."""
    single_thread()
    task_named(task)
    out = out or Path("runs") / task
    if resume and seeds is None and data is None:
        if force:
            fail("choose either --force (start afresh) or --resume (continue), not both")
        config = _resumed_config(task, out, recommended, config_file, given, option or [])
        console.print(f"resuming {out}: {config.task}, to {config.episodes} episodes")
    else:
        config = _new_config(task, recommended, config_file, data, given, option or [])
    task_obj = task_named(config.task)
    if data is None and (select != "test" or candidates is not None):
        fail("--select and --candidates choose among offline iterations: they need --data")
    if seeds is not None:
        if given.get("seed") is not None:
            fail("give either --seed or --seeds, not both")
        if data is not None or tensorboard is not None:
            fail(
                "--seeds runs the learning loop per seed; it takes neither --data nor --tensorboard"
            )
        _learn_seeds(config, out, _parse_seeds(seeds), force=force, resume=resume)
        return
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
        except OUTPUT_ERRORS as e:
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
        except OUTPUT_ERRORS as e:
            fail(str(e))
        except ImportError as e:
            fail(f"{e}; install the extra with: pip install 'loopfit[tensorboard]'")
    _print_summary(summary)
    if report and plots:
        sentence = versus_designed(out, REPORT_STARTS)
        if sentence is not None:
            console.print(f"on the first {REPORT_STARTS} test starts: {sentence}")
        console.print(f"report: {report_or_fail(out)}")
    elif plots:
        paths = write_plots(out)
        console.print("plots: " + ", ".join(str(p) for p in paths))
    console.print(f"run directory: {out}")


learn_command = _with_shorthands(_learn_command)


def _new_config(
    task: str,
    recommended: bool | None,
    config_file: Path | None,
    data: Path | None,
    given: dict[str, Any],
    options: list[str],
) -> LearnConfig:
    """The LearnConfig of a new run: the recommendation or the ``--config`` file, then the
    flags and ``--set`` (:func:`learn_settings`)."""
    chosen = chosen_recommendation(
        task, recommended, config_file=config_file, data=data, given=given, options=options
    )
    if chosen is not None:
        file_settings, learn_task = chosen.overrides(), chosen.learn_task
        console.print(
            f"setting: recommended for {task}: {chosen.summary} "
            "(--no-recommended: the learner's defaults)"
        )
    else:
        learn_task = task
        file_settings = {} if config_file is None else _read_config_file(config_file, task)
    task_named(learn_task)
    settings = learn_settings(file_settings, given, parse_settings(options))
    try:
        return LearnConfig.from_dict({**settings, "task": learn_task})
    except (TypeError, ValueError) as e:
        fail(str(e))


def _resumed_config(
    task: str,
    out: Path,
    recommended: bool | None,
    config_file: Path | None,
    given: dict[str, Any],
    options: list[str],
) -> LearnConfig:
    """The LearnConfig a ``--resume`` goes on with: the run's own (``config.yaml``), with the
    episodes given (default: the run's). Every setting the command names (TASK, flags,
    ``--set``, ``--config``, ``--recommended``) must equal the run's: the error names each
    that differs, with both values."""
    stored_file = out / "config.yaml"
    if not stored_file.exists():
        fail(f"--resume: {out} holds no run to continue ({stored_file} does not exist)")
    try:
        stored = LearnConfig.load(stored_file)
    except (OSError, TypeError, ValueError, yaml.YAMLError) as e:
        fail(f"--resume: cannot read {stored_file}: {e}")
    learned_on = {stored.task, task_named(stored.task).judged_on}
    if task not in learned_on:
        fail(f"--resume: TASK {task!r} differs from the run's {stored.task!r} ({stored_file})")
    if recommended:
        chosen = recommendation(task)
        file_settings = {} if chosen is None else chosen.overrides()
    else:
        file_settings = {} if config_file is None else _read_config_file(config_file, task)
    requested = learn_settings(file_settings, given, parse_settings(options))
    requested.pop("episodes", None)
    changed = setting_differences(requested, stored.as_dict())
    if changed:
        fail(
            f"--resume keeps the settings {out} was started with; only --episodes may change: "
            + "; ".join(changed)
        )
    episodes = given.get("episodes") or stored.episodes
    return dataclasses.replace(stored, episodes=int(episodes))


def _parse_seeds(text: str) -> list[int]:
    """``0-9`` (a range, both ends included) or ``0,3,5`` (a list), or lists of both."""
    seeds: list[int] = []
    try:
        for part in (p.strip() for p in text.split(",")):
            first, sep, last = part.partition("-")
            seeds += list(range(int(first), int(last) + 1)) if sep else [int(part)]
    except ValueError:
        seeds = []
    if not seeds or len(set(seeds)) != len(seeds) or min(seeds) < 0:
        fail(
            f"--seeds got {text!r}; give distinct seeds >= 0 as a range such as 0-9 or a list "
            "such as 0,3,5"
        )
    return seeds


def _learn_seeds(
    config: LearnConfig, out: Path, seeds: list[int], *, force: bool, resume: bool
) -> None:
    """``config`` learned with every seed of ``seeds`` in lockstep (``<out>/seed-<k>``), the
    summary over them written to ``<out>/seeds.json`` and printed."""
    configs = [dataclasses.replace(config, seed=seed) for seed in seeds]
    outs = [out / f"seed-{seed}" for seed in seeds]
    done = dict.fromkeys(range(len(seeds)), 0)
    with progress_display(*default_columns()) as progress:
        bar = None
        if progress is not None:
            bar = progress.add_task(f"{len(seeds)} seeds", total=config.episodes * len(seeds))

        def on_round(k: int, r) -> None:
            done[k] = r.episode
            if progress is not None and bar is not None:
                progress.update(bar, completed=sum(done.values()))

        try:
            summaries = learn_many(configs, outs, force=force, resume=resume, callback=on_round)
        except OUTPUT_ERRORS as e:
            fail(str(e))
    summary = seeds_summary(summaries)
    atomic_write_text(out / "seeds.json", json.dumps(summary, indent=2))
    _print_seeds(config.task, summary)
    console.print(f"run directories: {out}/seed-<k> (plots: loopfit report {out}/seed-<k>)")
    console.print(f"summary over seeds: {out / 'seeds.json'}")


def _print_seeds(task: str, summary: dict) -> None:
    """The table of ``seeds.json``: per seed, then median, min and max over seeds."""
    table = Table(title=f"{task}: {summary['successes']} of {summary['trials']} seeds succeeded")
    for col in ("seed", "episodes", "first success (episode)", "best cost"):
        table.add_column(col)

    def cell(value: float | None, form: str) -> str:
        return "none" if value is None else format(value, form)

    for row in summary["seeds"]:
        best = cell(row["best_cost"], ".1f")
        if row["best_episode"] is not None:
            best += f" @{row['best_episode']}"
        table.add_row(
            str(row["seed"]), str(row["episodes"]), cell(row["first_success_episode"], "g"), best
        )
    first, best = summary["over_seeds"]["first_success_episode"], summary["over_seeds"]["best_cost"]
    for stat in ("median", "min", "max"):
        table.add_row(stat, "", cell(first[stat], "g"), cell(best[stat], ".1f"))
    console.print(table)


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
