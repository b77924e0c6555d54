"""A benchmark's report.html: its protocol, table, published figure and trials."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from loopfit.bench.report import write_report
from loopfit.cli import app


def _self_contained(text: str) -> None:
    assert "<html" in text.lower() and "http://" not in text and "https://" not in text


def test_benchmark_report_uses_the_scripts_table_and_the_published_figure(tmp_path):
    results = {
        "benchmark": "nfq-pole-balancing",
        "date": "2026-12-14",
        "budgets": [50, 100],
        "rows": {
            "50": {"trials": 4, "final": 3, "any": 4, "mean_transitions": 400.0},
            "100": {"trials": 4, "final": 4, "any": 4, "mean_transitions": 800.0},
        },
        "per_trial": [{"repetition": 0, "episodes": 50, "final_success": True, "wall_s": 1.5}],
        "environment": {"python": "3.11"},
        "wall_s": 12.0,
    }
    folder = tmp_path / "nfq-pole-balancing"
    folder.mkdir()
    (folder / "results.json").write_text(json.dumps(results))
    text = write_report(folder).read_text()  # loopfit report's dispatch
    _self_contained(text)
    assert "NFQ 2005 (paper)" in text and "3/4 (75%)" in text  # the script's own table
    assert (folder / "plots" / "published.png").exists()
    assert "Protocol" in text and "Trials (1)" in text


def test_a_compact_file_has_its_report_beside_it(tmp_path):
    """``loopfit report bench/results/<set>.json``: the page beside the compact file."""
    results = {
        "benchmark": "nfq-pole-balancing",
        "budgets": [50],
        "rows": {"50": {"trials": 4, "final": 3, "any": 4, "mean_transitions": 400.0}},
    }
    compact = tmp_path / "nfq-pole-balancing.json"
    compact.write_text(json.dumps(results))
    result = CliRunner().invoke(app, ["report", str(compact)])
    assert result.exit_code == 0, result.output
    assert "3/4 (75%)" in (tmp_path / "nfq-pole-balancing.html").read_text()
    empty = tmp_path / "empty"
    empty.mkdir()
    missing = CliRunner().invoke(app, ["report", str(empty)])
    assert missing.exit_code != 0 and "results.json" in missing.output
