"""Generated benchmark tables: rendered from stored results, stale documents detected."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from loopfit.bench.tables import blocks, regenerate, results_table, update
from loopfit.cli import app

RESULTS = {
    "benchmark": "nfq-pole-balancing",
    "budgets": [50],
    "rows": {"50": {"trials": 4, "final": 3, "any": 4, "mean_transitions": 400.0}},
}


def _doc(tmp_path, body: str = "old"):
    (tmp_path / "r").mkdir(exist_ok=True)
    (tmp_path / "r" / "results.json").write_text(json.dumps(RESULTS))
    doc = tmp_path / "doc.md"
    doc.write_text(f"# T\n\ntext\n<!-- table: r/results.json -->\n{body}\n<!-- /table -->\nend\n")
    return doc


def test_blocks_are_rendered_by_the_benchmark_script(tmp_path):
    doc = _doc(tmp_path)
    assert blocks(doc.read_text()) == ["r/results.json"]
    fresh = regenerate(doc.read_text(), tmp_path)
    assert "| loopfit, final policy | 3/4 (75%) |" in fresh and "old" not in fresh
    assert fresh.startswith("# T\n\ntext\n") and fresh.endswith("<!-- /table -->\nend\n")
    assert regenerate(fresh, tmp_path) == fresh  # idempotent


def test_update_rewrites_or_only_checks(tmp_path):
    doc = _doc(tmp_path)
    assert update(doc, tmp_path, check=True) and "old" in doc.read_text()
    assert update(doc, tmp_path) and "old" not in doc.read_text()
    assert not update(doc, tmp_path, check=True)


def test_missing_or_anonymous_results_are_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no stored results"):
        results_table(tmp_path / "none.json")
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(ValueError, match="names no benchmark"):
        results_table(tmp_path / "x.json")


def test_bench_report_check_on_the_command_line(tmp_path, monkeypatch):
    doc = _doc(tmp_path)
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    stale = runner.invoke(app, ["bench", "report", "--check", str(doc)])
    assert stale.exit_code == 1 and "differ" in stale.output
    assert runner.invoke(app, ["bench", "report", str(doc)]).exit_code == 0
    current = runner.invoke(app, ["bench", "report", "--check", str(doc)])
    assert current.exit_code == 0 and "match" in current.output
