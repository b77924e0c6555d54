"""The lecture slides' double cart-pole: NFQ (discrete voltages) or NFQCA, until it balances.

Run with ``loopfit bench nfq-double-cartpole [--trials 5] [--episodes 500] [--workers 2]
[--config bench/configs/nfqca-double-cartpole.yaml --out bench/store/nfqca-double-cartpole]``
(then ``--report-only``); the default setting is ``bench/configs/nfq-double-cartpole.yaml``.
Protocol: the iterative-table protocol (:mod:`loopfit.bench.nfq_tables`) on
``double-cartpole-balance``: greedy 200-cycle training episodes from x in [-0.1, 0.1] m,
theta_i in [-0.03, 0.03] rad at rest, learning after every episode, every policy tested on
1000 starts from the same box for 3000 cycles (60 s, "balances forever"); successful when no
start leaves x in [-0.3, 0.3] m, theta_i in [-0.25, 0.25] rad. The designed controller on the
same test set is the discrete LQR of :data:`loopfit.control.baselines.LQR_SETUPS`.

Riedmiller, Neural RL for Control (lecture slides), "Double cart pole: results": NFQCA balances
forever after 136 episodes (best after 248), the best NFQ with discrete actions after 364 episodes
(at most 500).
"""

from __future__ import annotations

from loopfit.bench import nfq_tables

PAPER = {  # Riedmiller, Neural RL for Control (lecture slides), "Double cart pole: results"
    "source": "Riedmiller, Neural RL for Control (lecture slides)",
    "first": {"episodes": "364 (NFQ) / 136 (NFQCA)"},
    "best": {"episodes": "248 (NFQCA)"},
}

SETTING: dict = {
    "iterations_per_episode": 2,
    "nfq": {"hidden": [20, 20], "reinitialise": True, "hint_to_goal_repeat": 0},
}
"""The recorded setting, LearnConfig overrides (with its reasons in
``bench/configs/nfq-double-cartpole.yaml``; a test keeps the two equal)."""

render = nfq_tables.render
published_comparison = nfq_tables.published_comparison


def main() -> None:
    """The protocol's command line (:func:`loopfit.bench.nfq_tables.main`)."""
    nfq_tables.main(
        "nfq-double-cartpole",
        "double-cartpole-balance",
        PAPER,
        default_episodes=500,
        default_trials=5,
        setting=SETTING,
        setting_file="bench/configs/nfq-double-cartpole.yaml",
    )


if __name__ == "__main__":
    main()
