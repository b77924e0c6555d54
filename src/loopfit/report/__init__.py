"""Seeing what was learned: plots, animations and self-contained HTML reports.

:mod:`~loopfit.report.figures` (saving, shared helpers), :mod:`~loopfit.report.curves`
(learning curves), :mod:`~loopfit.report.maps` (value functions and policies),
:mod:`~loopfit.report.plots` (data, benchmarks, trajectories, and every plot re-exported),
:mod:`~loopfit.report.animation` (plant pictures, GIF/MP4), :mod:`~loopfit.report.html` (the
page builder) and :mod:`~loopfit.report.reports` (``report.html`` of runs, comparisons and
benchmarks); see docs/reports.md.
"""

from loopfit.report.plots import (
    plot_benchmark_vs_published,
    plot_comparison,
    plot_learning_curve,
    plot_learning_curves,
    plot_policy_map_discrete,
    plot_test_trajectories,
    plot_transitions,
    plot_value_map,
    save_figure,
    value_and_policy,
)
from loopfit.report.reports import write_report

__all__ = [
    "plot_benchmark_vs_published",
    "plot_comparison",
    "plot_learning_curve",
    "plot_learning_curves",
    "plot_policy_map_discrete",
    "plot_test_trajectories",
    "plot_transitions",
    "plot_value_map",
    "save_figure",
    "value_and_policy",
    "write_report",
]
