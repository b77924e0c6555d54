"""Kill -9 and resume: a learning run and a collection, killed at random moments, then resumed.

Run with ``loopfit bench kill-resume [--kills 20] [--out DIR]`` (or ``python -m
loopfit.bench.scripts.kill_resume``). Each kind of run (``learn``: NFQ on the cart-pole
balancing task with fresh weights and 10 % exploration; ``collect``: random episodes) is run
once straight in a child process, timed from the moment it is ready (its imports done) to its
end. Then, ``--kills`` times, the same run is started in a child and killed with SIGKILL after
a delay drawn uniformly over that time, and resumed here to the end.
A resumed run counts as identical when its metrics rows (without wall times), transitions,
summary (without wall time and machine) and networks equal the straight run's. Writes
``<out>/results.json`` and prints one line per kind.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from loopfit.bench.executors import write_json
from loopfit.data import read_transitions
from loopfit.experiment import LearnConfig, learn
from loopfit.experiment.collect import collect
from loopfit.experiment.rundir import environment_info
from loopfit.tasks.registry import make_task

TASK = "cartpole-balance"
LEARN_EPISODES = 6
COLLECT_EPISODES = 2000
MODULE = "loopfit.bench.scripts.kill_resume"
UNTIMED = ("wall_s",)
"""Columns and summary fields that hold times or the machine, not the run's content."""


def learn_config(episodes: int = LEARN_EPISODES) -> LearnConfig:
    """The small learning run that is killed: NFQ, fresh weights every fit, 10 % random, the
    policy tested every third episode."""
    return LearnConfig.from_dict(
        {
            "task": TASK,
            "episodes": episodes,
            "seed": 3,
            "epsilon": 0.1,
            "iterations_per_episode": 1,
            "evaluate_every": 3,
            "settings": {"rprop": {"epochs": 20}, "reinitialise": True},
        }
    )


def run_learn(out: Path, resume: bool = False) -> None:
    learn(learn_config(), out, force=not resume, resume=resume)


def run_collect(out: Path, resume: bool = False) -> None:
    collect(
        make_task(TASK), out, episodes=COLLECT_EPISODES, seed=5, force=not resume, resume=resume
    )


RUNS: dict[str, Callable[[Path, bool], None]] = {"learn": run_learn, "collect": run_collect}


def _child(kind: str, out: Path) -> subprocess.Popen:
    """Run ``kind`` in a child process, returned once it is ready (its imports done)."""
    command = [sys.executable, "-m", MODULE, "--child", kind, "--out", str(out)]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    child.stdout.readline()  # "ready"
    return child


def child_duration(kind: str, out: Path) -> float:
    """Seconds run ``kind`` takes in a child from its "ready" to its end (the kills' span)."""
    child = _child(kind, out)
    started = time.perf_counter()
    child.wait()
    return time.perf_counter() - started


def killed_then_resumed(kind: str, out: Path, delay_s: float) -> tuple[int, int | None]:
    """Start run ``kind`` in a child, SIGKILL it ``delay_s`` after it is ready, resume it here
    to the end. Returns the child's exit status (-9 when the kill landed, 0 when the child
    finished first) and the episodes on disk when it ended (``None``: none recorded yet)."""
    child = _child(kind, out)
    time.sleep(delay_s)
    if child.poll() is None:
        os.kill(child.pid, signal.SIGKILL)
    status = child.wait()
    if status not in (0, -signal.SIGKILL):
        raise RuntimeError(f"the {kind} child ended with exit status {status}")
    on_disk = _episodes_recorded(out)
    started = any((out / name).exists() for name in ("config.yaml", "collection.json"))
    RUNS[kind](out, started)  # a run killed before it wrote what defines it starts again
    return status, on_disk


def _episodes_recorded(out: Path) -> int | None:
    """The episodes a killed run's record counts (its summary or collection record)."""
    for name in ("summary.json", "collection.json"):
        if (out / name).exists():
            return int(json.loads((out / name).read_text())["episodes"])
    return None


def differences(straight: Path, resumed: Path) -> list[str]:
    """What differs between two finished runs of one kind (empty when they are identical)."""
    found = []
    for name in sorted(p.name for p in straight.iterdir() if p.is_file()):
        a, b = straight / name, resumed / name
        if not b.exists():
            found.append(f"{name} missing")
        elif not SAME.get(Path(name).suffix, _same_bytes)(a, b):
            found.append(f"{name} differs")
    return found


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in UNTIMED} for r in csv.DictReader(f)]


def _same_transitions(a: Path, b: Path) -> bool:
    x, y = read_transitions(a), read_transitions(b)
    return len(x) == len(y) and all(
        np.array_equal(getattr(x, f), getattr(y, f))
        for f in ("episode", "state", "action", "next_state", "cost", "failure", "terminal")
    )


def _untimed(path: Path) -> object:
    data = json.loads(path.read_text())
    if isinstance(data, dict):
        return {k: v for k, v in data.items() if k not in (*UNTIMED, "environment")}
    return data


def _same_bytes(a: Path, b: Path) -> bool:
    return a.read_bytes() == b.read_bytes()


SAME: dict[str, Callable[[Path, Path], bool]] = {
    ".csv": lambda a, b: _rows(a) == _rows(b),
    ".parquet": _same_transitions,
    ".json": lambda a, b: _untimed(a) == _untimed(b),
}
"""How each kind of file in a run is compared (without times and the machine); any other
byte for byte."""


def trial(kind: str, straight: Path, work: Path, delay_s: float) -> dict:
    """One kill and resume of ``kind``: where the kill landed and what differs."""
    if work.exists():
        shutil.rmtree(work)
    status, on_disk = killed_then_resumed(kind, work, delay_s)
    return {
        "delay_s": round(delay_s, 3),
        "killed": status == -signal.SIGKILL,
        "episodes_on_disk": on_disk,
        "differs": differences(straight, work),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=20, help="kills per kind of run")
    parser.add_argument("--kinds", default="learn,collect", help="learn, collect or both")
    parser.add_argument("--seed", type=int, default=0, help="seed of the kill delays")
    parser.add_argument("--out", type=Path, default=Path("bench/store/kill-resume"))
    parser.add_argument(
        "--quick", action="store_true", help="a smoke test: one kill of the collection"
    )
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print("ready", flush=True)
        RUNS[args.child](args.out, False)
        return
    if args.kills < 1:
        parser.error(f"--kills must be at least 1, got {args.kills}")
    kinds = ["collect"] if args.quick else [k.strip() for k in args.kinds.split(",")]
    unknown = [k for k in kinds if k not in RUNS]
    if unknown:
        parser.error(f"--kinds: unknown {unknown}; valid: {', '.join(RUNS)}")
    kills = 1 if args.quick else args.kills
    rng = np.random.default_rng(args.seed)
    results: dict = {"environment": environment_info(), "kinds": {}}
    for kind in kinds:
        straight = args.out / kind / "straight"
        duration = child_duration(kind, straight)
        trials = [
            trial(kind, straight, args.out / kind / f"kill-{i:02d}", rng.uniform(0, duration))
            for i in range(kills)
        ]
        landed = sum(t["killed"] for t in trials)
        identical = sum(not t["differs"] for t in trials)
        results["kinds"][kind] = {"straight_s": round(duration, 2), "trials": trials}
        print(
            f"{kind}: {kills} kills ({landed} landed before the end, straight run "
            f"{duration:.1f} s): {identical} of {kills} resumed runs identical to the straight run"
        )
    write_json(args.out / "results.json", results)


if __name__ == "__main__":
    main()
