"""The results store: trials outside the repository, one compact file per results set."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from loopfit.bench.store import (
    DEFAULT_STORE,
    STORE_ENV,
    compact_path,
    default_out,
    is_results_set,
    publish,
    store_root,
    write_compact,
)
from loopfit.bench.tables import results_table
from loopfit.cli import app

runner = CliRunner()


def test_the_store_is_the_environment_variable_else_bench_store(tmp_path, monkeypatch):
    monkeypatch.delenv(STORE_ENV, raising=False)
    assert store_root() == DEFAULT_STORE and default_out("x") == DEFAULT_STORE / "x"
    monkeypatch.setenv(STORE_ENV, str(tmp_path))
    assert default_out("nfq-mountaincar") == tmp_path / "nfq-mountaincar"
    assert is_results_set(tmp_path / "a") and not is_results_set(tmp_path / "a" / "workers-1")
    assert compact_path(tmp_path / "a") == DEFAULT_STORE.parent / "results" / "a.json"


def test_a_finished_run_of_a_results_set_writes_its_compact_file(tmp_path, monkeypatch):
    monkeypatch.setenv(STORE_ENV, str(tmp_path / "store"))
    monkeypatch.chdir(tmp_path)
    run = tmp_path / "store" / "set-a"
    run.mkdir(parents=True)
    (run / "results.json").write_text(json.dumps({"benchmark": "speed", "x": 1}))
    assert publish(run) == compact_path(run)
    assert json.loads((tmp_path / "bench" / "results" / "set-a.json").read_text())["x"] == 1
    elsewhere = tmp_path / "scratch"
    elsewhere.mkdir()
    (elsewhere / "results.json").write_text("{}")
    assert publish(elsewhere) is None
    with pytest.raises(ValueError, match="names no benchmark"):
        write_compact(elsewhere)
    with pytest.raises(FileNotFoundError, match="has not finished"):
        write_compact(tmp_path)


def test_a_protocol_run_puts_its_trials_in_the_store_and_its_compact_file_in_git(
    tmp_path, monkeypatch
):
    """`loopfit bench run NAME --store DIR`: trials under DIR/NAME, bench/results/NAME.json
    beside the working folder's other compact files, and the table renders from it."""
    monkeypatch.delenv(STORE_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    args = ["bench", "run", "nfq-mountaincar", "--workers", "1", "--trials", "1"]
    result = runner.invoke(app, [*args, "--episodes", "2", "--store", str(tmp_path / "s")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "s" / "nfq-mountaincar" / "trial-000" / "summary.json").exists()
    compact = tmp_path / "bench" / "results" / "nfq-mountaincar.json"
    assert "compact file" in result.output and compact.exists()
    stored = tmp_path / "s" / "nfq-mountaincar" / "results.json"
    assert json.loads(compact.read_text()) == json.loads(stored.read_text())
    assert results_table(compact) == results_table(stored)


def test_bench_compact_on_the_command_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = tmp_path / "old" / "nfq-x"
    run.mkdir(parents=True)
    (run / "results.json").write_text(json.dumps({"benchmark": "speed"}))
    result = runner.invoke(app, ["bench", "compact", str(run), "--to", str(tmp_path / "c")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "c" / "nfq-x.json").exists()
    assert runner.invoke(app, ["bench", "compact"]).exit_code == 2
    missing = runner.invoke(app, ["bench", "compact", str(tmp_path)])
    assert missing.exit_code == 2 and "has not finished" in missing.output
