"""Cart-pole swing-up with iterative NFQ, against NFQ2.0's simulated swing-up (80 to 140 episodes).

Run with ``loopfit bench nfq-cartpole-swingup [--trials 5] [--episodes 150] [--workers 2]``
(then ``--report-only``); the recorded setting is ``bench/configs/nfq-cartpole-swingup.yaml``.
Protocol: the iterative-table protocol (:mod:`loopfit.bench.nfq_tables`) on ``cartpole-swingup``:
greedy 250-cycle (5 s) training episodes from hanging down, NFQ after every episode, every
policy tested on the task's test starts x 500 cycles (10 s); successful when no start hits the
track end and every one ends upright over the middle (the task's goal: abs(x) <= 0.5 m, theta
within 0.2 rad); cost = mean cycles outside that goal, i.e. the swing-up time in cycles of
20 ms. The designed reference is none: the task has no baseline controller registered.

Published figure: Lange, Hafner & Riedmiller (2025) "NFQ2.0: the CartPole benchmark revisited"
(arXiv 2511.12644): the simulated swing-up learned in 80 to 140 episodes (issue 5); their plant,
cost and success test differ from ours in details they give and we do not copy, so the comparison is
of orders, not of decimals.
"""

from __future__ import annotations

from loopfit.bench import nfq_tables

PAPER = {"source": "NFQ2.0 (2025)", "first": {"episodes": "80 to 140"}}

SETTING: dict = {
    "iterations_per_episode": 2,
    "epsilon": 0.0,
    "nfq": {"reinitialise": True, "hidden": [20, 20]},
}
"""The recorded setting, LearnConfig overrides (with its reasons in
``bench/configs/nfq-cartpole-swingup.yaml``; a test keeps the two equal)."""

render = nfq_tables.render
published_comparison = nfq_tables.published_comparison


def main() -> None:
    """The protocol's command line (:func:`loopfit.bench.nfq_tables.main`)."""
    nfq_tables.main(
        "nfq-cartpole-swingup",
        "cartpole-swingup",
        PAPER,
        default_episodes=150,
        default_trials=5,
        setting=SETTING,
        setting_file="bench/configs/nfq-cartpole-swingup.yaml",
    )


if __name__ == "__main__":
    main()
