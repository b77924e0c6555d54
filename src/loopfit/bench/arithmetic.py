"""The arithmetic of an NFQ trial and this machine's rates: a lower bound on a benchmark's time.

A trial of an iterative-table protocol does two kinds of work that no implementation can skip:
the matrix products of its fits (per fit, patterns x epochs x the products of
:func:`fit_flops`) and the plant steps of its test-set evaluations (a policy that fails on no
test start runs every start for the whole test length). :func:`trial_work` counts both from a
finished run directory; :func:`matmul_peak` and :func:`plant_step_seconds` measure what one
core does per second; :func:`lower_bound` divides the one by the other over the cores, which
is how close to "free" a run can come on this machine with the protocol's settings unchanged.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from loopfit.experiment.config import LearnConfig
from loopfit.experiment.rundir import RunDirectory
from loopfit.learn.base import hint_patterns
from loopfit.learn.nfq import NFQ
from loopfit.tasks.base import Task


def fit_flops(topology: tuple[int, ...], patterns: int, epochs: int) -> int:
    """Floating-point operations of a fit's matrix products, 2 per multiply-add: per pattern
    and epoch the forward pass (2 in out per layer), the weight gradients (the same) and the
    deltas below the output layer (2 in out per layer above the first). Activations, their
    derivatives and the optimiser are not counted (5-5-5-1: 280 per pattern, 11 sigmoids)."""
    products = [i * o for i, o in zip(topology[:-1], topology[1:], strict=True)]
    return (2 * sum(products) * 2 + 2 * sum(products[1:])) * patterns * epochs


def seconds(run: Callable[[], Any]) -> float:
    """Wall time of one call of ``run`` [s]."""
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def matmul_peak(repeats: int, size: int = 1024) -> float:
    """The core's measured float32 arithmetic rate [FLOP/s]: the best of ``repeats`` torch
    ``size`` x ``size`` matrix products (2 size^3 operations each) on one thread."""
    a, b = torch.rand(size, size), torch.rand(size, size)
    a @ b  # warm-up
    best = min(seconds(lambda: a @ b) for _ in range(repeats))
    return 2 * size**3 / best


def plant_step_seconds(
    task: Task, batch: int = 20_000, cycles: int = 20, repeats: int = 3
) -> float:
    """Seconds per state and control cycle of ``task``'s plant step (its own integrator), the
    best of ``repeats`` runs of ``cycles`` steps of ``batch`` test starts at a middle action."""
    rng = np.random.default_rng(0)
    starts = task.test_start_states()
    states = starts[rng.integers(0, len(starts), batch)]
    action = np.repeat(task.actions[len(task.actions) // 2][None], batch, 0)
    task.plant.step(states, action)  # compiles a kernel on first use

    def run() -> None:
        s = states
        for _ in range(cycles):
            s = task.plant.step(s, action)

    return min(seconds(run) for _ in range(repeats)) / (batch * cycles)


def trial_work(run_dir: str | Path) -> dict[str, float]:
    """The unavoidable work of a finished NFQ trial (Rprop, full batch): fits' FLOPs and the
    plant steps of its complete tests.

    Per metrics row (one round: collection, ``iterations_per_episode`` fits on all
    transitions so far plus the hint-to-goal patterns, one test) the fits' products by
    :func:`fit_flops`; every complete test (``eval_complete``) costs test starts x test length
    plant steps (tests stopped at a failure are left out: the bound stays a lower bound).
    """
    run = RunDirectory(run_dir)
    config = LearnConfig.load(run.config)
    task = config.make_task()
    nfq = config.settings
    topology = NFQ(task, nfq).spec.topology
    hints = hint_patterns(task, task.actions, nfq.hint_to_goal_repeat)
    n_hints = 0 if hints is None else len(hints)
    flops = 0
    complete = 0
    with open(run.metrics, newline="") as f:
        for row in csv.DictReader(f):
            patterns = int(row["cycles_total"]) + n_hints
            fits = config.iterations_per_episode * nfq.ensemble
            flops += fits * fit_flops(topology, patterns, nfq.rprop.epochs)
            complete += row["eval_complete"] == "True"
    starts = len(task.test_start_states())
    return {
        "fit_flops": float(flops),
        "complete_tests": complete,
        "test_state_cycles": float(complete * starts * task.test_cycles),
    }


def lower_bound(works: list[dict[str, float]], flop_s: float, step_s: float, cores: int) -> dict:
    """Seconds the ``works`` of many trials need at least on ``cores`` cores: the fits at the
    matrix-product rate ``flop_s``, the complete tests at ``step_s`` per state-cycle."""
    flops = sum(w["fit_flops"] for w in works)
    states = sum(w["test_state_cycles"] for w in works)
    fits_s = flops / flop_s / cores
    tests_s = states * step_s / cores
    return {
        "fit_gflop": flops / 1e9,
        "test_state_cycles": states,
        "matmul_peak_gflop_s": flop_s / 1e9,
        "plant_step_ns": step_s * 1e9,
        "cores": cores,
        "fits_s": fits_s,
        "tests_s": tests_s,
        "bound_s": fits_s + tests_s,
    }
