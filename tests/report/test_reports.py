"""report.html of runs and comparisons: produced, valid and self-contained (benchmarks:
tests/bench/test_report.py)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from loopfit.cli import app
from loopfit.experiment import LearnConfig, learn, learn_offline
from loopfit.learn import NFQConfig, RpropConfig
from loopfit.report.reports import map_variables, write_report

from .test_html import parse

SMALL = NFQConfig(rprop=RpropConfig(epochs=10))
ROOT = Path(__file__).resolve().parents[2]


def _self_contained(text: str) -> list[str]:
    """The page's src/href values, after checking it is well formed and refers nowhere."""
    checker = parse(text)
    refs = [v for _, k, v in checker.attrs if k in ("src", "href") and v is not None]
    assert all(v.startswith("data:") for v in refs), [v[:40] for v in refs]
    assert not re.search(r"(src|href)\s*=\s*[\"']?\s*(https?:|//|file:)", text)
    return refs


@pytest.fixture(scope="module")
def pole_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "pole"
    learn(LearnConfig(task="pole-balance", episodes=3, seed=2, settings=SMALL), out)
    return out


def test_run_report_holds_every_section_and_embeds_its_pictures(pole_run):
    page = write_report(pole_run)
    assert page == pole_run / "report.html"
    text = page.read_text()
    refs = _self_contained(text)
    for heading in (
        "Result of the run",
        "Test statistics beside the designed controllers",
        "Learning curve",
        "Test trajectories",
        "Value function and policy",
        "The data",
        "Animation",
        "Configuration",
    ):
        assert f"<h2>{heading}</h2>" in text, heading
    assert sum(r.startswith("data:image/png") for r in refs) >= 6
    assert sum(r.startswith("data:image/gif") for r in refs) == 1
    for name in ("learning_curve_episode", "value_map", "transitions", "test_start0"):
        assert (pole_run / "plots" / f"{name}.png").exists()
        assert (pole_run / "plots" / f"{name}.svg").exists()
    assert "NFQ (latest)" in text or "NFQ (best)" in text


def test_offline_run_report(pole_run, tmp_path):
    config = LearnConfig(task="pole-balance", episodes=1, seed=0, settings=SMALL)
    learn_offline(config, pole_run, tmp_path / "offline", 2)
    text = write_report(tmp_path / "offline").read_text()
    _self_contained(text)
    assert "<h2>Value function and policy</h2>" in text


def test_comparison_and_cli_reports(pole_run, tmp_path):
    runner = CliRunner()
    result = runner.invoke(
        app,
        [
            "compare",
            "pole-balance",
            "--controllers",
            f"run:{pole_run}",
            "--starts",
            "5",
            "--cycles",
            "50",
            "--plots",
            "1",
            "--out",
            str(tmp_path / "cmp"),
        ],
    )
    assert result.exit_code == 0, result.output
    text = (tmp_path / "cmp" / "report.html").read_text()
    _self_contained(text)
    assert "NFQ (pole)" in text and text.count("data:image/png") == 1
    again = runner.invoke(app, ["report", str(tmp_path / "cmp"), "--out", str(tmp_path / "r.html")])
    assert again.exit_code == 0 and (tmp_path / "r.html").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    missing = runner.invoke(app, ["report", str(empty)])
    assert missing.exit_code != 0 and "config.yaml" in missing.output


def test_every_report_variable_pair_exists_for_its_plant():
    from loopfit.tasks import make_task, task_names

    for name in task_names():
        try:
            task = make_task(name)
        except ValueError:  # a Gymnasium task whose extra (MuJoCo) is not installed
            continue
        pair = map_variables(task)
        if pair is not None:
            assert set(pair) <= set(task.plant.state_names), name


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium not installed")
def test_report_renders_with_its_images_in_headless_chromium(pole_run, tmp_path):
    write_report(pole_run)
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "loopfit.bench.scripts.report_screenshot",
            "--run",
            str(pole_run),
            "--out",
            str(tmp_path / "shot"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr
    figures = json.loads((tmp_path / "shot" / "report-screenshot.json").read_text())
    assert figures["images_in_browser_dom"] == figures["embedded_images"] >= 7
    assert figures["ink_ratio"] > 2.0
