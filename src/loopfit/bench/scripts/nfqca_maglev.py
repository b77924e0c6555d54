"""The lecture slides' maglev with NFQCA: episodes until a good controller, beside the LQR.

Run with ``loopfit bench nfqca-maglev [--trials 5] [--episodes 100] [--workers 2]`` (then
``--report-only``); the recorded setting is ``bench/configs/nfqca-maglev.yaml``. Protocol: the
iterative-table protocol (:mod:`loopfit.bench.nfq_tables`) on ``maglev-regulator``: exploring
160-cycle training episodes (the slides' N = 160 at dt = 4 ms) from d in [6, 8] mm, I in
[0.9, 1.1] A, e in [-2, 2] mm, NFQCA after every episode, every policy tested on 200 starts x
1000 cycles (4 s); successful when no start fails and every one ends within 0.5 mm of its
set-point; cost = mean cycles outside that band. The designed controller on the same test set
is the set-point-scheduled LQR (:class:`loopfit.control.analytic.MaglevScheduledLQR`).

Riedmiller, Neural RL for Control (lecture slides), "Magnetic Floating": NFQCA learned within at
most 400 episodes, a good controller after 90 episodes (less than 1 min of interaction); the slides'
rig parameters are not given, ours are Quanser's MAGLEV (:mod:`loopfit.plants.maglev`).
"""

from __future__ import annotations

from loopfit.bench import nfq_tables

PAPER = {  # Riedmiller, Neural RL for Control (lecture slides), "Magnetic Floating: results"
    "source": "Riedmiller, Neural RL for Control (lecture slides), NFQCA",
    "first": {"episodes": "90 (good)", "time_s": "< 1 min"},
}

SETTING: dict = {
    "learner": "nfqca",
    "gamma": 0.95,
    "iterations_per_episode": 1,
    "epsilon": 0.0,
    "options": {"critic_hidden": [15, 20], "actor_hidden": [15], "reinitialise": True},
}
"""The recorded setting, LearnConfig overrides (with its reasons in
``bench/configs/nfqca-maglev.yaml``; a test keeps the two equal)."""

render = nfq_tables.render
published_comparison = nfq_tables.published_comparison


def main() -> None:
    """The protocol's command line (:func:`loopfit.bench.nfq_tables.main`)."""
    nfq_tables.main(
        "nfqca-maglev",
        "maglev-regulator",
        PAPER,
        default_episodes=100,
        default_trials=5,
        setting=SETTING,
        setting_file="bench/configs/nfqca-maglev.yaml",
    )


if __name__ == "__main__":
    main()
