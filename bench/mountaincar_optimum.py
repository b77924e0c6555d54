"""The mountain car's near-optimal cost on loopfit's test starts, by exhaustive search.

Run with ``loopfit bench mountaincar-optimum [--starts 40] [--horizon 70]``. For each of the
first ``--starts`` test starts of ``mountaincar`` every bang-bang input sequence with up to
three switches (u = +-4, switching times 0..horizon) is simulated in one batch; the fewest
cycles to the goal without failing is the start's minimum over that family. Minimum-time
control of this second-order system is bang-bang, so the mean over the starts bounds what the
best learned policy can reach (docs/benchmarks.md, Table 2: 28.45 on 40 starts, against the
paper's best-policy cost 28.7).
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np


def minimum_cycles(task, start: np.ndarray, horizon: int) -> int | None:
    """Fewest cycles to the goal over bang-bang sequences with up to three switches."""
    switches = np.array(list(itertools.combinations_with_replacement(range(horizon + 1), 3)))
    u_max = float(np.abs(task.actions).max())
    best = None
    for first in (-1.0, 1.0):
        x = np.repeat(start[None], len(switches), 0)
        reached = np.full(len(switches), -1)
        alive = np.ones(len(switches), bool)
        for t in range(horizon):
            sign = first * (-1.0) ** (switches <= t).sum(1)
            x = task.plant.step(x, (sign * u_max)[:, None])
            goal = task.is_goal(x) & alive
            reached[goal] = t + 1
            alive &= ~task.is_failure(x) & ~goal
        if (reached > 0).any():
            found = int(reached[reached > 0].min())
            best = found if best is None else min(best, found)
    return best


def main() -> None:
    from loopfit.tasks import make_task

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=40)
    parser.add_argument("--horizon", type=int, default=70)
    args = parser.parse_args()
    task = make_task("mountaincar")
    results = [
        minimum_cycles(task, s, args.horizon) for s in task.test_start_states()[: args.starts]
    ]
    found = [r for r in results if r is not None]
    print(
        f"{len(found)} of {len(results)} starts reach the goal within {args.horizon} cycles; "
        f"mean minimum {np.mean(found):.2f} cycles"
    )


if __name__ == "__main__":
    main()
