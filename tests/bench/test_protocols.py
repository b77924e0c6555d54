"""The benchmark registry: every bench script is a protocol, with the options it claims."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from loopfit.bench.protocols import PROTOCOLS, Protocol, protocol, script_arguments
from loopfit.cli import app

SOURCE = Path(__file__).resolve().parents[2] / "src" / "loopfit" / "bench"
SCRIPTS = SOURCE / "scripts"
NFQ_TABLES = SOURCE / "nfq_tables.py"
CONFIGS = Path(__file__).resolve().parents[2] / "bench" / "configs"
runner = CliRunner()


def _options(script: Path) -> str:
    """The source that defines the script's command line (nfq_tables for its users)."""
    text = script.read_text()
    if "from loopfit.bench import nfq_tables" in text:
        text += NFQ_TABLES.read_text()
    return text


def test_every_bench_script_is_a_registered_protocol_and_back():
    scripts = {p.name for p in SCRIPTS.glob("*.py")} - {"__init__.py"}
    registered = {p.script for p in PROTOCOLS}
    assert scripts == registered
    assert len({p.name for p in PROTOCOLS}) == len(PROTOCOLS)


@pytest.mark.parametrize("p", PROTOCOLS, ids=lambda p: p.name)
def test_the_options_a_protocol_claims_are_its_scripts(p):
    source = _options(SCRIPTS / p.script)
    claimed = {
        p.trials_option: p.trials_option is not None,
        "--workers": p.workers,
        "--quick": p.quick,
        "--out": p.out,
    }
    for option, has in claimed.items():
        if option is not None:
            assert (f'"{option}"' in source) == has, (p.name, option)


def test_script_arguments_map_the_uniform_options():
    assert script_arguments(protocol("online-taxi"), trials=4, workers=2, out="o", quick=True) == [
        "--seeds",
        "4",
        "--workers",
        "2",
        "--out",
        "o",
        "--quick",
    ]
    assert script_arguments(protocol("nfq-pole-balancing"), trials=5, extra=["--epochs", "9"]) == [
        "--repetitions",
        "5",
        "--epochs",
        "9",
    ]
    with pytest.raises(ValueError, match="no trials"):
        script_arguments(protocol("speed"), trials=2)
    with pytest.raises(ValueError, match="no --quick"):
        script_arguments(protocol("mountaincar-optimum"), quick=True)
    with pytest.raises(ValueError, match=">= 1"):
        script_arguments(protocol("nfq-mountaincar"), trials=0)
    with pytest.raises(KeyError, match="registered: nfq-pole-balancing"):
        protocol("nope")


def test_bench_list_and_run_on_the_command_line(monkeypatch, tmp_path):
    listed = runner.invoke(app, ["bench", "list"])
    assert listed.exit_code == 0
    for p in PROTOCOLS:
        assert p.name in listed.output
    seen = {}

    def fake_load(p):
        import sys
        import types

        def main():
            seen["script"], seen["argv"] = p.script, list(sys.argv[1:])

        return types.SimpleNamespace(main=main)

    monkeypatch.setattr(Protocol, "load", fake_load)
    args = ["bench", "run", "online-cartpole-study", "--trials", "2", "--workers=1", "--quick"]
    result = runner.invoke(app, [*args, "--learners", "sarsa", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert seen["script"] == "online_cartpole_study.py"
    assert seen["argv"] == [
        "--seeds",
        "2",
        "--workers",
        "1",
        "--out",
        str(tmp_path),
        "--quick",
        "--learners",
        "sarsa",
    ]
    import os

    monkeypatch.setenv("LOOPFIT_EXECUTOR", "local")  # restored after the test
    result = runner.invoke(app, ["bench", "run", "speed", "--ray", "--quick"])
    assert result.exit_code == 0 and os.environ["LOOPFIT_EXECUTOR"] == "ray"
    assert seen["argv"] == ["--quick"]
    result = runner.invoke(app, ["bench", "run", "speed", "--ray", "10.0.0.5:6379"])
    assert result.exit_code == 0 and os.environ["LOOPFIT_EXECUTOR"] == "ray:10.0.0.5:6379"
    bad = runner.invoke(app, ["bench", "run", "speed", "--trials", "3"])
    assert bad.exit_code == 2 and "no trials to count" in bad.output
    bad = runner.invoke(app, ["bench", "run", "nfq-mountaincar", "--trials", "x"])
    assert bad.exit_code == 2 and "integer" in bad.output
    bad = runner.invoke(app, ["bench", "run"])
    assert bad.exit_code == 2 and "bench list" in bad.output
    monkeypatch.delenv("LOOPFIT_RESULTS", raising=False)
    result = runner.invoke(app, ["bench", "run", "speed", "--store", str(tmp_path), "--quick"])
    assert result.exit_code == 0 and os.environ["LOOPFIT_RESULTS"] == str(tmp_path)
    assert seen["argv"] == ["--quick"]
    monkeypatch.delenv("LOOPFIT_RESULTS")
    monkeypatch.chdir(tmp_path)  # a script of the same name in the working folder is not run
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "speed.py").write_text("raise SystemExit('ran the local file')")
    assert runner.invoke(app, ["bench", "speed"]).exit_code == 0
    bad = runner.invoke(app, ["bench", "run", "nope"])
    assert bad.exit_code == 2 and "registered" in bad.output


def test_an_explicit_script_path_runs_that_file(tmp_path):
    script = tmp_path / "mine.py"
    script.write_text("import sys\nprint('ran', sys.argv[1:])\n")
    result = runner.invoke(app, ["bench", "run", str(script), "--x", "1"])
    assert result.exit_code == 0 and "ran ['--x', '1']" in result.output
    assert runner.invoke(app, ["bench", "run", str(tmp_path / "none.py")]).exit_code == 2


def test_the_recorded_settings_are_the_ones_bench_configs_records():
    import yaml

    for p in PROTOCOLS:
        setting = getattr(p.load(), "SETTING", None)
        if setting is not None:
            assert yaml.safe_load((CONFIGS / f"{p.name}.yaml").read_text()) == setting, p.name


def test_the_sources_cite_the_published_work():
    for p in PROTOCOLS:
        assert "SPECS" not in p.source and "seed 00" not in p.source, p.name


QUICK = [p for p in PROTOCOLS if p.quick]


@pytest.mark.parametrize("p", QUICK, ids=lambda p: p.name)
def test_every_protocol_runs_in_its_quick_form(p, tmp_path, monkeypatch):
    """`loopfit bench run NAME --quick` end to end, in this process, on one worker."""
    monkeypatch.delenv("LOOPFIT_EXECUTOR", raising=False)
    monkeypatch.chdir(tmp_path)  # anything a script writes beside --out stays here
    args = ["bench", "run", p.name, "--quick", "--out", str(tmp_path / "out")]
    if p.workers:
        args += ["--workers", "1"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output + repr(result.exception)
    written = [f for f in tmp_path.rglob("*") if f.is_file() and f.suffix in (".json", ".csv")]
    assert written, f"{p.name} --quick wrote no results"


def test_a_resumed_benchmark_gives_the_table_of_one_run_straight(tmp_path, monkeypatch):
    """Interrupted after its first trial and run again, a benchmark runs only the missing
    trial and tabulates exactly what one uninterrupted run does."""
    from loopfit.bench.tables import results_table

    monkeypatch.chdir(tmp_path)
    base = ["bench", "run", "nfq-mountaincar", "--workers", "1", "--episodes", "3"]
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    assert runner.invoke(app, [*base, "--trials", "2", "--out", str(straight)]).exit_code == 0
    assert runner.invoke(app, [*base, "--trials", "1", "--out", str(resumed)]).exit_code == 0
    first = (resumed / "trial-000" / "summary.json").read_text()
    assert not (resumed / "trial-001").exists()
    assert runner.invoke(app, [*base, "--trials", "2", "--out", str(resumed)]).exit_code == 0
    assert (resumed / "trial-000" / "summary.json").read_text() == first  # not rerun

    def figures(results: Path) -> str:
        """The table without the run's wall time and bound (measured by each run itself)."""
        lines = results_table(results).splitlines()
        assert any(line.startswith("wall time ") for line in lines)
        return "\n".join(line for line in lines if not line.startswith("wall time "))

    table = figures(straight / "results.json")
    assert table == figures(resumed / "results.json") and "loopfit" in table
    assert not (tmp_path / "bench" / "results").exists()  # not a results set of the store

    def learned(folder):  # what each trial learned, without its wall time and machine
        import json

        out = []
        for k in (0, 1):
            summary = json.loads((folder / f"trial-00{k}" / "summary.json").read_text())
            out.append({key: summary[key] for key in ("episodes", "cycles_total", "best")})
        return out

    assert learned(straight) == learned(resumed)


def test_a_configuration_may_name_a_variant_of_the_benchmark_task(tmp_path, monkeypatch):
    """The iterative-table protocol learns on the task the YAML names (the same test set and
    criterion, another cost) and records which one it was."""
    import json

    monkeypatch.chdir(tmp_path)
    config = tmp_path / "variant.yaml"
    config.write_text("task: mountaincar-speed-limit\niterations_per_episode: 1\n")
    out = tmp_path / "out"
    args = ["bench", "run", "nfq-mountaincar", "--workers", "1", "--trials", "1"]
    result = runner.invoke(
        app, [*args, "--episodes", "2", "--config", str(config), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    results = json.loads((out / "results.json").read_text())
    assert results["task"] == "mountaincar-speed-limit" and "task" not in results["overrides"]
    learned = (out / "trial-000" / "config.yaml").read_text()
    assert "task: mountaincar-speed-limit" in learned
