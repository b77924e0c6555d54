"""NFQ 2005 Table 3: the cart-pole regulator, N trials of iterative-greedy NFQ.

Run with ``loopfit bench nfq-cartpole-regulator [--trials 20] [--episodes 500] [--workers 2]
[--config bench/configs/nfq-cartpole-regulator.yaml]`` (then ``--report-only`` to tabulate what
is finished). The protocol, resumption and error handling are those of
:mod:`loopfit.bench.nfq_tables`; results go to ``<out>/results.json``.
"""

from __future__ import annotations

from loopfit.bench import nfq_tables

PAPER = {  # Riedmiller 2005, Table 3
    "first": {"episodes": (197.3, 75, 309), "cycles": 14439.8, "time_s": 289.0, "cost": 319.1},
    "best": {"episodes": (354.0, 119, 489), "cycles": 28821.1, "time_s": 576.0, "cost": 132.9},
    "linear_cycles_outside_goal": 402.1,
}

SETTING: dict = {"gamma": 0.98, "iterations_per_episode": 3, "nfq": {"reinitialise": True}}
"""The recorded setting, LearnConfig overrides (with its reasons in
``bench/configs/nfq-cartpole-regulator.yaml``; a test keeps the two equal)."""

render = nfq_tables.render
published_comparison = nfq_tables.published_comparison


def main() -> None:
    """The protocol's command line (:func:`loopfit.bench.nfq_tables.main`)."""
    nfq_tables.main(
        "nfq-cartpole-regulator",
        "cartpole-regulator",
        PAPER,
        default_episodes=500,
        setting=SETTING,
        setting_file="bench/configs/nfq-cartpole-regulator.yaml",
    )


if __name__ == "__main__":
    main()
