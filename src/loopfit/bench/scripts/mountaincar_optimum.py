"""The mountain car's near-optimal cost on loopfit's test starts, by exhaustive search.

Run with ``loopfit bench mountaincar-optimum [--starts 40] [--horizon 70] [--switches 3]
[--out DIR]``. For each of the first ``--starts`` test starts of ``mountaincar`` every bang-bang
input sequence with up to ``--switches`` switches (u = +-4, switching times 0..horizon) is
simulated in one batch; the fewest cycles to the goal without failing is the start's minimum
over that family. Minimum-time control of this second-order system is bang-bang, so the mean
over the starts bounds what the best learned policy can reach. The family's minimum is an upper
bound on the true minimum (a policy outside it could be faster), and it only shrinks with more
switches (the recorded figures, against NFQ 2005's best-policy cost 28.7, are in
docs/benchmarks.md and docs/notebook.md, Table 2).

With ``--out`` the per-start minima are stored in ``DIR/results.json`` after every start (with
the wall time of all passes together), and a run with the same settings continues from the
starts already there.
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np

from loopfit.bench.executors import read_json, write_json
from loopfit.bench.store import publish
from loopfit.experiment.rundir import environment_info
from loopfit.tasks import make_task


def minimum_cycles(task, start: np.ndarray, horizon: int, switches: int = 3) -> int | None:
    """Fewest cycles to the goal over bang-bang sequences with up to ``switches`` switches
    (None when none reaches it within ``horizon`` cycles)."""
    times = np.array(
        list(itertools.combinations_with_replacement(range(horizon + 1), switches))
    ).reshape(-1, switches)
    u_max = float(np.abs(task.actions).max())
    best = None
    for first in (-1.0, 1.0):
        x = np.repeat(start[None], len(times), 0)
        reached = np.full(len(times), -1)
        alive = np.ones(len(times), bool)
        for t in range(horizon):
            sign = first * (-1.0) ** (times <= t).sum(1)
            x = task.plant.step(x, (sign * u_max)[:, None])
            goal = task.is_goal(x) & alive
            reached[goal] = t + 1
            alive &= ~task.is_failure(x) & ~goal
        if (reached > 0).any():
            found = int(reached[reached > 0].min())
            best = found if best is None else min(best, found)
    return best


def summary(minima: list[int | None], horizon: int) -> str:
    found = [m for m in minima if m is not None]
    mean = f"{np.mean(found):.3f}" if found else "-"
    return (
        f"{len(found)} of {len(minima)} starts reach the goal within {horizon} cycles; "
        f"mean minimum {mean} cycles"
    )


PAPER_BEST_POLICY_COST = 28.7
"""NFQ 2005 Table 2: the best policy's cost, mean cycles to the goal over its 1000 test starts,
averaged over 20 trials."""


def table(results: dict) -> str:
    """The stored search (``--out``'s results.json) beside the paper's best-policy cost."""
    minima = results["minima"]
    found = np.array([m for m in minima if m is not None], dtype=np.float64)
    settings = results["settings"]
    if len(found) > 1:
        sem = found.std(ddof=1) / np.sqrt(len(found))
        figures = (
            f"{found.mean():.2f} ({sem:.2f}) | {np.median(found):.0f} "
            f"| {found.min():.0f}-{found.max():.0f}"
        )
    else:
        figures = " | ".join(f"{v:.0f}" if len(found) else "-" for v in (found.sum(),) * 3)
    return "\n".join(
        [
            "| test starts | switches | reach the goal | minimum cycles: mean (standard error) "
            "| median | min-max | NFQ 2005 best policy |",
            "|---|---|---|---|---|---|---|",
            f"| first {len(minima)} | up to {settings['switches']} | {len(found)} "
            f"| {figures} | {PAPER_BEST_POLICY_COST} |",
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=40, help="the first N test starts")
    parser.add_argument("--horizon", type=int, default=70, help="cycles searched per start")
    parser.add_argument("--switches", type=int, default=3, help="at most this many switches")
    parser.add_argument("--out", help="store and resume the per-start minima in DIR")
    args = parser.parse_args()
    task = make_task("mountaincar")
    starts = task.test_start_states()
    for name, value, low, high in (
        ("--starts", args.starts, 1, len(starts)),
        ("--horizon", args.horizon, 1, 10_000),
        ("--switches", args.switches, 1, 4),
    ):
        if not low <= value <= high:
            parser.error(f"{name} must be in {low}..{high}, got {value}")
    settings = {"task": task.name, "horizon": args.horizon, "switches": args.switches}
    path = Path(args.out) / "results.json" if args.out else None
    stored = read_json(path) if path else None
    minima: list[int | None] = []
    earlier_s = 0.0
    if stored is not None:
        if stored["settings"] != settings:
            parser.error(f"{path} holds another search ({stored['settings']}); use another --out")
        minima = stored["minima"][: args.starts]
        earlier_s = stored.get("wall_s", 0.0)
    started = time.perf_counter()
    environment = environment_info()  # once: it is the same for every start's save

    def save() -> None:
        if path:
            write_json(
                path,
                {
                    "benchmark": "mountaincar-optimum",
                    "date": time.strftime("%Y-%m-%d"),
                    "settings": settings,
                    "environment": environment,
                    "wall_s": earlier_s + time.perf_counter() - started,
                    "minima": minima,
                    "summary": summary(minima, args.horizon),
                },
            )

    stored_count = len(minima)
    for k in range(stored_count, args.starts):
        minima.append(minimum_cycles(task, starts[k], args.horizon, args.switches))
        save()
    if len(minima) == stored_count:  # nothing new: the stored record gets this run's metadata
        save()
    if path:
        publish(args.out)
    print(summary(minima, args.horizon), f"({time.perf_counter() - started:.0f} s)")


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
