"""The sentence that says how a learned controller compares with the best designed one."""

import numpy as np

from loopfit.experiment.verdict import Standing, best_designed, mean_total_variation, verdict
from loopfit.loop import Trajectories


def test_the_verdict_names_the_figure_the_direction_and_the_size():
    lqr = Standing("LQR", 1000, 0, 81.8, 13.9)
    better = verdict(Standing("NFQCA (best)", 1000, 0, 72.9, 27.8), lqr)
    assert better == (
        "NFQCA (best) against LQR: better on cycles outside the goal (72.9 against 81.8, 11 % "
        "fewer), with as many failures (0); it moves its input 2x as much (total variation "
        "27.8 against 13.9 per episode)."
    )
    worse = verdict(Standing("NFQ (best)", 1000, 0, 568.1, 5295.0), lqr)
    assert "worse on cycles outside the goal (568.1 against 81.8, 6.9x as many)" in worse
    assert "381x as much" in worse


def test_failures_come_before_cycles_outside_the_goal():
    """An episode that fails ends early with few cycles outside the goal: the verdict says
    it fails, not that it is better."""
    sentence = verdict(Standing("NFQ", 100, 7, 20.0, 50.0), Standing("LQR", 100, 0, 80.0, 13.0))
    assert "worse: it fails from 7 of the 100 starts (LQR: 0)" in sentence
    assert "better" not in sentence
    fewer = verdict(Standing("NFQ", 100, 0, 90.0, 5.0), Standing("PID", 100, 3, 80.0, 13.0))
    assert "worse on cycles outside the goal" in fewer and "fewer starts (0 against 3)" in fewer
    without_goal = verdict(Standing("a", 9, 0, 1.0, 1.0), Standing("b", 9, 0, 2.0, 1.0), False)
    assert "better on mean cost" in without_goal


def test_best_designed_and_the_mean_total_variation():
    designed = [Standing("PID", 10, 2, 50.0, 1.0), Standing("LQR", 10, 0, 80.0, 1.0)]
    assert best_designed(designed).label == "LQR"
    assert best_designed([]) is None
    actions = np.full((2, 4, 1), np.nan)
    actions[0, :3, 0] = [0.0, 2.0, 1.0]  # variation 3
    actions[1, :1, 0] = [5.0]  # one cycle: none
    trajectories = Trajectories(np.zeros((2, 5, 1)), actions, np.array([3, 1]), 0.02)
    assert mean_total_variation(trajectories) == 1.5
