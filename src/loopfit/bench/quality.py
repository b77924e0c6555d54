"""The quality table: per task, the best designed controller beside loopfit's best learned one.

Every figure is measured on the task's fixed test set (``task.test_start_states()``,
``task.test_cycles``, the task's noise drawn from ``default_rng(task.test_seed)`` as
:func:`loopfit.experiment.compare.compare` and :func:`loopfit.metrics.evaluate` draw it), so the
rows of one task are comparable and a rerun gives the same figures:

* on the nominal task (:func:`controller_figures`): failures, mean cycles outside the goal,
  episodes that end in the goal, the mean summed cost, the median absolute steady-state error
  and the median rise and settling time of the task's response variable
  (:func:`loopfit.metrics.trajectory_metrics`; NaN where the task defines no step, or where a
  median over the episodes has no finite value), and the mean input total variation per test
  episode (:func:`loopfit.metrics.total_variation` of the actions; the CSTR's actions are its
  heating increments);
* on each robustness variant (:func:`loopfit.tasks.robustness.robustness_variants`: the main
  parameter +-30 %, sensor noise of 1 % of each observed range, one cycle of input delay):
  failures and mean cycles outside the goal. Every controller is built for the *nominal* task
  and runs unchanged on the variants (that is the test; the delayed task's plant state holds
  the input queue, its observation is the nominal one).

Several controllers of one task run in one batched closed loop per task variant (each in its
own block of rows with its own Generator, :func:`loopfit.metrics.evaluate_many`), so each gets
exactly the figures it gets alone.

*Designed* controllers are whatever :func:`loopfit.control.baselines.baseline_controllers`
gives (plus the profile's PID preset if it is missing there); the best one has the fewest
failures, then the fewest mean cycles outside the goal (then the lowest mean cost: tasks
without a goal). *Learned* controllers are the best policies (``RunDirectory.load_controller
("best")``, the latest where a trial found no successful policy) of the trials of the task's
recorded setting (:class:`QualityTask`), seeds :data:`RECORD_SEEDS`; the table shows their
median over the trials with the spread (min-max). The physical limit
(:mod:`loopfit.bench.scripts.physical_limit`) is read from the results store where it was run.
The protocol is :mod:`loopfit.bench.scripts.quality`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.bench.store import COMPACT_DIR, RESULTS_FILE, store_root
from loopfit.control.base import Controller, stack_controllers
from loopfit.control.baselines import PID_LABEL, baseline_controllers
from loopfit.control.presets import pid_preset
from loopfit.experiment import RunDirectory
from loopfit.experiment.recommended import recommendation
from loopfit.loop import Trajectories, run_episodes
from loopfit.metrics import (
    Evaluation,
    evaluate_many,
    smaller,
    total_variation,
    trajectory_metrics,
)
from loopfit.tasks import make_task, robustness_variants
from loopfit.tasks.base import Task

__all__ = [
    "QUALITY_TASKS",
    "RECORD_SEEDS",
    "ControllerFigures",
    "QualityTask",
    "best_designed",
    "controller_figures",
    "controllers_figures",
    "designed_controllers",
    "generic_label",
    "learned_entry",
    "physical_limit",
    "quality_task",
    "spread",
    "trials_summary",
]

RECORD_SEEDS: tuple[int, ...] = tuple(range(1000, 1005))
"""The seeds of the recorded learning trials. Settings are chosen on pilot seeds (0..99); the
table's trials run on these, which no pilot used."""


@dataclass(frozen=True)
class QualityTask:
    """One task of the quality table, as plain data.

    ``variable`` is the state variable whose step response gives the rise and settling time and
    the steady-state error, moving to ``target`` (``None``: the goal's centre in that variable,
    as :func:`loopfit.metrics.trajectory_metrics` takes it); ``variable=None`` where no step
    defines them. ``setting`` holds the LearnConfig overrides of the learned controller (a
    ``task`` among them names the variant of the task to learn on: the same test set, another
    learning cost) and ``episodes`` its number of episodes; ``None``: not learned yet. The same
    setting, with its reasons, is ``bench/configs/quality-<task>.yaml`` (:attr:`setting_file`;
    a test keeps the two equal).
    """

    task: str
    variable: str | None = None
    target: float | None = None
    setting: Mapping[str, Any] | None = field(default=None, hash=False)
    episodes: int | None = None

    def __post_init__(self) -> None:
        if (self.setting is None) != (self.episodes is None):
            raise ValueError(
                f"quality task {self.task!r}: give a learned setting and its episodes together "
                f"(setting {'set' if self.setting is not None else 'None'}, "
                f"episodes {self.episodes!r})"
            )
        if self.episodes is not None and self.episodes < 1:
            raise ValueError(f"quality task {self.task!r}: episodes must be >= 1")

    @property
    def learned(self) -> bool:
        """Whether the task has a learned setting."""
        return self.setting is not None

    @property
    def setting_file(self) -> str | None:
        """The repository's YAML of the setting (overrides and ``episodes``), if any."""
        return f"bench/configs/quality-{self.task}.yaml" if self.learned else None

    def learn_overrides(self) -> tuple[str, dict[str, Any]]:
        """The task to learn on and the LearnConfig overrides without it."""
        overrides = dict(self.setting or {})
        return str(overrides.pop("task", self.task)), overrides


def _recommended(task: str, variable: str | None, target: float | None) -> QualityTask:
    """The quality task of ``task`` learned with its recommended setting, where it has one."""
    found = recommendation(task)
    if found is None:
        return QualityTask(task, variable, target)
    return QualityTask(task, variable, target, found.setting, found.episodes)


QUALITY_TASKS: tuple[QualityTask, ...] = (
    _recommended("cartpole-regulator", "x", 0.0),
    # balancing from near the upright, no goal box: no step response
    _recommended("double-cartpole-balance", None, None),
    # the reactor temperature, to the goal band's centre (the steady state)
    _recommended("cstr-temperature", "x2", None),
    _recommended("maglev-regulator", "e", 0.0),
    _recommended("dcmotor-speed", "E", 0.0),
    _recommended("dcmotor-speed-tracking", "E", 0.0),
    _recommended("quadrotor-altitude", "z_err", 0.0),
    _recommended("aircraft-pitch", "theta", 0.2),
    _recommended("bus-suspension", "y1", 0.0),
    _recommended("underwater-vehicle", "v", 4.0),
    _recommended("mobile-robot-positioning", "e", 0.0),
)
"""The tasks of the quality table, in its order."""


def quality_task(name: str) -> QualityTask:
    """The quality table's record of task ``name``; a clear error naming the valid ones."""
    for q in QUALITY_TASKS:
        if q.task == name:
            return q
    raise KeyError(
        f"no quality-table task {name!r}; valid: {', '.join(q.task for q in QUALITY_TASKS)}"
    )


def designed_controllers(task: Task) -> dict[str, Controller]:
    """The task's designed controllers: :func:`baseline_controllers`, and the profile's PID
    preset where there is one and they do not include it."""
    found = dict(baseline_controllers(task))
    if task.profile.pid is not None and PID_LABEL not in found:
        found[PID_LABEL] = pid_preset(task)
    return found


def generic_label(label: str, parameter: str | None) -> str:
    """A robustness variant's label with the task's main parameter named ``parameter``, so
    that one column of the table holds every task's "+30 %" (``"mass_pole_kg +30 %"`` ->
    ``"parameter +30 %"``)."""
    if parameter and label.startswith(parameter + " "):
        return "parameter" + label[len(parameter) :]
    return label


def _nan_to_none(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _none_to_nan(value: float | None) -> float:
    return math.nan if value is None else float(value)


FIGURES = (
    "failures",
    "ended_in_goal",
    "mean_cycles_outside_goal",
    "mean_cost",
    "steady_state_error",
    "rise_time_s",
    "settling_time_s",
    "input_total_variation",
)
"""The nominal figures of :class:`ControllerFigures`, in the order of a summary."""


@dataclass(frozen=True)
class ControllerFigures:
    """One controller's figures on a task's test set (module doc); NaN: undefined.

    ``robustness`` maps each variant's label to its ``failures`` and
    ``mean_cycles_outside_goal``.
    """

    episodes: int
    failures: int
    ended_in_goal: int
    mean_cycles_outside_goal: float
    mean_cost: float
    steady_state_error: float
    rise_time_s: float
    settling_time_s: float
    input_total_variation: float
    robustness: dict[str, dict[str, float]] = field(default_factory=dict, hash=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: NaN becomes ``None``."""
        data = asdict(self)
        for key, value in data.items():
            if isinstance(value, float):
                data[key] = _nan_to_none(value)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ControllerFigures:
        """The figures of :meth:`as_dict` (``None`` back to NaN)."""
        data = dict(data)
        for key in FIGURES[2:]:  # the float figures
            data[key] = _none_to_nan(data[key])
        return cls(**data)


def _median(values: Sequence[float]) -> float:
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    return float(np.median(finite)) if finite.size else math.nan


def _nominal_figures(
    task: Task,
    evaluation: Evaluation,
    mean_cost: float,
    trajectories: Trajectories,
    variable: str | None,
    target: float | None,
) -> dict[str, Any]:
    variation = [
        total_variation(trajectories.actions[k, :length]) if length else 0.0
        for k, length in enumerate(trajectories.lengths)
    ]
    response = {
        "steady_state_error": math.nan,
        "rise_time_s": math.nan,
        "settling_time_s": math.nan,
    }
    if variable is not None:
        metrics = trajectory_metrics(task, trajectories, variable, target)
        response = {
            "steady_state_error": _median([abs(m.steady_state_error) for m in metrics]),
            "rise_time_s": _median([m.rise_time_s for m in metrics]),
            "settling_time_s": _median([m.settling_time_s for m in metrics]),
        }
    return {
        "episodes": evaluation.n_episodes,
        "failures": evaluation.failures,
        "ended_in_goal": evaluation.ended_in_goal,
        "mean_cycles_outside_goal": evaluation.mean_cycles_outside_goal,
        "mean_cost": mean_cost,
        **response,
        "input_total_variation": float(np.mean(variation)),
    }


def _starts(task: Task, starts: int | None) -> np.ndarray:
    all_starts = task.test_start_states()
    if starts is None:
        return all_starts
    if starts < 1:
        raise ValueError(f"starts must be >= 1 (the first N test starts), got {starts}")
    return all_starts[:starts]


def controllers_figures(
    task: Task,
    controllers: Mapping[str, Controller],
    variants: Mapping[str, Task] | None = None,
    variable: str | None = None,
    target: float | None = None,
    starts: int | None = None,
) -> dict[str, ControllerFigures]:
    """The figures (module doc) of each of ``controllers``, all built for ``task``.

    One batched closed loop on ``task`` (trajectories recorded) and one per variant of
    ``variants`` (label -> task, :func:`~loopfit.tasks.robustness.robustness_variants`), every
    controller in its own block with the Generator ``default_rng(test_seed)``, so each gets
    what it gets alone. ``starts``: the first N test starts only (a smoke test). Stateful
    controllers must be distinct objects.
    """
    labels = list(controllers)
    if not labels:
        return {}
    chosen = _starts(task, starts)
    B, K = len(chosen), len(labels)
    sizes = [B] * K
    rollout = run_episodes(
        task,
        stack_controllers([controllers[label] for label in labels], sizes),
        np.tile(chosen, (K, 1)),
        task.test_cycles,
        record_transitions=False,
        record_trajectories=True,
        groups=sizes,
        rng=[np.random.default_rng(task.test_seed) for _ in labels],
    )
    assert rollout.trajectories is not None
    whole = rollout.trajectories
    nominal = {}
    for k, label in enumerate(labels):
        rows = slice(k * B, (k + 1) * B)
        stats = rollout.stats[rows]
        trajectories = Trajectories(
            whole.states[rows], whole.actions[rows], whole.lengths[rows], whole.dt_s
        )
        nominal[label] = _nominal_figures(
            task,
            Evaluation.from_stats(task, stats, complete=True),
            float(stats.total_cost.mean()),
            trajectories,
            variable,
            target,
        )
    robustness: dict[str, dict[str, dict[str, float]]] = {label: {} for label in labels}
    for name, variant in (variants or {}).items():
        evaluations = evaluate_many(
            variant, [controllers[label] for label in labels], _starts(variant, starts)
        )
        for label, evaluation in zip(labels, evaluations, strict=True):
            robustness[label][name] = {
                "failures": evaluation.failures,
                "mean_cycles_outside_goal": evaluation.mean_cycles_outside_goal,
            }
    return {
        label: ControllerFigures(**nominal[label], robustness=robustness[label]) for label in labels
    }


def controller_figures(
    task: Task,
    controller: Controller,
    variants: Mapping[str, Task] | None = None,
    variable: str | None = None,
    target: float | None = None,
    starts: int | None = None,
) -> ControllerFigures:
    """The figures of one controller (:func:`controllers_figures`)."""
    return controllers_figures(
        task, {"controller": controller}, variants, variable, target, starts
    )["controller"]


def best_designed(figures: Mapping[str, ControllerFigures | Mapping[str, Any]]) -> str | None:
    """The best designed controller's label: the fewest failures, then the fewest mean cycles
    outside the goal, then the lowest mean cost; ``None`` for none."""

    def key(label: str) -> tuple[float, float, float]:
        f = figures[label]
        f = f.as_dict() if isinstance(f, ControllerFigures) else f
        return (
            f["failures"],
            _none_to_nan(f["mean_cycles_outside_goal"]),
            _none_to_nan(f["mean_cost"]),
        )

    return min(figures, key=key) if figures else None


def spread(values: Sequence[float | None]) -> dict[str, float | int | None] | None:
    """Median, min and max of the finite ``values`` and how many there were (``None`` if
    none is finite)."""
    finite = np.array([v for v in values if v is not None and math.isfinite(v)], float)
    if finite.size == 0:
        return None
    return {
        "median": float(np.median(finite)),
        "min": float(finite.min()),
        "max": float(finite.max()),
        "of": int(finite.size),
    }


def _policy_record(summary: Any) -> tuple[str, int, float]:
    """Which policy a trial's record measures, its episode and its interaction time."""
    best = summary.best
    if best is not None:
        return "best", best.episode, float(best.interaction_time_s)
    # no successful policy: load_controller("best") gives the latest, after all the interaction
    return "latest", summary.episodes, summary.cycles_total * make_task(summary.task).plant.dt_s


def learned_entries(
    qtask: QualityTask,
    run_dirs: Sequence[str | Path],
    task: Task | None = None,
    variants: Mapping[str, Task] | None = None,
    starts: int | None = None,
) -> list[dict[str, Any]]:
    """The records of learning trials (:func:`learned_entry`), measured in one batched loop
    per task variant; a trial whose run cannot be read gets an ``error`` record instead."""
    task = task or make_task(qtask.task)
    entries: dict[int, dict[str, Any]] = {}
    controllers: dict[str, Controller] = {}
    for k, run_dir in enumerate(run_dirs):
        run = RunDirectory(run_dir)
        try:
            summary = run.load_summary()
            controllers[str(k)] = run.load_controller("best", task)
        except (OSError, ValueError, KeyError) as error:
            entries[k] = {"run": str(run_dir), "error": f"{type(error).__name__}: {error}"}
            continue
        policy, episode, interaction = _policy_record(summary)
        entries[k] = {
            "seed": summary.seed,
            "run": str(run_dir),
            "policy": policy,
            "episode": episode,
            "interaction_time_s": interaction,
        }
    figures = controllers_figures(task, controllers, variants, qtask.variable, qtask.target, starts)
    for key, found in figures.items():
        entries[int(key)]["figures"] = found.as_dict()
    return [entries[k] for k in range(len(run_dirs))]


def learned_entry(
    qtask: QualityTask,
    run_dir: str | Path,
    task: Task | None = None,
    variants: Mapping[str, Task] | None = None,
    starts: int | None = None,
) -> dict[str, Any]:
    """One learning trial's record: its best policy (``RunDirectory.load_controller("best")``,
    the latest where it found no successful one), the episode it comes from, its interaction
    time (the run's summary) and its figures on ``task`` (default: ``qtask``'s) and
    ``variants``."""
    return learned_entries(qtask, [run_dir], task, variants, starts)[0]


def trials_summary(entries: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """Median and spread (:func:`spread`) over the trials' records (:func:`learned_entry`) of
    every figure, of the interaction time and of each variant's figures; ``None`` for none."""
    entries = [e for e in entries if "figures" in e]
    if not entries:
        return None
    figures = [e["figures"] for e in entries]
    out: dict[str, Any] = {key: spread([f[key] for f in figures]) for key in FIGURES}
    out["interaction_time_s"] = spread([e["interaction_time_s"] for e in entries])
    out["trials"] = len(entries)
    out["without_success"] = sum(e["policy"] != "best" for e in entries)
    out["robustness"] = {
        label: {
            key: spread([f["robustness"][label][key] for f in figures])
            for key in ("failures", "mean_cycles_outside_goal")
        }
        for label in figures[0]["robustness"]
    }
    return out


def _limit_candidates(task_name: str, store: Path, compact_dir: Path) -> list[Path]:
    return [
        store / "physical-limit" / RESULTS_FILE,
        store / f"physical-limit-{task_name}" / RESULTS_FILE,
        compact_dir / "physical-limit.json",
        compact_dir / f"physical-limit-{task_name}.json",
    ]


def physical_limit(
    task_name: str,
    store: str | Path | None = None,
    compact_dir: str | Path = COMPACT_DIR,
) -> dict[str, Any] | None:
    """The physical limit of ``task_name`` where ``loopfit bench physical-limit`` stored it.

    Looks in the results store (``physical-limit`` or ``physical-limit-<task>``) and then in the
    compact files, for a run of this task; returns the mean of the fewest cycles to the first
    entry into the goal over the starts solved, on how many of how many (the first N test
    starts), the LQR's mean cycles outside the goal on the solved starts, and the file read;
    ``None`` where none is stored.
    """
    root = Path(store) if store is not None else store_root()
    for path in _limit_candidates(task_name, root, Path(compact_dir)):
        if not path.exists():
            continue
        data = json.loads(path.read_text())
        if data.get("settings", {}).get("task") != task_name:
            continue
        per_start = data.get("per_start", [])
        solved = [r for r in per_start if r.get("first_entry") is not None]
        if not solved:
            return {"mean_first_entry": None, "solved": 0, "starts": len(per_start),
                    "lqr_on_solved": None, "source": str(path)}  # fmt: skip
        return {
            "mean_first_entry": float(np.mean([r["first_entry"] for r in solved])),
            "solved": len(solved),
            "starts": len(per_start),
            "lqr_on_solved": float(np.mean([r["lqr_cycles_outside_goal"] for r in solved])),
            "source": str(path),
        }
    return None


def trial_dir(out: str | Path, task_name: str, seed: int) -> Path:
    """Where the trial of ``task_name`` with ``seed`` learns: ``<out>/<task>/trial-<seed>``."""
    return Path(out) / task_name / f"trial-{seed:03d}"


def finished_runs(out: str | Path, task_name: str, seeds: Sequence[int], episodes: int) -> list:
    """The run directories of the trials of ``task_name`` that ran all ``episodes``."""
    found = []
    for seed in seeds:
        run = RunDirectory(trial_dir(out, task_name, seed))
        if run.summary.exists() and run.load_summary().episodes >= episodes:
            found.append(run.path)
    return found


def measure_task(
    name: str,
    out: str | Path,
    seeds: Sequence[int],
    episodes: int | None = None,
    starts: int | None = None,
) -> dict[str, Any]:
    """Everything the table holds of task ``name``: its designed controllers' figures and the
    best of them, the learned trials found under ``out`` (those that ran ``episodes``, default
    the setting's), and the physical limit where it is stored."""
    qtask = quality_task(name)
    task = make_task(name)
    parameter = task.profile.main_parameter
    record: dict[str, Any] = {
        "task": name,
        "variable": qtask.variable,
        "target": qtask.target,
        "main_parameter": parameter,
        "has_goal": task.goal is not None,
        "test_starts": len(_starts(task, starts)),
        "test_cycles": task.test_cycles,
        "errors": [],
    }
    try:
        variants = {
            generic_label(label, parameter): variant
            for label, variant in robustness_variants(task).items()
        }
    except ValueError as error:  # a task that names no main parameter or observation ranges
        variants = {}
        record["errors"].append(f"no robustness variants: {error}")
    record["variants"] = list(variants)
    designed = controllers_figures(
        task, designed_controllers(task), variants, qtask.variable, qtask.target, starts
    )
    record["designed"] = {label: f.as_dict() for label, f in designed.items()}
    record["best_designed"] = best_designed(designed)
    record["learned"] = None
    if qtask.learned:
        assert qtask.episodes is not None
        episodes = episodes or qtask.episodes
        learn_task, overrides = qtask.learn_overrides()
        runs = finished_runs(out, name, seeds, episodes)
        entries = learned_entries(qtask, runs, task, variants, starts) if runs else []
        record["learned"] = {
            "learner": str(overrides.get("learner", "nfq")),
            "learn_task": learn_task,
            "setting_file": qtask.setting_file,
            "episodes": episodes,
            "seeds": list(seeds),
            "trials": entries,
            "summary": trials_summary(entries),
        }
    record["physical_limit"] = physical_limit(name)
    return record


# ---------------------------------------------------------------------------------------------
# the table

_NOMINAL_COLUMNS = (
    "failures",
    "cycles outside goal",
    "steady-state error",
    "rise / settling time [s]",
    "input TV",
    "interaction time",
)


def _num(value: float | None, fmt: str) -> str:
    return "–" if value is None or not math.isfinite(value) else format(value, fmt)


def _designed_cell(figures: Mapping[str, Any], key: str, fmt: str) -> str:
    return _num(figures.get(key), fmt)


def _spread_cell(found: Mapping[str, Any] | None, fmt: str, unit: str = "") -> str:
    if found is None:
        return "–"
    median = format(found["median"], fmt)
    if np.isclose(found["min"], found["max"]):
        return f"{median}{unit}"
    return f"{median}{unit} [{format(found['min'], fmt)}–{format(found['max'], fmt)}]"


def _robust_designed(entry: Mapping[str, Any] | None, has_goal: bool) -> str:
    if entry is None:
        return "–"
    failures = int(entry["failures"])
    if not has_goal:
        return f"{failures} failed"
    cell = _num(entry["mean_cycles_outside_goal"], ".1f")
    return cell + (f" ({failures} failed)" if failures > 0 else "")


def _robust_learned(entry: Mapping[str, Any] | None, has_goal: bool) -> str:
    if entry is None:
        return "–"
    failures = entry["failures"]
    failed = failures is not None and failures["max"] > 0
    if not has_goal:
        return f"{_spread_cell(failures, 'g')} failed"
    cell = _spread_cell(entry["mean_cycles_outside_goal"], ".1f")
    return cell + (f" (failed {_spread_cell(failures, 'g')})" if failed else "")


def _limit_cell(limit: Mapping[str, Any] | None) -> str:
    if limit is None:
        return "not stored"
    if limit["mean_first_entry"] is None:
        return f"none solved (of {limit['starts']} starts)"
    return f"{limit['mean_first_entry']:.1f} ({limit['solved']} of {limit['starts']} starts)"


def _labels(results: Mapping[str, Any]) -> list[str]:
    labels: list[str] = []
    for record in results["tasks"].values():
        labels += [v for v in record.get("variants", []) if v not in labels]
    return labels


def _designed_row(record: Mapping[str, Any], labels: Sequence[str]) -> str:
    best = record["best_designed"]
    name = f"{record['task']} ({record['test_starts']} starts x {record['test_cycles']} cycles)"
    if best is None:
        return f"| {name} | no designed controller |" + " |" * (
            len(_NOMINAL_COLUMNS) + len(labels) + 1
        )
    f = record["designed"][best]
    of = len(record["designed"])
    cycles = (
        _designed_cell(f, "mean_cycles_outside_goal", ".1f") if record["has_goal"] else "no goal"
    )
    cells = [
        str(f["failures"]),
        cycles,
        _designed_cell(f, "steady_state_error", ".3g"),
        _designed_cell(f, "rise_time_s", ".3g")
        + " / "
        + _designed_cell(f, "settling_time_s", ".3g"),
        _designed_cell(f, "input_total_variation", ".3g"),
        "",
    ]
    cells += [_robust_designed(f["robustness"].get(label), record["has_goal"]) for label in labels]
    cells.append(_limit_cell(record.get("physical_limit")))
    who = f"designed: {best}" + (f" (best of {of})" if of > 1 else "")
    return f"| {name} | {who} | " + " | ".join(cells) + " |"


def _learned_row(record: Mapping[str, Any], labels: Sequence[str]) -> str:
    learned = record["learned"]
    blank = " |" * (len(_NOMINAL_COLUMNS) + len(labels))
    if learned is None:
        return f"| | loopfit learned | not learned yet |{blank}"
    s = learned["summary"]
    if s is None:
        errors = sum("error" in t for t in learned["trials"])
        why = f"no finished trial of {learned['episodes']} episodes" + (
            f" ({errors} unreadable)" if errors else ""
        )
        return f"| | loopfit {learned['learner'].upper()} | {why} |{blank}"
    cycles = _spread_cell(s["mean_cycles_outside_goal"], ".1f") if record["has_goal"] else "no goal"
    cells = [
        _spread_cell(s["failures"], "g"),
        cycles,
        _spread_cell(s["steady_state_error"], ".3g"),
        f"{_spread_cell(s['rise_time_s'], '.3g')} / {_spread_cell(s['settling_time_s'], '.3g')}",
        _spread_cell(s["input_total_variation"], ".3g"),
        _spread_cell(s["interaction_time_s"], ".0f", " s"),
    ]
    cells += [_robust_learned(s["robustness"].get(label), record["has_goal"]) for label in labels]
    cells.append(_limit_cell(record.get("physical_limit")))
    who = f"loopfit {learned['learner'].upper()}, median of {_trials(s['trials'])}"
    return f"| | {who} | " + " | ".join(cells) + " |"


_WORDS = (
    ("steady_state_error", "steady-state error"),
    ("rise_time_s", "rise time"),
    ("settling_time_s", "settling time"),
    ("input_total_variation", "input total variation"),
)


def _trials(n: int) -> str:
    return f"{n} trial{'s' if n != 1 else ''}"


def _order(ours: Sequence[float], theirs: Sequence[float]) -> int:
    """-1 where ``ours`` is lexicographically smaller (ties up to rounding), 1 larger, 0 equal."""
    for a, b in zip(ours, theirs, strict=True):
        if smaller(a, b):
            return -1
        if smaller(b, a):
            return 1
    return 0


def verdict(record: Mapping[str, Any]) -> str:
    """In words, figure by figure, whether the learned controller (its median over the
    trials) beats the best designed one on ``record``'s task; lower is better on each.

    Failures come first: the nominal figures (cycles outside the goal, response, input
    variation) are compared only where the failures are equal (an episode that fails early
    has few cycles to count and no response to speak of), and a robustness variant compares
    the failures, then the cycles outside the goal.
    """
    name = record["task"]
    best = record["best_designed"]
    learned = record["learned"]
    if best is None:
        return f"{name}: no designed controller to compare with."
    if learned is None:
        return f"{name}: not learned yet; the best designed controller is {best}."
    s = learned["summary"]
    if s is None:
        return f"{name}: no finished learning trial yet; the best designed controller is {best}."
    d = record["designed"][best]
    outcome: dict[int, list[str]] = {-1: [], 1: [], 0: []}
    missing = []
    outcome[_order([s["failures"]["median"]], [d["failures"]])].append("failures")
    figures = _WORDS
    if record["has_goal"]:
        figures = (("mean_cycles_outside_goal", "cycles outside the goal"), *_WORDS)
    if not np.isclose(s["failures"]["median"], d["failures"]):
        missing.append(f"{', '.join(w for _, w in figures)} (the failures differ)")
        figures = ()
    for key, words in figures:
        ours, theirs = s[key], d.get(key)
        if ours is None or theirs is None or not math.isfinite(theirs):
            missing.append(f"{words} (undefined)")
        else:
            outcome[_order([ours["median"]], [theirs])].append(words)
    for label in record.get("variants", []):
        mine, theirs = s["robustness"].get(label), d["robustness"].get(label)
        if mine is None or theirs is None:
            missing.append(label)
            continue
        a = [mine["failures"]["median"], mine["mean_cycles_outside_goal"]["median"]]
        b = [theirs["failures"], theirs["mean_cycles_outside_goal"]]
        n = 2 if record["has_goal"] else 1
        outcome[_order(a[:n], b[:n])].append(label)
    text = f"{name}: loopfit {learned['learner'].upper()} (median of {_trials(s['trials'])})"
    parts = [
        f"beats {best} on {', '.join(outcome[-1])}" if outcome[-1] else f"beats {best} on none",
    ]
    if outcome[1]:
        parts.append(f"is beaten on {', '.join(outcome[1])}")
    if outcome[0]:
        parts.append(f"equals it on {', '.join(outcome[0])}")
    if missing:
        parts.append(f"is not compared on {', '.join(missing)}")
    text += " " + "; ".join(parts) + "."
    failing = sum(t["figures"]["failures"] > 0 for t in learned["trials"] if "figures" in t)
    if failing:
        text += f" {failing} of {_trials(s['trials'])} fail on some test start."
    if s["without_success"]:
        text += (
            f" {s['without_success']} of {_trials(s['trials'])} found no successful policy "
            "(the latest policy is measured)."
        )
    return text


def render(results: Mapping[str, Any]) -> str:
    """The quality table of stored results (one row per best designed and per learned
    controller of each task) and a line per task saying where learned beats designed."""
    labels = _labels(results)
    header = ["task", "controller", *_NOMINAL_COLUMNS, *labels, "physical limit"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    records = [results["tasks"][name] for name in results.get("order", results["tasks"])]
    for record in records:
        lines.append(_designed_row(record, labels))
        if record["best_designed"] is not None or record["learned"] is not None:
            lines.append(_learned_row(record, labels))
    lines += ["", *(f"- {verdict(r)}" for r in records)]
    problems = [f"- {r['task']}: {e}" for r in records for e in r.get("errors", [])]
    if problems:
        lines += ["", "Problems:", *problems]
    parameters = ", ".join(f"{r['task']} {r['main_parameter']}" for r in records)
    lines += [
        "",
        "On each task's fixed test set; learned: median [min–max] over the trials' best "
        "policies. Cycles outside the goal are means per test episode, steady-state error, "
        "rise and settling time medians over the episodes of the response variable, input TV "
        "the mean sum |u_k - u_(k-1)| per episode; a robustness cell is the mean cycles outside "
        "the goal with the failures in brackets (tasks without a goal: the failures). "
        f"Main parameters: {parameters}. Physical limit: the mean fewest cycles to first enter "
        "the goal over the starts solved (of the first test starts), a lower bound on any "
        "controller's cycles outside the goal.",
    ]
    return "\n".join(lines)
