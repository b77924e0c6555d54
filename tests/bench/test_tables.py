"""Generated benchmark tables: rendered from stored results, stale documents detected."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from loopfit.bench.tables import blocks, documents, regenerate, results_table, update
from loopfit.cli import app

ROOT = Path(__file__).resolve().parents[2]
COMPACT = ROOT / "bench" / "results"
RESULTS = {
    "benchmark": "nfq-pole-balancing",
    "budgets": [50],
    "rows": {"50": {"trials": 4, "final": 3, "any": 4, "mean_transitions": 400.0}},
}


def _doc(tmp_path, body: str = "old", marker: str = "r.json"):
    (tmp_path / "r.json").write_text(json.dumps(RESULTS))
    doc = tmp_path / "doc.md"
    doc.write_text(f"# T\n\ntext\n<!-- table: {marker} -->\n{body}\n<!-- /table -->\nend\n")
    return doc


def test_blocks_are_rendered_by_the_benchmark_script(tmp_path):
    doc = _doc(tmp_path)
    assert blocks(doc.read_text()) == ["r.json"]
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
    (tmp_path / "y.json").write_text('{"benchmark": "nope"}')
    with pytest.raises(ValueError, match="no benchmark protocol 'nope'"):
        results_table(tmp_path / "y.json")


def test_bench_report_check_on_the_command_line(tmp_path, monkeypatch):
    doc = _doc(tmp_path)
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    stale = runner.invoke(app, ["bench", "report", "--check", str(doc)])
    assert stale.exit_code == 1 and "differ" in stale.output
    assert runner.invoke(app, ["bench", "report", str(doc)]).exit_code == 0
    current = runner.invoke(app, ["bench", "report", "--check", str(doc)])
    assert current.exit_code == 0 and "match" in current.output


def test_bench_report_checks_every_page_of_docs_with_tables(tmp_path, monkeypatch):
    """Without a document named, every docs/*.md with generated blocks is checked."""
    (tmp_path / "docs").mkdir()
    (tmp_path / "r.json").write_text(json.dumps(RESULTS))
    current = regenerate("<!-- table: r.json -->\nx\n<!-- /table -->\n", tmp_path)
    (tmp_path / "docs" / "a.md").write_text(current)
    (tmp_path / "docs" / "b.md").write_text("<!-- table: r.json -->\nstale\n<!-- /table -->\n")
    (tmp_path / "docs" / "c.md").write_text("no tables\n")
    assert documents(tmp_path / "docs") == [tmp_path / "docs" / "a.md", tmp_path / "docs" / "b.md"]
    monkeypatch.chdir(tmp_path)
    stale = runner_invoke(["bench", "report", "--check"])
    assert stale.exit_code == 1 and "docs/b.md: tables differ" in stale.output
    assert "docs/a.md: all 1 generated tables match" in stale.output
    assert runner_invoke(["bench", "report"]).exit_code == 0
    assert runner_invoke(["bench", "report", "--check"]).exit_code == 0


def test_every_compact_file_of_the_repository_renders_its_table():
    """The tables need nothing but the compact files in git (no trial folders)."""
    files = [f for f in sorted(COMPACT.glob("*.json")) if "benchmark" in json.loads(f.read_text())]
    assert len(files) >= 50
    for f in files:
        assert "|" in results_table(f), f.name


def test_git_keeps_only_compact_files_in_bench_results():
    listed = subprocess.run(
        ["git", "ls-files", "bench/results"], cwd=ROOT, capture_output=True, text=True
    )
    if listed.returncode != 0:
        pytest.skip("not a git checkout")
    tracked = listed.stdout.split()
    assert tracked and all(p.count("/") == 2 and p.endswith(".json") for p in tracked), [
        p for p in tracked if p.count("/") != 2 or not p.endswith(".json")
    ][:5]


def runner_invoke(args: list[str]):
    return CliRunner().invoke(app, args)
