"""What the benchmark scripts (:mod:`loopfit.bench.scripts`) share: trial executors, results.

Trials run in local worker processes (``spawn``, one torch thread each, so that trials do not
fight over cores). A trial that raises is returned as a record with its error and traceback and
does not take the others down. Results go to disk atomically after every finished trial, so an
interrupted benchmark keeps what it had and can run only the trials it lacks.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from loopfit.bench.store import publish
from loopfit.control import RandomController
from loopfit.experiment.rundir import environment_info
from loopfit.loop import run_episodes
from loopfit.progress import track

if TYPE_CHECKING:
    from loopfit.data.transitions import Transitions
    from loopfit.tasks.base import Task


def init_worker() -> None:
    """One torch thread per worker process: the NFQ networks gain nothing from more."""
    import torch

    torch.set_num_threads(1)


def guarded(function: Callable[..., dict], key: Any, *args: Any) -> dict:
    """``function(*args)`` as a record with ``key``; an exception becomes an error record."""
    try:
        return {"key": key, **function(*args)}
    except Exception as e:  # reported, not fatal to the other trials
        return {
            "key": key,
            "error": f"{type(e).__name__}: {e}",
            "traceback": traceback.format_exc(),
        }


EXECUTOR_ENV = "LOOPFIT_EXECUTOR"
"""``local`` (default) or ``ray`` / ``ray:ADDRESS``: the executor of every benchmark script,
set by ``loopfit bench run NAME --ray [ADDRESS]`` so the scripts need no option of their own."""


def run_parallel(
    function: Callable[..., dict],
    jobs: Iterable[tuple[Any, tuple]],
    workers: int,
    on_result: Callable[[dict], None] | None = None,
    executor: str | None = None,
) -> list[dict]:
    """Run ``function(*args)`` for every ``(key, args)`` of ``jobs`` on ``workers`` processes.

    ``function`` must be importable by the worker processes (a module-level function). Returns
    the records in completion order; ``on_result`` sees each one as it arrives (to save it).
    With ``workers == 1`` the jobs run in this process, in order. ``executor`` (default: the
    ``LOOPFIT_EXECUTOR`` environment variable, else ``"local"``) ``"ray"`` runs the jobs as Ray
    tasks of one CPU each on the cluster Ray finds (``RAY_ADDRESS``, or a local one of
    ``workers`` CPUs it starts), ``"ray:ADDRESS"`` on the cluster at ADDRESS; Ray is the
    optional ``ray`` extra. Every job's exception becomes an error record, on any executor.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    executor = executor or os.environ.get(EXECUTOR_ENV, "") or "local"
    kind, _, address = executor.partition(":")
    if kind not in ("local", "ray"):
        raise ValueError(f"executor must be 'local', 'ray' or 'ray:ADDRESS', got {executor!r}")
    jobs = list(jobs)
    records: list[dict] = []

    def keep(record: dict) -> None:
        records.append(record)
        if on_result is not None:
            on_result(record)

    if kind == "ray":
        _run_on_ray(function, jobs, workers, keep, address or None)
        return records
    if workers == 1:
        init_worker()
        for key, args in track(jobs, "benchmark trials", standalone=True):
            keep(guarded(function, key, *args))
        return records
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=init_worker)
    try:
        with _sigterm_raises_system_exit():
            futures = [pool.submit(guarded, function, key, *args) for key, args in jobs]
            for future in track(
                as_completed(futures), "benchmark trials", len(futures), standalone=True
            ):
                keep(future.result())
    except BaseException:
        _stop_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return records


@contextmanager
def _sigterm_raises_system_exit() -> Iterator[None]:
    """While the block runs, SIGTERM raises ``SystemExit(143)`` instead of killing at once.

    A plain ``kill`` of a benchmark reaches only its parent process; left to the default
    action, the parent dies and its pool's workers run on, finishing (and writing) their
    trials. Raised as an exception, it lets :func:`run_parallel` stop the workers first. Only
    in the main thread and only when nobody else handles SIGTERM.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    ):
        yield
        return

    def exit_on_sigterm(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, exit_on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes (the running trials are lost, not written)."""
    # ProcessPoolExecutor.terminate_workers() arrives with Python 3.14; until then its processes.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=10)


def _guarded_on_a_worker(function: Callable[..., dict], key: Any, *args: Any) -> dict:
    init_worker()
    return guarded(function, key, *args)


def _run_on_ray(
    function: Callable[..., dict],
    jobs: list[tuple[Any, tuple]],
    workers: int,
    keep: Callable[[dict], None],
    address: str | None,
) -> None:
    """The jobs as Ray tasks of one CPU each; Ray is started (and stopped) here if needed."""
    try:
        import ray
    except ImportError as e:
        raise ImportError(
            "the Ray executor needs the ray package: pip install 'loopfit[ray]'"
        ) from e
    started = not ray.is_initialized()
    if started:
        if address is None and not os.environ.get("RAY_ADDRESS"):
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(_guarded_on_a_worker)
        pending = {task.remote(function, key, *args): key for key, args in jobs}
        for _ in track(range(len(pending)), "benchmark trials (Ray)", standalone=True):
            done, _ = ray.wait(list(pending), num_returns=1)
            ref = done[0]
            key = pending.pop(ref)
            try:
                keep(ray.get(ref))
            except Exception as e:  # the worker itself died: still one record, not fatal
                keep({"key": key, "error": f"{type(e).__name__}: {e}"})
    finally:
        if started:
            ray.shutdown()


def random_episodes(task: Task, seed: int, episodes: int, of: int) -> Transitions:
    """``episodes`` episodes of uniformly random actions from the first of ``of`` seeded starts.

    The offline benchmarks' training data (NFQ 2005 Table 1, Riedmiller et al. 2009's DC motor): one
    Generator seeded by ``seed`` draws ``of`` training starts, so the starts of a smaller
    budget are the first ones of a larger budget's; the episodes run batched to the task's
    training length.
    """

    rng = np.random.default_rng(seed)
    starts = task.sample_train_starts(rng, of)[:episodes]
    controller = RandomController(task.actions, rng)
    return run_episodes(task, controller, starts, task.train_cycles, rng=rng).transitions


def write_json(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically (a reader never sees half a file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float))
    os.replace(tmp, path)


def read_json(path: str | Path, default: Any = None) -> Any:
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else default


def recorded(record_file: str | Path, episodes: int, compute: Callable[[], dict]) -> dict:
    """A trial's record: the stored one when it was made for ``episodes``, else ``compute()``.

    The record (a JSON object with an ``episodes`` field) is written atomically beside the
    trial's run directory, so an interrupted benchmark resumes with the trials it lacks.
    """
    done = read_json(record_file)
    if done is not None and done.get("episodes") == episodes:
        return {**done, "reused": True}
    record = compute()
    write_json(record_file, record)
    return record


def finished_records(
    jobs: list[tuple[Any, tuple]], record_file: Callable[..., str | Path]
) -> list[dict]:
    """The stored records of the finished trials among ``jobs`` (``run_parallel``'s pairs).

    For a report of a run that may have been interrupted, which has no results.json yet or an
    older one: ``record_file(*args)`` names the record a job's arguments write through
    :func:`recorded`; jobs without one are left out.
    """
    found = (read_json(record_file(*args)) for _, args in jobs)
    return [record for record in found if record is not None]


def write_results(
    out: str | Path,
    benchmark: str,
    settings: dict[str, Any],
    records: list[dict],
    started: float,
    keep_trials: bool = True,
    report_only: bool = False,
) -> list[dict]:
    """Write ``out/results.json`` for a benchmark run (and, for a results set in the store,
    its compact file: :mod:`loopfit.bench.store`); return the trials that ran.

    The file holds the benchmark's name, the date, its ``settings``, the machine, the wall
    time since ``started`` (a ``time.perf_counter()`` value), the error records, and the trial
    records (or, without ``keep_trials``, only their ``wall_s``: for records too long to repeat).
    A ``report_only`` pass re-renders stored trials without running them: it keeps the stored
    file's date and wall time, which belong to the run that produced the trials.
    """
    import time

    trials = [r for r in records if "error" not in r]
    results = {
        "benchmark": benchmark,
        "date": time.strftime("%Y-%m-%d"),
        **settings,
        "environment": environment_info(),
        "wall_s": time.perf_counter() - started,
        "errors": [r for r in records if "error" in r],
    }
    stored = read_json(Path(out) / "results.json", {}) if report_only else {}
    for key in ("date", "wall_s"):
        if key in stored:
            results[key] = stored[key]
    if keep_trials:
        results["trials"] = trials
    else:
        results["trial_wall_s"] = [r["wall_s"] for r in trials]
    write_json(Path(out) / "results.json", results)
    publish(out)
    return trials
