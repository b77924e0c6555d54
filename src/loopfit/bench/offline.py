"""What the offline protocols share: their trials run in lockstep batches.

NFQ 2005 Table 1 (:mod:`loopfit.bench.scripts.nfq_pole_balancing`) and the DC motor
(:mod:`loopfit.bench.scripts.nfq_dcmotor_offline`) learn offline from fixed random episodes. Each
worker of :func:`~loopfit.bench.executors.run_parallel` runs one batch of ``--batch`` trials,
whose learners iterate together (:func:`iterate_in_lockstep`), each trial ending as it would
alone. A batch's records are handed on trial by trial as the batch finishes (each protocol saves
them and skips finished trials when run again); a batch that raises is run again one trial per
job, so that the error is the record of the trial that caused it and its batch-mates still count.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Hashable, Sequence

from loopfit.bench.executors import run_parallel
from loopfit.bench.nfq_tables import batches
from loopfit.data.transitions import Transitions
from loopfit.experiment.lockstep import iterate_together
from loopfit.learn.base import BatchLearner


def add_batch_option(parser: argparse.ArgumentParser) -> None:
    """The ``--batch`` option: trials per lockstep batch (:func:`batch_size` reads it)."""
    parser.add_argument(
        "--batch",
        type=int,
        default=None,
        help="trials per lockstep batch, one batch at a time per worker "
        "(default: the trials to run shared evenly over the workers)",
    )


def batch_size(
    parser: argparse.ArgumentParser, batch: int | None, trials: int, workers: int
) -> int:
    """``--batch``, or by default ``trials`` shared evenly over ``workers`` (at least 1); a
    ``--batch`` below 1 is a command-line error."""
    if batch is not None and batch < 1:
        parser.error(f"--batch must be a number of trials >= 1, got {batch}")
    return batch or max(1, -(-trials // workers))


def iterate_in_lockstep(
    learners: Sequence[BatchLearner],
    datasets: Sequence[Transitions],
    iterations: int,
    after: Callable[[int], None],
) -> None:
    """``iterations`` offline iterations of every learner on its data, all together
    (:func:`~loopfit.experiment.lockstep.iterate_together`); ``after(i)`` follows iteration
    i (1, 2, ...), to test the policies due."""
    for iteration in range(1, iterations + 1):
        iterate_together(learners, datasets)
        after(iteration)


def run_batches(
    function: Callable[..., dict],
    trials: Sequence[Hashable],
    size: int,
    args: tuple,
    workers: int,
    on_trial: Callable[[dict], None],
) -> None:
    """``function(batch, *args)`` for ``trials`` in lockstep batches of ``size``, one batch
    per job of :func:`~loopfit.bench.executors.run_parallel` on ``workers``.

    ``function`` returns ``{"trials": [record, ...]}``, one record per trial of its batch;
    ``on_trial`` gets each as ``{"key": trial, **record}`` when its batch finishes. The trials
    of a batch that raises are run again one per job, so an error record (``key``,
    ``error``, ``traceback``) is a single trial's.
    """
    retry: list[Hashable] = []

    def on_batch(done: dict) -> None:
        batch = done["key"]
        if "error" in done and len(batch) > 1:
            retry.extend(batch)
        elif "error" in done:
            on_trial({**done, "key": batch[0]})
        else:
            for trial, record in zip(batch, done["trials"], strict=True):
                on_trial({"key": trial, **record})

    jobs = [(tuple(b), (b, *args)) for b in batches(trials, size)]
    run_parallel(function, jobs, workers, on_result=on_batch)
    if retry:
        alone = [((trial,), ([trial], *args)) for trial in retry]
        run_parallel(function, alone, workers, on_result=on_batch)
