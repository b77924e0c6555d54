"""NFQ 2005 Table 2: the mountain car, N trials of iterative-greedy NFQ.

Run with ``loopfit bench nfq-mountaincar [--trials 20] [--episodes 500] [--workers 2]`` (then
``--report-only``); the recorded setting is ``bench/configs/nfq-mountaincar.yaml`` (two NFQ
iterations per episode, each from fresh weights). Protocol: training and
test starts p in (-1, 0.7) m, v = 0; training episodes of at most 50 cycles collected greedily,
NFQ after every episode (the paper: one iteration); hint-to-goal x100; c_trans 0.01;
3-5-5-1 sigmoid network with initial weights U[-0.5, 0.5]; 1000 test starts; the cost of a
policy is its mean number of cycles outside the goal (to the goal, under TG).
"""

from __future__ import annotations

from loopfit.bench import nfq_tables

PAPER = {  # Riedmiller 2005, Table 2; 2 min 19 s and 9 min 06 s
    "first": {"episodes": (70.95, 10, 243), "cycles": 2777.0, "time_s": 139.0, "cost": 41.05},
    "best": {"episodes": (296.6, 101, 444), "cycles": 10922.8, "time_s": 546.0, "cost": 28.7},
}

SETTING: dict = {"iterations_per_episode": 2, "nfq": {"reinitialise": True}}
"""The recorded setting, LearnConfig overrides (with its reasons in
``bench/configs/nfq-mountaincar.yaml``; a test keeps the two equal)."""

render = nfq_tables.render
published_comparison = nfq_tables.published_comparison


def main() -> None:
    """The protocol's command line (:func:`loopfit.bench.nfq_tables.main`)."""
    nfq_tables.main(
        "nfq-mountaincar",
        "mountaincar",
        PAPER,
        default_episodes=500,
        setting=SETTING,
        setting_file="bench/configs/nfq-mountaincar.yaml",
    )


if __name__ == "__main__":
    main()
