"""The bad-input probe (loopfit.bench.scripts.input_probe): its cases, its classifier, and
its quick form end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from loopfit.bench.scripts import input_probe as probe

PANEL = """Usage: python -m loopfit.cli learn [OPTIONS] {task}
Try 'python -m loopfit.cli learn --help' for help.
╭─ Error ──────────────────────────────────────────────────────────────────────╮
│ Invalid value for '--episodes': Input should be greater than or equal to     │
│ 1                                                                            │
╰──────────────────────────────────────────────────────────────────────────────╯
"""
RICH_TRACEBACK = """╭───────────────────── Traceback (most recent call last) ──────────────────────╮
│ /x/pathlib.py:931 in iterdir                                                 │
╰──────────────────────────────────────────────────────────────────────────────╯
UnicodeDecodeError: 'utf-8' codec can't decode byte 0x80 in position 128:
invalid start byte
"""
PLAIN_TRACEBACK = """Traceback (most recent call last):
  File "x.py", line 1, in <module>
KeyError: 'cost'
"""


def test_the_catalogue_has_at_least_200_distinct_cases_in_every_group():
    cases = probe.all_cases()
    assert len(cases) >= 200
    assert len({c.id for c in cases}) == len(cases)
    groups = {c.group for c in cases}
    for group in ("cli-learn", "cli-eval", "cli-collect", "cli-compare", "cli-bench",
                  "cli-tune", "config-file", "data-file", "model-file", "gym-env",
                  "python-api", "run-dir/resume"):  # fmt: skip
        assert group in groups
    for case in cases:
        assert (case.command is None) != (case.api is None), case.id
        assert case.names or case.expect_ok, f"{case.id}: which words must a message hold?"
    assert set(probe.QUICK) <= {c.id for c in cases} and len(probe.QUICK) == 10


def test_a_timeout_is_a_hang_and_exit_0_a_silent_acceptance_unless_valid():
    assert probe.classify_cli(None, "", "", ["--seed"])[0] == probe.HANG
    outcome, message = probe.classify_cli(0, "table\n| nan | 3 |\nrun directory: o\n", "", [])
    assert outcome == probe.SILENT and "nan" in message
    assert probe.classify_cli(0, "done\n", "", [], expect_ok=True) == (probe.OK, "done")


def test_an_error_panel_is_one_message_clear_when_it_names_the_input():
    outcome, message = probe.classify_cli(2, "", PANEL, ["--episodes"])
    assert outcome == probe.CLEAR
    assert message == "Invalid value for '--episodes': Input should be greater than or equal to 1"
    assert probe.classify_cli(2, "", PANEL, ["--seed"])[0] == probe.NAMELESS
    assert probe.classify_cli(2, "", PANEL, ["--episodes"], expect_ok=True)[0] == probe.REFUSED


def test_a_one_line_error_names_a_field_or_its_option_alike():
    stdout = "setting: ...\nerror: greedy_per_round must lie in [0, 1], got 3\n"
    outcome, message = probe.classify_cli(2, stdout, "", ["greedy-per-round"])
    assert outcome == probe.CLEAR and message.startswith("error: greedy_per_round")
    outcome, message = probe.classify_cli(
        2, "error: expected non-negative integer\n", "", ["--seed"]
    )
    assert (outcome, message) == (probe.NAMELESS, "error: expected non-negative integer")


def test_a_traceback_is_one_whatever_its_message_names():
    outcome, message = probe.classify_cli(1, "", RICH_TRACEBACK, ["c.yaml"])
    assert outcome == probe.TRACEBACK
    assert message == (
        "UnicodeDecodeError: 'utf-8' codec can't decode byte 0x80 in position 128: "
        "invalid start byte"
    )
    assert probe.classify_cli(1, "", PLAIN_TRACEBACK, ["cost"]) == (
        probe.TRACEBACK,
        "KeyError: 'cost'",
    )


def _raised(call) -> dict:
    try:
        call()
    except Exception as error:
        return {"raised": {"type": type(error).__name__, "message": str(error),
                           "deliberate": probe.deliberate(error)}}  # fmt: skip
    raise AssertionError("no exception")


def test_a_python_error_is_clear_only_when_loopfit_raised_it_on_purpose():
    from loopfit.experiment import LearnConfig

    on_purpose = _raised(lambda: LearnConfig(episodes=0))
    assert probe.classify_api(on_purpose, ["episodes"])[0] == probe.CLEAR
    assert probe.classify_api(on_purpose, ["seed"])[0] == probe.NAMELESS
    by_numpy = _raised(lambda: np.zeros(-1))
    assert probe.classify_api(by_numpy, ["n"])[0] == probe.TRACEBACK
    assert probe.deliberate(FileNotFoundError(2, "No such file", "x.yaml"))
    assert probe.classify_api({"returned": "array([nan])"}, ["x"]) == (
        probe.SILENT,
        "returned array([nan])",
    )
    assert probe.classify_api({"hang": True}, ["x"])[0] == probe.HANG


def test_the_catalogue_renders_every_group_with_its_totals(tmp_path):
    record = probe.Record("c-1", "cli-x", "bad | value", "1..2", "loopfit x --y `z`",
                          probe.TRACEBACK, 1, "KeyError: 'a'")  # fmt: skip
    results = probe.results_of([record], "python -m loopfit.bench.scripts.input_probe", False)
    text = probe.catalogue(results)
    assert "## cli-x" in text and "| traceback | 1 |" in text
    assert "bad \\| value" in text and "`` loopfit x --y `z` ``" in text
    stored = tmp_path / "results.json"
    stored.write_text(json.dumps(results))
    probe.main(["--from", str(stored), "--catalogue", str(tmp_path / "c.md")])
    assert (tmp_path / "c.md").read_text() == text


def test_the_quick_form_runs_and_classifies_known_cases(tmp_path):
    """The ten quick cases end to end (subprocesses and the worker): an output folder that is
    a file and an empty model file, tracebacks once, are clear errors; a NaN action into the
    Gymnasium env is still accepted (change it here once it is refused)."""
    probe.main(["--quick", "--out", str(tmp_path), "--catalogue", str(tmp_path / "c.md")])
    results = json.loads((tmp_path / "results.json").read_text())
    outcomes = {r["id"]: r["outcome"] for r in results["cases"]}
    assert len(outcomes) == 10 and sum(results["totals"].values()) == 10
    assert outcomes["learn-out-file"] == probe.CLEAR
    assert outcomes["learn-episodes-zero"] == probe.CLEAR
    assert outcomes["api-load-model-zero"] == probe.CLEAR
    assert outcomes["api-learnconfig-episodes-zero"] == probe.CLEAR
    assert outcomes["gym-continuous-nan"] == probe.SILENT
    assert "# Bad inputs" in (tmp_path / "c.md").read_text()


@pytest.mark.parametrize("text", ["", "no traceback here"])
def test_no_traceback_without_its_header(text):
    assert not probe.has_traceback(text)
