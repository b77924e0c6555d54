"""NFQ 2005 Table 3: the cart-pole regulator, N trials of iterative-greedy NFQ.

Run with ``loopfit bench nfq-cartpole-regulator [--trials 20] [--episodes 500] [--workers 2]
[--config bench/configs/nfq-cartpole-regulator.yaml]`` (then ``--report-only`` to tabulate what
is finished). The protocol, resumption and error handling are those of
:mod:`loopfit.bench.nfq_tables`; results go to ``<out>/results.json``.
"""

from __future__ import annotations

from pathlib import Path

from loopfit.bench.nfq_tables import main

PAPER = {  # Riedmiller 2005, Table 3 (SPECS.md sect. 3.1)
    "first": {"episodes": (197.3, 75, 309), "cycles": 14439.8, "time_s": 289.0, "cost": 319.1},
    "best": {"episodes": (354.0, 119, 489), "cycles": 28821.1, "time_s": 576.0, "cost": 132.9},
    "linear_cycles_outside_goal": 402.1,
}

if __name__ == "__main__":
    main(
        "nfq-cartpole-regulator",
        "cartpole-regulator",
        PAPER,
        default_episodes=500,
        default_config=Path(__file__).parent / "configs" / "nfq-cartpole-regulator.yaml",
    )
