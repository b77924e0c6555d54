"""The lecture slides' chemical reactor: iterative NFQ against the analytical and a linear one.

Run with ``loopfit bench nfq-cstr [--trials 5] [--episodes 100] [--workers 2]`` (then
``--report-only``); the recorded setting is ``bench/configs/nfq-cstr.yaml``. Protocol: the
iterative-table protocol of NFQ 2005 (:mod:`loopfit.bench.nfq_tables`) on ``cstr-temperature``:
greedy 200-cycle training episodes from x1 in [0.5, 0.6], x2 in [2.55, 2.95], h in [-0.1, 0.1],
NFQ after every episode, every policy tested on the 200 test starts x 500 cycles; successful
when no start runs away and every one ends in the temperature band; cost = mean cycles outside
the band. The designed controllers on the same test set: the analytical nonlinear controller
(:class:`~loopfit.control.analytic.CstrLinearisingController`) and the LQR on the one-cycle map
at the steady state (the slides' "linear, analytically derived" controller).

Riedmiller, Neural RL for Control (lecture slides) gives no table, only that its online neural RL
controller took about 50,000 episodes ("often 1e5 to 1e6 episodes required" before batch RL).
"""

from __future__ import annotations

from loopfit.bench import nfq_tables

PAPER = {  # the lecture slides, "Control of a chemical reaction by heating/cooling"
    "source": "Riedmiller, Neural RL for Control (lecture slides), online neural RL",
    "first": {"episodes": "about 50,000"},
}

SETTING: dict = {
    "gamma": 0.98,
    "iterations_per_episode": 3,
    "nfq": {
        "reinitialise": True,
        "hidden": [20, 20],
        "q_form": "per_action",
        "hidden_activation": "tanh",
    },
}
"""The recorded setting, LearnConfig overrides (with its reasons in
``bench/configs/nfq-cstr.yaml``; a test keeps the two equal)."""

render = nfq_tables.render
published_comparison = nfq_tables.published_comparison


def main() -> None:
    """The protocol's command line (:func:`loopfit.bench.nfq_tables.main`)."""
    nfq_tables.main(
        "nfq-cstr",
        "cstr-temperature",
        PAPER,
        default_episodes=100,
        default_trials=5,
        setting=SETTING,
        setting_file="bench/configs/nfq-cstr.yaml",
    )


if __name__ == "__main__":
    main()
