"""Hyperparameter search for a learner on a task with Optuna, on loopfit's trial executor.

``loopfit tune TASK --learner nfq --trials N`` samples learner settings (Optuna's TPE sampler,
seeded), runs each setting as ``--seeds`` learning runs of ``--episodes`` episodes on the
local worker processes of :func:`loopfit.bench.executors.run_parallel` (one torch thread each),
each worker advancing ``--batch`` settings' runs together in lockstep
(:func:`~loopfit.experiment.lockstep.learn_many`: every run as it would be alone), and
minimises a benchmark figure: the mean over seeds of the episodes to the first successful
policy (NFQ 2005's Table 3 figure), a run without one counting ``2 x episodes``. The study
lives in ``OUT/study.db`` (SQLite), so an interrupted search resumes: finished trials stay,
the trials that were running are asked again. A setting whose runs fail is recorded as a
failed trial with its error and does not stop the search. ``OUT/best.yaml`` holds the best
setting as LearnConfig overrides (``loopfit bench ... --config OUT/best.yaml``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from loopfit.bench.executors import run_parallel, write_json
from loopfit.experiment import LearnConfig
from loopfit.experiment.config import merged_settings
from loopfit.experiment.lockstep import learn_many

SearchSpace = Callable[[Any], dict[str, Any]]
"""Maps an ``optuna.Trial`` to LearnConfig overrides (a dict for ``LearnConfig.from_dict``)."""


def nfq_space(trial: Any) -> dict[str, Any]:
    """NFQ's settings that decide how fast it learns: network size, iterations per episode,
    fresh weights per iteration, Rprop epochs, hint-to-goal (the knobs the cited works and
    docs/notebook.md vary)."""
    hidden = trial.suggest_categorical("hidden", ["5,5", "10,10", "20,20", "32,32"])
    return {
        "iterations_per_episode": trial.suggest_int("iterations_per_episode", 1, 3),
        "settings": {
            "hidden": [int(h) for h in hidden.split(",")],
            "reinitialise": trial.suggest_categorical("reinitialise", [True, False]),
            "hint_to_goal_repeat": trial.suggest_categorical("hint_to_goal_repeat", [0, 10, 100]),
            "rprop": {"epochs": trial.suggest_categorical("epochs", [100, 300, 600])},
        },
    }


SEARCH_SPACES: dict[str, SearchSpace] = {"nfq": nfq_space}


@dataclass(frozen=True)
class TuneResult:
    """What a search found: the best trial's value, settings and overrides, and the study."""

    best_value: float
    best_params: dict[str, Any]
    best_overrides: dict[str, Any]
    finished: int
    study: Any


Run = tuple[dict[str, Any], int, str]
"""One learning run of a search: a setting's LearnConfig overrides, a seed, its folder."""


def evaluate_settings(runs: list[Run], task: str, episodes: int) -> dict[str, Any]:
    """The learning runs of a worker's batch, in lockstep; per run its episodes to the first
    success and best cost, in order (``{"runs": [...]}``)."""
    import torch

    torch.set_num_threads(1)
    configs = [
        LearnConfig.from_dict({**overrides, "task": task, "episodes": episodes, "seed": seed})
        for overrides, seed, _ in runs
    ]
    summaries = learn_many(configs, [out for _, _, out in runs], force=True)
    return {
        "runs": [
            {
                "seed": summary.seed,
                "first_success": summary.first_success.episode if summary.first_success else None,
                "best_cost": summary.best.cost if summary.best else None,
                "wall_s": summary.wall_s,
            }
            for summary in summaries
        ]
    }


def evaluate_batches(
    batches: list[list[tuple[Any, Run]]],
    task: str,
    episodes: int,
    workers: int,
    executor: str | None,
) -> dict[Any, dict[str, Any]]:
    """Every keyed run of ``batches`` (one lockstep batch per job), its record by key.

    A batch that raises is run again one run at a time, so that the error is the record of
    the run that caused it and its batch-mates still count.
    """
    jobs = [(k, ([run for _, run in batch], task, episodes)) for k, batch in enumerate(batches)]
    records: dict[Any, dict[str, Any]] = {}
    retry: list[tuple[Any, Run]] = []
    for done in run_parallel(evaluate_settings, jobs, workers, executor=executor):
        batch = batches[done["key"]]
        if "error" in done:
            retry += batch if len(batch) > 1 else []
            if len(batch) == 1:
                records[batch[0][0]] = {"error": done["error"]}
            continue
        for (key, _), record in zip(batch, done["runs"], strict=True):
            records[key] = record
    if retry:
        records.update(evaluate_batches([[r] for r in retry], task, episodes, workers, executor))
    return records


def objective(records: list[dict[str, Any]], episodes: int) -> float:
    """Mean episodes to the first successful policy; a run without one counts 2 x episodes."""
    values = [
        r["first_success"] if r["first_success"] is not None else 2 * episodes for r in records
    ]
    return float(sum(values) / len(values))


def tune(
    task: str,
    learner: str,
    trials: int,
    out: str | Path,
    *,
    episodes: int = 50,
    seeds: int = 1,
    workers: int = 1,
    batch: int = 1,
    seed: int = 0,
    space: SearchSpace | None = None,
    fixed: dict[str, Any] | None = None,
    executor: str | None = None,
) -> TuneResult:
    """Run (or resume) the search until ``trials`` trials have finished; see the module doc.

    Each round asks ``workers x batch`` settings and gives every worker the runs of
    ``batch`` of them as one lockstep batch. ``fixed`` are LearnConfig overrides every trial
    shares (the sampled ones win); ``space`` replaces the learner's registered search space;
    ``executor`` is
    :func:`~loopfit.bench.executors.run_parallel`'s (``"local"``, ``"ray"``, ``"ray:ADDRESS"``).
    """
    import optuna

    if space is None:
        if learner not in SEARCH_SPACES:
            raise ValueError(
                f"no search space for learner {learner!r}; registered: {', '.join(SEARCH_SPACES)}"
            )
        space = SEARCH_SPACES[learner]
    checked = (("trials", trials), ("episodes", episodes), ("seeds", seeds), ("batch", batch))
    for name, value in checked:
        if not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name=f"{task}-{learner}",
        storage=f"sqlite:///{out / 'study.db'}",
        load_if_exists=True,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=seed, constant_liar=True),
    )
    _requeue_interrupted(study)
    started = time.perf_counter()
    while (done := _finished(study)) < trials:
        asked = [study.ask() for _ in range(min(workers * batch, trials - done))]
        runs: list[tuple[Any, Run]] = []
        for t in asked:
            overrides = merged_settings({**(fixed or {}), "learner": learner}, space(t))
            t.set_user_attr("overrides", json.dumps(overrides))
            runs += [
                ((t.number, s), (overrides, s, str(out / f"trial-{t.number:04d}" / f"seed-{s}")))
                for s in range(seeds)
            ]
        size = -(-len(runs) // workers)
        lockstep = [runs[i : i + size] for i in range(0, len(runs), size)]
        records = evaluate_batches(lockstep, task, episodes, workers, executor)
        for t in asked:
            mine = [records[(t.number, s)] for s in range(seeds)]
            errors = [r["error"] for r in mine if "error" in r]
            if errors:
                t.set_user_attr("error", errors[0])
                study.tell(t, state=optuna.trial.TrialState.FAIL)
                continue
            t.set_user_attr("runs", json.dumps(mine))
            study.tell(t, objective(mine, episodes))
    result = _result(study, out, task, learner, episodes, seeds, time.perf_counter() - started)
    return result


def _finished(study: Any) -> int:
    import optuna

    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL)
    return sum(t.state in states and "interrupted" not in t.user_attrs for t in study.trials)


def _requeue_interrupted(study: Any) -> None:
    """Trials left running by an interrupted search: ask their settings again, mark them failed."""
    import optuna

    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        if t.params:
            study.enqueue_trial(t.params)
        study._storage.set_trial_user_attr(t._trial_id, "interrupted", True)
        study._storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)


def _result(
    study: Any, out: Path, task: str, learner: str, episodes: int, seeds: int, wall_s: float
) -> TuneResult:
    import optuna

    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    rows = [
        {
            "number": t.number,
            "state": t.state.name,
            "value": t.value,
            "params": t.params,
            "runs": json.loads(t.user_attrs.get("runs", "[]")),
            "error": t.user_attrs.get("error"),
        }
        for t in study.trials
        if "interrupted" not in t.user_attrs
    ]
    best = study.best_trial if complete else None
    overrides = json.loads(best.user_attrs["overrides"]) if best else {}
    write_json(
        out / "results.json",
        {
            "tune": f"{task}-{learner}",
            "date": time.strftime("%Y-%m-%d"),
            "objective": f"mean episodes to the first successful policy over {seeds} seed(s), "
            f"{episodes} episodes per run, none = {2 * episodes}",
            "wall_s_this_session": wall_s,
            "best": {"value": best.value, "params": best.params} if best else None,
            "trials": rows,
        },
    )
    if best:
        (out / "best.yaml").write_text(yaml.safe_dump(overrides, sort_keys=False))
    return TuneResult(
        best.value if best else float("nan"),
        best.params if best else {},
        overrides,
        _finished(study),
        study,
    )
