"""Bad inputs and faults, tried one by one: what loopfit does with each, as a catalogue.

Run with ``loopfit bench input-probe [--out DIR] [--catalogue docs/bad-inputs.md] [--quick]
[--jobs N] [--only ID,GROUP]`` (or ``python -m loopfit.bench.scripts.input_probe``);
``--from results.json`` writes the catalogue of a stored run without running anything. Each
:class:`Case` is one bad input (an out-of-range, wrong-type, missing or empty option, a
corrupt or NaN-laden file, a run folder changed under its feet, a Gymnasium env or a public
constructor given garbage) or a fault (a benchmark's parent killed), tried in a temporary
folder of its own:

* command-line cases run ``python -m loopfit.cli ...`` as a subprocess (60 s limit, tiny
  budgets: one episode, five Rprop epochs, the 200-start mass-spring regulator);
* Python-API and Gymnasium cases run in one worker subprocess that loops over them.

Every outcome is classified (:func:`classify_cli`, :func:`classify_api`): ``clear error``
(non-zero exit or a deliberate exception, no traceback, a one-line message naming the input),
``error without the input's name``, ``traceback``, ``silent acceptance`` (exit 0 or no
exception on invalid input), ``hang`` (timeout), ``ok`` (a valid-but-odd input accepted, as
it should be) and ``valid input refused``. ``--out`` gets ``results.json`` (one record per
case), ``--catalogue`` the Markdown catalogue (docs/bad-inputs.md). ``--quick`` runs
:data:`QUICK`, ten cases, as a smoke test.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import linecache
import os
import platform
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from loopfit import control, data, experiment, learn, loop, metrics, plants, tasks
from loopfit.control.baselines import lqr_baseline
from loopfit.learn.models import load_model
from loopfit.learn.registry import make_learner

BENCHMARK = "input-probe"
MODULE = "loopfit.bench.scripts.input_probe"
TIMEOUT_S = 60
"""Seconds a command-line case (or one Python case in the worker) may take: then a hang."""
EXCERPT = 200
"""Characters of a message kept in the results."""

CLEAR = "clear error"
NAMELESS = "error without the input's name"
TRACEBACK = "traceback"
SILENT = "silent acceptance"
HANG = "hang"
OK = "ok"
REFUSED = "valid input refused"
OUTCOMES = (CLEAR, NAMELESS, TRACEBACK, SILENT, HANG, OK, REFUSED)

Prepare = Callable[[Path], None]
Check = Callable[[Path, str], str | None]
"""Looks at the case folder and the command's output after the run; a sentence describing a
defect it found (the outcome becomes silent acceptance), or ``None``."""


@dataclass(frozen=True)
class Case:
    """One bad input or fault: what it is, what would be valid, and how it is tried.

    ``command`` is a ``loopfit`` command line (shell words), with ``{tmp}`` the case's
    folder, ``{run}`` a copy of a small finished run there and ``{data}`` a copy of two
    collected episodes; or ``api`` a Python expression evaluated in :func:`namespace`, with
    ``tmp`` that folder. ``names`` are the words a good message contains (all of them,
    case-insensitive). ``expect_ok`` marks a valid-but-odd input whose acceptance is right;
    ``check`` looks for a defect an accepted command left behind.
    """

    id: str
    group: str
    bad: str
    valid: str
    names: tuple[str, ...] = ()
    command: str | None = None
    api: str | None = None
    prepare: Prepare | None = None
    before: tuple[str, ...] = ()
    check: Check | None = None
    expect_ok: bool = False
    uses: tuple[str, ...] = ()
    timeout_s: int = TIMEOUT_S
    watch_listeners: bool = False
    kill_parent: bool = False

    @property
    def fixtures(self) -> set[str]:
        """The fixtures (``run``, ``data``) the case copies into its folder."""
        text = " ".join([self.command or "", *self.before])
        return {f for f in ("run", "data") if "{" + f + "}" in text} | set(self.uses)

    @property
    def shown(self) -> str:
        """How the catalogue shows the input: the command line or the Python call."""
        return f"loopfit {self.command}" if self.command else str(self.api)


@dataclass
class Record:
    """What one case did (a row of ``results.json``)."""

    id: str
    group: str
    description: str
    valid: str
    input: str
    outcome: str
    exit_code: int | None
    message: str
    note: str = ""


# -- classification -----------------------------------------------------------------------

_BOX = str.maketrans("│┃║", "   ", "╭╮╰╯─━┏┓┗┛┌┐└┘┬┴├┤┼┡┩╇┯┷═╞╡╪")
_USAGE = ("Usage:", "Try '")


def _lines(text: str) -> list[str]:
    """The non-empty lines of ``text``, without box-drawing characters and runs of spaces."""
    return [s for s in (" ".join(line.translate(_BOX).split()) for line in text.splitlines()) if s]


def has_traceback(*texts: str) -> bool:
    """Whether an output shows a Python traceback (plain or Rich's)."""
    return any("Traceback (most recent call last)" in t for t in texts)


_EXCEPTION = re.compile(r"^[A-Za-z_][\w.]*(Error|Exception|Exit|Interrupt|Warning)\b")


def exception_line(text: str) -> str:
    """The ``Type: message`` that ends a traceback, joined where the terminal wrapped it
    (else the last non-empty line)."""
    lines = _lines(text)
    starts = [i for i, line in enumerate(lines) if _EXCEPTION.match(line)]
    return " ".join(lines[starts[-1] :]) if starts else (lines[-1] if lines else "")


def _panel(text: str) -> str | None:
    """The joined lines of the last Rich error panel (``╭─ Error ─╮ ... ╰──╯``) in ``text``."""
    lines = text.splitlines()
    tops = [i for i, line in enumerate(lines) if line.lstrip().startswith("╭")]
    if not tops:
        return None
    body = []
    for line in lines[tops[-1] + 1 :]:
        if line.lstrip().startswith("╰"):
            break
        body.append(" ".join(line.translate(_BOX).split()))
    return " ".join(b for b in body if b) or None


def error_message(stdout: str, stderr: str) -> str:
    """The one logical line a failed command ends with: its error panel (joined), else the
    last ``error:`` line, else the last line of stderr or stdout."""
    for text in (stderr, stdout):
        panel = _panel(text)
        if panel:
            return panel
    for text in (stdout, stderr):
        errors = [s for s in _lines(text) if s.lower().startswith("error")]
        if errors:
            return errors[-1]
    for text in (stderr, stdout):
        lines = [s for s in _lines(text) if not s.startswith(_USAGE)]
        if lines:
            return lines[-1]
    return "(no message)"


def _folded(text: str) -> str:
    """``text`` lower-cased with ``_`` as ``-`` (a field ``train_cycles`` names the option
    ``--train-cycles`` and back)."""
    return text.lower().replace("_", "-")


def names_input(message: str, names: Sequence[str]) -> bool:
    """Whether ``message`` contains every one of ``names`` (case-insensitive, ``_`` and
    ``-`` alike)."""
    folded = _folded(message)
    return all(_folded(name) in folded for name in names)


def _accepted_evidence(stdout: str, stderr: str) -> str:
    """What an accepted command printed that shows its input: the first line with NaN if
    any, else the last two lines of its output."""
    lines = _lines(stdout) or _lines(stderr)
    nan = [s for s in lines if re.search(r"\bnan\b", s, re.IGNORECASE)]
    return nan[0] if nan else " / ".join(lines[-2:]) or "(no output)"


def classify_cli(
    exit_code: int | None,
    stdout: str,
    stderr: str,
    names: Sequence[str],
    expect_ok: bool = False,
) -> tuple[str, str]:
    """The outcome and message of a command: ``exit_code`` ``None`` is a timeout."""
    if exit_code is None:
        return HANG, "no exit within the time limit"
    if exit_code == 0:
        return (OK if expect_ok else SILENT), _accepted_evidence(stdout, stderr)
    if has_traceback(stdout, stderr):
        return TRACEBACK, exception_line(stderr if has_traceback(stderr) else stdout)
    message = error_message(stdout, stderr)
    if expect_ok:
        return REFUSED, message
    return (CLEAR if names_input(message, names) else NAMELESS), message


def classify_api(result: dict, names: Sequence[str], expect_ok: bool = False) -> tuple[str, str]:
    """The outcome and message of a Python call, from the worker's record of it: ``hang``,
    or ``raised`` (the exception's type and message, and whether it was ``deliberate``),
    or what the call ``returned``."""
    if result.get("hang"):
        return HANG, "no return within the time limit"
    raised = result.get("raised")
    if raised is None:
        return (OK if expect_ok else SILENT), f"returned {result.get('returned', '')}"
    message = f"{raised['type']}: {raised['message']}"
    if not raised["deliberate"]:
        return TRACEBACK, message
    if expect_ok:
        return REFUSED, message
    one_line = "\n" not in raised["message"].strip()
    clear = one_line and names_input(raised["message"], names)
    return (CLEAR if clear else NAMELESS), message


_BINDING = re.compile(r"unexpected keyword argument|required positional argument|positional arg")
_OWN = ("loopfit", "gymnasium")
"""Packages whose ``raise`` statements are deliberate errors (Gymnasium checks its API)."""


def deliberate(error: BaseException) -> bool:
    """Whether ``error`` was raised on purpose: by a ``raise`` statement of loopfit's (or
    Gymnasium's) own code, an OSError naming its file, or Python's check of a call's
    arguments; not one that numpy, torch, safetensors, pyarrow, YAML or an operation of
    loopfit's (an index, a conversion) raised."""
    if isinstance(error, OSError) and error.filename is not None:
        return True
    if isinstance(error, TypeError) and _BINDING.search(str(error)):
        return True  # Python's own check of a call's arguments, naming the argument
    tb = error.__traceback__
    if tb is None:
        return False
    while tb.tb_next is not None:
        tb = tb.tb_next
    filename = tb.tb_frame.f_code.co_filename
    if not any(f"{os.sep}{package}{os.sep}" in filename for package in _OWN):
        return False
    return linecache.getline(filename, tb.tb_lineno).lstrip().startswith("raise")


# -- preparing the bad files --------------------------------------------------------------


def write(relative: str, content: str | bytes) -> Prepare:
    """A preparation writing ``content`` to ``relative`` in the case folder."""

    def prepare(tmp: Path) -> None:
        path = tmp / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)

    return prepare


def delete(*relatives: str) -> Prepare:
    """A preparation deleting files (or folders) of the case folder."""

    def prepare(tmp: Path) -> None:
        for relative in relatives:
            path = tmp / relative
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()

    return prepare


def folder(relative: str) -> Prepare:
    """A preparation making an (empty) folder."""
    return lambda tmp: (tmp / relative).mkdir(parents=True, exist_ok=True)


def chain(*steps: Prepare) -> Prepare:
    """The preparations ``steps`` one after the other."""

    def prepare(tmp: Path) -> None:
        for step in steps:
            step(tmp)

    return prepare


def network(change: Callable[[dict, dict], None], target: str = "run/network.safetensors"):
    """A preparation rewriting the run's network file: ``change(arrays, metadata)`` edits
    the stored arrays and metadata in place (the run's best networks are deleted, so the
    latest one is what loads)."""

    def prepare(tmp: Path) -> None:
        from safetensors import safe_open
        from safetensors.numpy import load_file, save_file

        source = tmp / "run" / "network.safetensors"
        with safe_open(str(source), framework="numpy") as f:
            metadata = dict(f.metadata() or {})
        arrays = dict(load_file(str(source)))
        change(arrays, metadata)
        for best in (tmp / "run").glob("best*.safetensors"):
            best.unlink()
        save_file(arrays, str(tmp / target), metadata=metadata or None)

    return prepare


def spec(**values: Any) -> Callable[[dict, dict], None]:
    """A network change: the fields ``values`` set in the stored spec (its JSON metadata)."""

    def change(arrays: dict, metadata: dict) -> None:
        stored = json.loads(metadata["spec"])
        stored.update(values)
        metadata["spec"] = json.dumps(stored)

    return change


def arrays(**values: Callable[[np.ndarray], np.ndarray]) -> Callable[[dict, dict], None]:
    """A network change: each named stored array replaced by ``function(array)``."""

    def change(stored: dict, metadata: dict) -> None:
        for name, function in values.items():
            stored[name] = np.ascontiguousarray(function(stored[name]))

    return change


def resized(inputs: int) -> Callable[[dict, dict], None]:
    """A network change: a consistent network of ``inputs`` inputs (spec, parameters and
    input scaling agree), not the run's own input count."""

    def change(stored: dict, metadata: dict) -> None:
        fields_ = json.loads(metadata["spec"])
        fields_["inputs"] = inputs
        sizes = [inputs, *fields_["hidden"], fields_["outputs"]]
        count = sum(o * i + o for i, o in zip(sizes[:-1], sizes[1:], strict=True))
        metadata["spec"] = json.dumps(fields_)
        stored["theta"] = np.zeros(count, np.float32)
        stored["input_mean"] = np.zeros(inputs, np.float32)
        stored["input_std"] = np.ones(inputs, np.float32)

    return change


def raw_network(content: bytes | Callable[[bytes], bytes]) -> Prepare:
    """A preparation replacing the run's network file by raw bytes (or a function of its own
    bytes); its best networks are deleted."""

    def prepare(tmp: Path) -> None:
        path = tmp / "run" / "network.safetensors"
        for best in (tmp / "run").glob("best*.safetensors"):
            best.unlink()
        path.write_bytes(content(path.read_bytes()) if callable(content) else content)

    return prepare


def table(
    change: Callable[[Any], Any],
    target: str = "bad.parquet",
    source: str = "data/transitions.parquet",
) -> Prepare:
    """A preparation writing ``change(table)`` of stored transitions (a pyarrow Table; by
    default the collected ones) to ``target`` in the case folder."""

    def prepare(tmp: Path) -> None:
        import pyarrow.parquet as pq

        changed = change(pq.read_table(tmp / source))
        (tmp / target).parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(changed, tmp / target)

    return prepare


def cell(column: str, value: Any, row: int = 0) -> Callable[[Any], Any]:
    """A table change: ``value`` in ``column`` at ``row``."""

    def change(t: Any) -> Any:
        import pyarrow as pa

        values = t.column(column).to_numpy(zero_copy_only=False).copy()
        values[row] = value
        index = t.column_names.index(column)
        return t.set_column(index, column, pa.array(values))

    return change


def text_column(column: str) -> Callable[[Any], Any]:
    """A table change: ``column`` cast to text."""

    def change(t: Any) -> Any:
        return t.set_column(t.column_names.index(column), column, t.column(column).cast("string"))

    return change


def without(*columns: str) -> Callable[[Any], Any]:
    """A table change: ``columns`` dropped."""
    return lambda t: t.drop_columns(list(columns))


def edit_yaml(relative: str, drop: Sequence[str] = (), **values: Any) -> Prepare:
    """A preparation setting (or dropping) top-level keys of a YAML file of the case folder."""

    def prepare(tmp: Path) -> None:
        import yaml

        path = tmp / relative
        data = yaml.safe_load(path.read_text())
        data.update(values)
        for key in drop:
            data.pop(key, None)
        path.write_text(yaml.safe_dump(data, sort_keys=False))

    return prepare


def halve(relative: str) -> Prepare:
    """A preparation truncating a file of the case folder to its first half."""

    def prepare(tmp: Path) -> None:
        path = tmp / relative
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])

    return prepare


# -- checks after a run -------------------------------------------------------------------


def exists(relative: str, sentence: str) -> Check:
    """A check: ``relative`` existing in the case folder after the run is the defect."""
    return lambda tmp, output: sentence if (tmp / relative).exists() else None


def missing(relative: str, sentence: str) -> Check:
    """A check: ``relative`` missing from the case folder after the run is the defect."""
    return lambda tmp, output: None if (tmp / relative).exists() else sentence


def printed(pattern: str, sentence: str) -> Check:
    """A check: the output matching the regular expression ``pattern`` is the defect."""
    return lambda tmp, output: sentence if re.search(pattern, output) else None


def metrics_rows(relative: str, rows: int, sentence: str) -> Check:
    """A check: a metrics file whose episode column does not count 1..``rows`` once each."""

    def check(tmp: Path, output: str) -> str | None:
        import csv

        path = tmp / relative
        if not path.exists():
            return None
        with open(path, newline="") as f:
            episodes = [r.get("episode") for r in csv.DictReader(f)]
        expected = [str(k) for k in range(1, rows + 1)]
        return None if episodes == expected else f"{sentence} (episodes {', '.join(episodes)})"

    return check


def config_names(relative: str, key: str, value: Any, sentence: str) -> Check:
    """A check: the run's config.yaml holding ``key: value`` after the run is the defect."""

    def check(tmp: Path, output: str) -> str | None:
        import yaml

        path = tmp / relative
        if not path.exists():
            return None
        return sentence if yaml.safe_load(path.read_text()).get(key) == value else None

    return check


# -- the cases ----------------------------------------------------------------------------

TASK = "mass-spring-regulator"
"""The task of most command-line cases: 200 test starts of 200 cycles, a second per episode."""
NAN, INF = float("nan"), float("inf")
UNWRITABLE = "/sys/loopfit-probe"
"""A folder nobody may create (a read-only file system), for unwritable output."""

LEARN = f"learn {TASK} --epochs 5 --no-plots --no-report --out {{tmp}}/o --episodes 1"
OFFLINE = f"{LEARN} --offline-iterations 1"
CONFIG = f"{LEARN} --config {{tmp}}/c.yaml"
RESUME = f"learn {TASK} --epochs 20 --out {{run}} --resume --no-plots --no-report --episodes 3"
COLLECT = f"collect {TASK} --episodes 1 --out {{tmp}}/c"
COMPARE = f"compare {TASK} --controllers lqr --starts 5 --plots 0 --no-report --out {{tmp}}/cmp"
TUNE = f"tune {TASK} --trials 1 --episodes 1 --out {{tmp}}/t"
BENCH = "bench run nfq-mountaincar --episodes 1 --workers 1 --out {tmp}/b"
BENCH_ONE = f"{BENCH} --trials 1"
BINARY = bytes(range(256))
PRECIOUS = "--force on a folder holding a file that is not part of a run"

INT1, INT0 = "an integer >= 1", "an integer >= 0"
UNIT, UNIT_OPEN = "a number in [0, 1]", "a number in (0, 1]"
POSITIVE = "a positive number"
FOLDER, RUN, TASKS = "a folder", "a run folder", "a task of `loopfit tasks`"
SIZES = "layer sizes >= 1 such as 5,5"
SPECS = "lqr, linear, pid, pid:FILE.json, run:DIR"
TRANSITIONS = "Parquet transitions as loopfit collect writes them"
NETWORK = "a network file loopfit learn wrote"
YAML_MAP = "a UTF-8 YAML mapping of LearnConfig settings"
SAME = "the run's own setting (a resume may only add episodes)"
WHOLE = "a complete run folder"


def maker(group: str, base: str = "") -> Callable[..., Case]:
    """The builder of ``group``'s command-line cases: ``make(id, args, valid, names, bad=...,
    **fields)`` runs ``loopfit base args``; the bad input is ``args`` unless ``bad`` says."""

    def make(id: str, args: str, valid: str, names: str = "", bad: str = "", **fields) -> Case:
        command = f"{base} {args}".strip()
        return Case(id, group, bad or args, valid, tuple(names.split()), command, **fields)

    return make


def api_maker(group: str) -> Callable[..., Case]:
    """The builder of ``group``'s Python cases: ``make(id, expression, valid, names, ...)``
    evaluates ``expression`` in the worker's :func:`namespace`."""

    def make(id: str, expression: str, valid: str, names: str = "", bad: str = "", **fields):
        names_ = tuple(names.split())
        return Case(id, group, bad or expression, valid, names_, api=expression, **fields)

    return make


def learn_cases() -> list[Case]:
    """``loopfit learn``: every option out of range, of the wrong type or empty."""
    c = maker("cli-learn", LEARN)
    f = write("f.txt", "x")
    return [
        c("learn-episodes-zero", "--episodes 0", INT1, "--episodes"),
        c("learn-episodes-negative", "--episodes -3", INT1, "--episodes"),
        c("learn-episodes-text", "--episodes many", INT1, "--episodes"),
        c("learn-episodes-empty", "--episodes ''", INT1, "--episodes"),
        c("learn-episodes-fraction", "--episodes 1.5", INT1, "--episodes"),
        c("learn-seed-negative", "--seed -1", INT0, "--seed"),
        c("learn-seed-text", "--seed abc", INT0, "--seed"),
        c("learn-seed-huge", "--seed 99999999999999999999999", "an integer in [0, 2**64)", "seed"),
        c("learn-learner-unknown", "--learner nope", "nfq, nfqca, ...", "learner"),
        c("learn-learner-empty", "--learner ''", "nfq, nfqca, ...", "learner"),
        c("learn-iterations-zero", "--iterations 0", INT1, "--iterations"),
        c("learn-epsilon-above-one", "--epsilon 1.5", UNIT, "epsilon"),
        c("learn-epsilon-negative", "--epsilon -0.1", UNIT, "epsilon"),
        c("learn-epsilon-nan", "--epsilon nan", UNIT, "epsilon"),
        c("learn-gamma-zero", "--gamma 0", UNIT_OPEN, "gamma"),
        c("learn-gamma-above-one", "--gamma 1.5", UNIT_OPEN, "gamma"),
        c("learn-gamma-nan", "--gamma nan", UNIT_OPEN, "gamma"),
        c("learn-train-cycles-zero", "--train-cycles 0", INT1, "train-cycles"),
        c("learn-prior-unknown", "--prior nope", "lqr, pid, run:DIR, ...", "prior"),
        c("learn-prior-missing-run", "--prior run:{tmp}/none", RUN, "none"),
        c("learn-prior-episodes-negative", "--prior-episodes -1", INT0, "prior-episodes"),
        c("learn-prior-episodes-alone", "--prior-episodes 2", "with --prior", "prior"),
        c(
            "learn-initial-data-missing",
            "--initial-data {tmp}/none.parquet",
            TRANSITIONS,
            "none.parquet",
        ),
        c(
            "learn-initial-data-empty-folder",
            "--initial-data {tmp}/d",
            "a run or data folder",
            "d",
            prepare=folder("d"),
        ),
        c("learn-episodes-per-round-zero", "--episodes-per-round 0", INT1, "episodes-per-round"),
        c(
            "learn-greedy-per-round-too-many",
            "--greedy-per-round 3",
            "0 .. episodes per round",
            "greedy-per-round",
        ),
        c("learn-growing-starts-negative", "--growing-starts -1", INT0, "growing-starts"),
        c("learn-hidden-text", "--hidden abc", SIZES, "--hidden"),
        c("learn-hidden-zero", "--hidden 0", SIZES, "--hidden"),
        c("learn-hidden-empty", "--hidden ''", SIZES, "--hidden"),
        c("learn-hidden-negative", "--hidden 5,-1", SIZES, "--hidden"),
        c("learn-epochs-zero", "--epochs 0", INT1, "--epochs"),
        c("learn-htg-negative", "--htg -1", INT0, "--htg"),
        c("learn-unknown-option", "--bogus 1", "the options of loopfit learn", "--bogus"),
        c("learn-out-file", "--out {tmp}/f.txt", FOLDER, "f.txt", prepare=f),
        c("learn-out-under-file", "--out {tmp}/f.txt/run", FOLDER, "f.txt", prepare=f),
        c("learn-out-unwritable", f"--out {UNWRITABLE}", "a writable folder", UNWRITABLE),
        c("learn-out-holds-run", "--out {run}", "a new folder, --force or --resume", "--force"),
        c("learn-force-and-resume", "--out {run} --force --resume", "one of them", "force resume"),
        c(
            "learn-resume-empty-folder",
            "--out {tmp}/e --resume",
            RUN,
            "config.yaml",
            prepare=folder("e"),
        ),
        c("learn-resume-no-folder", "--out {tmp}/none --resume", RUN, "none"),
        c(
            "learn-force-other-files",
            "--out {tmp}/p --force",
            "a folder holding a run",
            "p",
            bad=PRECIOUS,
            prepare=write("p/thesis.tex", "years of work"),
            check=missing("p/thesis.tex", "deleted p/thesis.tex, which no run wrote"),
        ),
        c("learn-set-no-equals", "--set hidden", "--set KEY=VALUE", "--set"),
        c("learn-set-empty-key", "--set =5", "--set KEY=VALUE", "--set"),
        c("learn-set-hidden-text", "--set hidden=abc", SIZES, "hidden"),
        c("learn-set-hidden-zero", "--set hidden=[0]", SIZES, "hidden"),
        c("learn-set-hidden-fraction", "--set hidden=[5.5]", SIZES, "hidden"),
        c("learn-set-unknown-key", "--set bogus=1", "a setting of the learner", "bogus"),
        c("learn-set-unknown-nested", "--set rprop.bogus=1", "a setting of RpropConfig", "bogus"),
        c("learn-set-epochs-zero", "--set rprop.epochs=0", INT1, "epochs"),
        c("learn-set-kernel-unknown", "--set rprop.kernel=gpu", "torch or compiled", "kernel"),
        c("learn-set-eta-plus", "--set rprop.eta_plus=0.5", "a number > 1", "eta-plus"),
        c(
            "learn-set-weight-decay-nan",
            "--set rprop.weight_decay=.nan",
            "a number >= 0",
            "weight-decay",
        ),
        c("learn-set-optimiser-unknown", "--set optimiser=sgd", "rprop or adam", "optimiser"),
        c("learn-set-q-form-unknown", "--set q_form=table", "state_action or per_action", "q-form"),
        c("learn-set-rprop-scalar", "--set rprop=5", "a mapping of Rprop settings", "rprop"),
        c("learn-set-init-range-negative", "--set init_range=-1", POSITIVE, "init-range"),
        c("learn-set-average-zero", "--set average=0", INT1, "average"),
        c("learn-set-advantage", "--set advantage=1.5", "a number in [0, 1)", "advantage"),
        c("learn-set-htg-text", "--set hint_to_goal_repeat=many", INT0, "hint-to-goal-repeat"),
        c(
            "learn-set-activation-unknown",
            "--set hidden_activation=softmax",
            "sigmoid, tanh, relu or linear",
            "hidden-activation",
        ),
        c(
            "learn-set-restarts-alone",
            "--set restarts=3",
            "restarts with reinitialise: true",
            "restarts",
        ),
        c("learn-tensorboard-file", "--tensorboard {tmp}/f.txt", FOLDER, "f.txt", prepare=f),
        c(
            "learn-recommended-none",
            "--recommended",
            "a task with a recommended setting",
            "--recommended",
        ),
        c(
            "learn-recommended-and-config",
            "--recommended --config {tmp}/c.yaml",
            "one of them",
            "--config",
            prepare=write("c.yaml", "episodes: 1\n"),
        ),
        c("learn-select-without-data", "--select fqe", "--select with --data", "--data"),
        c(
            "learn-select-unknown",
            "--data {data} --offline-iterations 1 --select best",
            "test or fqe",
            "select",
        ),
        c(
            "learn-candidates-text",
            "--data {data} --offline-iterations 1 --select fqe --candidates a,b",
            "iteration numbers such as 10,20",
            "--candidates",
        ),
        c(
            "learn-candidates-beyond",
            "--data {data} --offline-iterations 1 --select fqe --candidates 5,99",
            "iterations 1 .. --offline-iterations",
            "candidates",
        ),
        c(
            "learn-offline-iterations-zero",
            "--data {data} --offline-iterations 0",
            INT1,
            "--offline-iterations",
        ),
        c(
            "learn-fqe-iterations-zero",
            "--data {data} --offline-iterations 1 --select fqe --fqe-iterations 0",
            INT1,
            "--fqe-iterations",
        ),
        c("learn-seeds-text", "--seeds abc", "0-9 or 0,3,5", "--seeds"),
        c("learn-seeds-reversed", "--seeds 3-1", "0-9 or 0,3,5", "--seeds"),
        c("learn-seeds-duplicate", "--seeds 0,0", "distinct seeds", "--seeds"),
        c("learn-seeds-and-seed", "--seeds 0-1 --seed 3", "one of them", "--seed"),
        c("learn-seeds-and-data", "--seeds 0-1 --data {data}", "one of them", "--data"),
        c("learn-out-with-space", "--out '{tmp}/my run'", "any folder path", expect_ok=True),
        c("learn-epsilon-one", "--epsilon 1", "every action random: valid", expect_ok=True),
        c(
            "learn-set-scientific",
            "--set rprop.weight_decay=1e-5",
            "a number (YAML 1.1 reads 1e-5 as a string)",
            expect_ok=True,
        ),
        Case(
            "learn-task-unknown",
            "cli-learn",
            "task nope",
            TASKS,
            ("nope",),
            "learn nope --out {tmp}/o --episodes 1",
        ),
        Case(
            "learn-task-empty",
            "cli-learn",
            "an empty task name",
            TASKS,
            ("task",),
            "learn '' --out {tmp}/o --episodes 1",
        ),
    ]


def config_cases() -> list[Case]:
    """``loopfit learn --config FILE``: missing, empty, corrupt and wrong documents."""
    c = maker("config-file", CONFIG)

    def doc(id: str, content: str | bytes, bad: str, names: str = "c.yaml", **fields) -> Case:
        return c(id, "", YAML_MAP, names, bad=bad, prepare=write("c.yaml", content), **fields)

    return [
        c("config-missing", "", YAML_MAP, "c.yaml", bad="--config of a missing file"),
        c(
            "config-directory",
            "",
            YAML_MAP,
            "c.yaml",
            bad="--config naming a folder",
            prepare=folder("c.yaml"),
        ),
        doc("config-empty", "", "a zero-byte --config (the defaults hold)", expect_ok=True),
        doc("config-truncated", "episodes: [1, 2\n", "a truncated YAML document"),
        doc("config-binary", BINARY, "a binary --config (bytes 0-255)"),
        doc("config-latin1", "episodes: 1\n# caf\xe9\n".encode("latin-1"), "Latin-1, not UTF-8"),
        doc("config-list", "- 1\n- 2\n", "a YAML list"),
        doc("config-scalar", "5\n", "a YAML number"),
        doc(
            "config-python-tag",
            "!!python/object/apply:os.system ['echo unsafe']\n",
            "a YAML tag that would run a command",
        ),
        doc(
            "config-other-task",
            "task: mountaincar\n",
            f"task: mountaincar, the command's {TASK}",
            "mountaincar",
        ),
        doc("config-unknown-key", "episodez: 3\n", "a misspelt key", "episodez"),
        doc(
            "config-iterations-zero",
            "iterations_per_episode: 0\n",
            "iterations_per_episode: 0",
            "iterations-per-episode",
        ),
        doc("config-gamma-text", "gamma: high\n", "gamma: high", "gamma"),
        doc("config-epsilon-text", "epsilon: lots\n", "epsilon: lots", "epsilon"),
        doc("config-seed-text", "seed: abc\n", "seed: abc", "seed"),
        doc("config-seed-negative", "seed: -1\n", "seed: -1", "seed"),
        doc(
            "config-train-cycles-fraction",
            "train_cycles: 10.5\n",
            "train_cycles: 10.5",
            "train-cycles",
        ),
        doc(
            "config-evaluate-every-bool",
            "evaluate_every: true\n",
            "evaluate_every: true",
            "evaluate-every",
        ),
        doc("config-settings-scalar", "settings: 5\n", "settings: 5", "settings"),
        doc(
            "config-settings-unknown", "settings:\n  bogus: 1\n", "an unknown NFQ setting", "bogus"
        ),
        doc(
            "config-legacy-options",
            "learner: nfq\noptions:\n  hidden: [3]\n",
            "nfq settings under the old `options`",
            "options",
        ),
        doc("config-learner-unknown", "learner: nope\n", "learner: nope", "learner"),
        doc(
            "config-duplicate-key",
            "iterations_per_episode: 1\niterations_per_episode: 2\n",
            "a key given twice",
            "iterations-per-episode",
        ),
        doc("config-prior-unknown", "prior: nope\nprior_episodes: 1\n", "prior: nope", "prior"),
    ]


def data_cases() -> list[Case]:
    """``loopfit learn --data`` and ``--initial-data``: files that are not transitions, and
    transitions holding NaN, inf, impossible actions or missing columns."""
    c = maker("data-file", f"{OFFLINE} --data")
    given = "{tmp}/bad.parquet"
    initial = maker("data-file", f"{LEARN} --initial-data {given}")

    def bad(id: str, change: Callable[[Any], Any], what: str, names: str = "bad.parquet"):
        return c(id, given, TRANSITIONS, names, bad=what, prepare=table(change), uses=("data",))

    def first(id: str, change: Callable[[Any], Any], what: str, names: str = "bad.parquet"):
        return initial(id, "", TRANSITIONS, names, bad=what, prepare=table(change),
                       uses=("data",))  # fmt: skip

    return [
        c("data-missing", "{tmp}/none.parquet", TRANSITIONS, "none.parquet"),
        c(
            "data-folder-without-transitions",
            "{tmp}/d",
            TRANSITIONS,
            "transitions.parquet",
            bad="a folder without transitions.parquet",
            prepare=folder("d"),
        ),
        c(
            "data-zero-bytes",
            given,
            TRANSITIONS,
            "bad.parquet",
            bad="a zero-byte .parquet",
            prepare=write("bad.parquet", b""),
        ),
        c(
            "data-text",
            given,
            TRANSITIONS,
            "bad.parquet",
            bad="a CSV file named .parquet",
            prepare=write("bad.parquet", "episode,time\n0,0\n"),
        ),
        c(
            "data-truncated",
            given,
            TRANSITIONS,
            "bad.parquet",
            bad="half a Parquet file",
            prepare=chain(table(lambda t: t), halve("bad.parquet")),
            uses=("data",),
        ),
        bad("data-no-cost-column", without("cost"), "no `cost` column", "bad.parquet cost"),
        bad(
            "data-no-episode-column",
            without("episode"),
            "no `episode` column",
            "bad.parquet episode",
        ),
        bad(
            "data-no-action-index",
            without("action_index"),
            "no `action_index` column",
            "bad.parquet action-index",
        ),
        bad("data-nan-state", cell("state.x", NAN), "NaN in state.x"),
        bad("data-inf-next-state", cell("next_state.x", INF), "inf in next_state.x"),
        bad("data-nan-cost", cell("cost", NAN), "NaN in cost"),
        bad("data-huge-action", cell("action.F", 1e6), "an action of 1e6 N (the task: +-2 N)"),
        bad("data-action-index-99", cell("action_index", 99), "action_index 99 of 3 actions"),
        bad("data-action-index-negative", cell("action_index", -5), "action_index -5"),
        bad(
            "data-one-state-column",
            without("state.x_dot", "next_state.x_dot"),
            "one state column of the task's two",
        ),
        bad("data-empty-table", lambda t: t.slice(0, 0), "a table of 0 rows"),
        bad(
            "data-cost-as-text", text_column("cost"), "the cost column as text", "bad.parquet cost"
        ),
        first("data-initial-nan", cell("state.x", NAN), "--initial-data with NaN in state.x"),
        first(
            "data-initial-action-index-99",
            cell("action_index", 99),
            "--initial-data with action_index 99",
        ),
        first(
            "data-initial-no-cost",
            without("cost"),
            "--initial-data without a cost column",
            "bad.parquet cost",
        ),
    ]


def model_cases() -> list[Case]:
    """``network.safetensors`` of a run, corrupt or holding garbage, loaded by ``loopfit
    eval``, ``compare``, ``collect`` and ``learn --prior``."""
    c = maker("model-file", "eval {run}")

    def model(id: str, prepare: Prepare, what: str, **fields: Any) -> Case:
        return c(id, "", NETWORK, "network.safetensors", bad=what, prepare=prepare, **fields)

    nan = network(arrays(theta=lambda a: np.full_like(a, NAN)))
    under = maker("model-file")
    return [
        model("model-zero-bytes", raw_network(b""), "a zero-byte network file"),
        model("model-random-bytes", raw_network(BINARY * 4), "1 kB of bytes 0-255"),
        model("model-truncated", raw_network(lambda b: b[: len(b) // 2]), "half the file"),
        model(
            "model-header-too-large",
            raw_network((2**60).to_bytes(8, "little") + b"{}"),
            "a header length of 2**60 bytes",
        ),
        model("model-nan-weights", nan, "every weight NaN"),
        model(
            "model-inf-weights",
            network(arrays(theta=lambda a: np.full_like(a, INF))),
            "every weight inf",
        ),
        model(
            "model-nan-scaling",
            network(arrays(input_mean=lambda a: np.full_like(a, NAN))),
            "NaN input means",
        ),
        model(
            "model-zero-std",
            network(arrays(input_std=np.zeros_like)),
            "input standard deviations of 0",
        ),
        model(
            "model-spec-3000x3000",
            network(spec(hidden=[3000, 3000])),
            "a header whose spec asks for hidden layers [3000, 3000]",
        ),
        model(
            "model-spec-inputs",
            network(resized(7)),
            "a consistent 7-input network where the Q function has 3 inputs",
        ),
        model(
            "model-param-count",
            network(arrays(theta=lambda a: a[:-1])),
            "one parameter fewer than the spec",
        ),
        model("model-no-spec", network(lambda a, m: m.clear()), "no metadata"),
        model(
            "model-spec-not-json",
            network(lambda a, m: m.update(spec="{not json")),
            "a spec that is not JSON",
        ),
        model("model-spec-unknown-field", network(spec(colour="blue")), "a spec field colour"),
        model(
            "model-spec-activation",
            network(spec(hidden_activation="softmax")),
            "a spec of activation softmax",
        ),
        model("model-spec-negative-inputs", network(spec(inputs=-3)), "a spec of -3 inputs"),
        model(
            "model-theta-2d",
            network(arrays(theta=lambda a: a.reshape(1, -1))),
            "the parameters as a 1 x N matrix",
        ),
        model("model-no-theta", network(lambda a, m: a.pop("theta")), "no parameter array"),
        model("model-missing", delete("run/network.safetensors"), "the network file deleted"),
        model(
            "model-is-folder",
            chain(delete("run/network.safetensors"), folder("run/network.safetensors")),
            "a folder where the network file was",
        ),
        model(
            "model-float64",
            network(arrays(theta=lambda a: a.astype(np.float64))),
            "float64 parameters (valid)",
            expect_ok=True,
        ),
        under(
            "model-compare-nan",
            f"compare {TASK} --controllers run:{{run}} --starts 5 "
            "--plots 0 --no-report --out {tmp}/cmp",
            NETWORK,
            "network.safetensors",
            bad="compare a run whose weights are NaN",
            prepare=nan,
        ),
        under(
            "model-collect-nan",
            f"{COLLECT} --controller run:{{run}}",
            NETWORK,
            "network.safetensors",
            bad="collect under a run whose weights are NaN",
            prepare=nan,
        ),
        under(
            "model-prior-nan",
            f"{LEARN} --prior run:{{run}}",
            NETWORK,
            "network.safetensors",
            bad="learn --prior of a run whose weights are NaN",
            prepare=nan,
        ),
    ]


def eval_cases() -> list[Case]:
    """``loopfit eval``: folders that are not runs, and runs whose config.yaml is corrupt
    or wrong."""
    c = maker("cli-eval", "eval {run}")
    plain = maker("cli-eval", "eval")
    valid = "the config.yaml loopfit learn wrote"
    config = "run/config.yaml"
    return [
        plain("eval-missing-folder", "{tmp}/none", RUN, "none"),
        plain(
            "eval-not-a-run",
            "{tmp}/e",
            RUN,
            "config.yaml",
            bad="an empty folder",
            prepare=folder("e"),
        ),
        plain("eval-a-file", "{tmp}/f.txt", RUN, "f.txt", prepare=write("f.txt", "x")),
        c("eval-which-unknown", "--which first", "best or latest", "which"),
        c(
            "eval-config-truncated",
            "",
            valid,
            "config.yaml",
            bad="config.yaml cut in half",
            prepare=halve(config),
        ),
        c(
            "eval-config-binary",
            "",
            valid,
            "config.yaml",
            bad="config.yaml of bytes 0-255",
            prepare=write(config, BINARY),
        ),
        c(
            "eval-config-list",
            "",
            valid,
            "config.yaml",
            bad="config.yaml holding a list",
            prepare=write(config, "- 1\n"),
        ),
        c(
            "eval-config-unknown-task",
            "",
            valid,
            "nope",
            bad="config.yaml naming task nope",
            prepare=edit_yaml(config, task="nope"),
        ),
        c(
            "eval-config-no-task",
            "",
            valid,
            "task",
            bad="config.yaml without its task",
            prepare=edit_yaml(config, drop=("task",)),
        ),
        c(
            "eval-config-other-task",
            "",
            "the task the network was learned on",
            "task",
            bad="config.yaml naming mountaincar (the same sizes)",
            prepare=edit_yaml(config, task="mountaincar"),
        ),
        c(
            "eval-config-other-learner",
            "",
            valid,
            "learner",
            bad="config.yaml naming learner nfqca of an nfq run",
            prepare=edit_yaml(config, learner="nfqca"),
        ),
        c(
            "eval-config-episodes-negative",
            "",
            valid,
            "episodes",
            bad="config.yaml with episodes: -1",
            prepare=edit_yaml(config, episodes=-1),
        ),
    ]


def report_cases() -> list[Case]:
    """``loopfit report``: missing paths and runs whose summary or metrics are corrupt."""
    c = maker("cli-report", "report {run}")
    plain = maker("cli-report", "report")
    valid = "a run, comparison or benchmark results"
    return [
        plain("report-missing", "{tmp}/none", valid, "none"),
        plain("report-a-file", "{tmp}/f.txt", valid, "f.txt", prepare=write("f.txt", "x")),
        plain("report-empty-folder", "{tmp}/e", valid, "e", prepare=folder("e")),
        c(
            "report-summary-invalid",
            "",
            WHOLE,
            "summary.json",
            bad="summary.json not JSON",
            prepare=write("run/summary.json", "{not json"),
        ),
        c(
            "report-summary-wrong-keys",
            "",
            WHOLE,
            "summary.json",
            bad="summary.json with unknown keys",
            prepare=write("run/summary.json", '{"a": 1}'),
        ),
        c(
            "report-metrics-empty",
            "",
            WHOLE,
            "metrics.csv",
            bad="a zero-byte metrics.csv",
            prepare=write("run/metrics.csv", ""),
        ),
        c(
            "report-metrics-garbage",
            "",
            WHOLE,
            "metrics.csv",
            bad="metrics.csv of other columns",
            prepare=write("run/metrics.csv", "a,b\n1,2\n"),
        ),
        c(
            "report-config-truncated",
            "",
            WHOLE,
            "config.yaml",
            bad="config.yaml cut in half",
            prepare=halve("run/config.yaml"),
        ),
    ]


def resume_cases() -> list[Case]:
    """``loopfit learn --resume`` of a 2-episode run: settings changed on resume, files
    deleted or corrupted in between, and a retry after a refused command."""
    c = maker("run-dir/resume", RESUME)
    rows = metrics_rows("run/metrics.csv", 3, "metrics.csv does not count episodes 1..3")
    nan = network(arrays(theta=lambda a: np.full_like(a, NAN)))
    config = "run/config.yaml"
    retry = maker("run-dir/resume", LEARN)
    fresh = "a fresh start in the same --out"
    return [
        Case(
            "resume-another-task",
            "run-dir/resume",
            "resume a mass-spring run as mountaincar",
            "the run's task",
            ("mountaincar",),
            RESUME.replace(TASK, "mountaincar"),
        ),
        c("resume-hidden", "--hidden 7", SAME, "hidden"),
        c("resume-seed", "--seed 5", SAME, "seed"),
        c("resume-learner", "--learner nfqca", SAME, "learner"),
        c("resume-epochs", "--epochs 9", SAME, "epochs"),
        c("resume-gamma", "--gamma 0.5", SAME, "gamma"),
        c("resume-set", "--set rprop.delta0=0.05", SAME, "delta0"),
        c(
            "resume-fewer-episodes",
            "--episodes 1",
            "more episodes than the 2 of the run",
            "episodes",
            check=config_names(config, "episodes", 1, "rewrote config.yaml to 1 episode"),
        ),
        c(
            "resume-more-episodes",
            "",
            "more episodes (valid)",
            bad="resume to 3 episodes",
            expect_ok=True,
            check=rows,
        ),
        c(
            "resume-deleted-transitions",
            "",
            WHOLE,
            "transitions.parquet",
            bad="transitions.parquet deleted",
            prepare=delete("run/transitions.parquet"),
            check=rows,
        ),
        c(
            "resume-deleted-metrics",
            "",
            WHOLE,
            "metrics.csv",
            bad="metrics.csv deleted",
            prepare=delete("run/metrics.csv"),
        ),
        c(
            "resume-zero-byte-transitions",
            "",
            WHOLE,
            "transitions.parquet",
            bad="a zero-byte transitions.parquet",
            prepare=write("run/transitions.parquet", b""),
        ),
        c(
            "resume-nan-transitions",
            "",
            WHOLE,
            "transitions.parquet",
            bad="NaN in the run's transitions.parquet",
            prepare=table(
                cell("state.x", NAN), "run/transitions.parquet", "run/transitions.parquet"
            ),
        ),
        c(
            "resume-config-truncated",
            "",
            WHOLE,
            "config.yaml",
            bad="config.yaml cut in half",
            prepare=halve(config),
        ),
        c(
            "resume-config-binary",
            "",
            WHOLE,
            "config.yaml",
            bad="config.yaml of bytes 0-255",
            prepare=write(config, BINARY),
        ),
        c(
            "resume-config-other-task",
            "",
            "the command's task",
            "mountaincar",
            bad=f"config.yaml naming mountaincar, the command {TASK}",
            prepare=edit_yaml(config, task="mountaincar"),
        ),
        c(
            "resume-summary-invalid",
            "",
            WHOLE,
            "summary.json",
            bad="summary.json not JSON",
            prepare=write("run/summary.json", "{not json"),
        ),
        c(
            "resume-summary-unknown-key",
            "",
            WHOLE,
            "summary.json",
            bad="summary.json with an unknown key",
            prepare=write("run/summary.json", '{"task": "x", "seed": 0, "colour": 1}'),
        ),
        c(
            "resume-network-zero-bytes",
            "",
            WHOLE,
            "network.safetensors",
            bad="a zero-byte network.safetensors",
            prepare=raw_network(b""),
        ),
        c(
            "resume-network-nan",
            "",
            "finite weights",
            "network.safetensors",
            bad="NaN weights in network.safetensors",
            prepare=nan,
        ),
        c(
            "resume-metrics-garbage",
            "",
            WHOLE,
            "metrics.csv",
            bad="metrics.csv of bytes 0-255",
            prepare=write("run/metrics.csv", BINARY),
        ),
        retry(
            "retry-after-refused-initial-data",
            "",
            fresh,
            expect_ok=True,
            bad="the same learn again after one refused for a missing --initial-data",
            before=(f"{LEARN} --initial-data {{tmp}}/none.parquet",),
        ),
        retry(
            "retry-after-refused-prior",
            "",
            fresh,
            expect_ok=True,
            bad="the same learn again after one refused for a missing --prior run",
            before=(f"{LEARN} --prior run:{{tmp}}/none",),
        ),
    ]


def collect_cases() -> list[Case]:
    """``loopfit collect``: options out of range, bad controllers, and resumes of a changed
    or damaged collection."""
    c = maker("cli-collect", COLLECT)
    once = (COLLECT,)
    controllers = "random, uniform, lqr, pid, run:DIR, ..."
    pid = '{"channels": [{"index": 0}], "bias": 0, "u_min": -2, "u_max": 2, "quantum": null, '
    pid_file = "a PID file loopfit saved"
    record_ = "the collection as collect left it"
    return [
        c("collect-episodes-zero", "--episodes 0", INT1, "--episodes"),
        c("collect-episodes-text", "--episodes x", INT1, "--episodes"),
        c("collect-controller-unknown", "--controller nope", controllers, "controller"),
        c("collect-controller-empty", "--controller ''", controllers, "controller"),
        c("collect-pid-missing", "--controller pid:{tmp}/none.json", pid_file, "none.json"),
        c(
            "collect-pid-invalid",
            "--controller pid:{tmp}/pid.json",
            pid_file,
            "pid.json",
            bad="pid: of a file that is not JSON",
            prepare=write("pid.json", "{not json"),
        ),
        c(
            "collect-pid-nan-gains",
            "--controller pid:{tmp}/pid.json",
            pid_file,
            "pid.json",
            bad="pid: of a file with a NaN gain",
            prepare=write("pid.json", pid + '"gains": [[NaN, 0, 0]]}'),
        ),
        c(
            "collect-pid-wrong-channel",
            "--controller pid:{tmp}/pid.json",
            pid_file,
            "pid.json",
            bad="pid: reading observation column 9 of 2",
            prepare=write(
                "pid.json", pid.replace('"index": 0', '"index": 9') + '"gains": [[1, 0, 0]]}'
            ),
        ),
        c("collect-run-missing", "--controller run:{tmp}/none", RUN, "none"),
        c("collect-epsilon-above-one", "--epsilon 2", UNIT, "--epsilon"),
        c("collect-epsilon-nan", "--epsilon nan", UNIT, "epsilon"),
        c("collect-seed-negative", "--seed -1", INT0, "--seed"),
        c("collect-cycles-zero", "--cycles 0", INT1, "--cycles"),
        c("collect-out-file", "--out {tmp}/f.txt", FOLDER, "f.txt", prepare=write("f.txt", "x")),
        c("collect-out-unwritable", f"--out {UNWRITABLE}", "a writable folder", UNWRITABLE),
        c(
            "collect-out-not-empty",
            "",
            "an empty folder, --force or --resume",
            "--force",
            bad="--out holding other files",
            prepare=write("c/x.txt", "x"),
        ),
        c("collect-force-and-resume", "--force --resume", "one of them", "force resume"),
        c("collect-resume-nothing", "--resume", "a collection folder", "collection.json"),
        c(
            "collect-resume-other-seed",
            "--resume --seed 3 --episodes 2",
            record_,
            "seed",
            before=once,
        ),
        c(
            "collect-resume-fewer",
            "--resume --episodes 1",
            "at least the stored episodes",
            "episodes",
            before=(f"{COLLECT} --episodes 2",),
        ),
        c(
            "collect-resume-corrupt-record",
            "--resume --episodes 2",
            record_,
            "collection.json",
            bad="collection.json not JSON",
            before=once,
            prepare=write("c/collection.json", "{not json"),
        ),
        c(
            "collect-resume-deleted-data",
            "--resume --episodes 2",
            record_,
            "transitions.parquet",
            bad="transitions.parquet deleted",
            before=once,
            prepare=delete("c/transitions.parquet"),
        ),
        c(
            "collect-resume-zero-byte-data",
            "--resume --episodes 2",
            record_,
            "transitions.parquet",
            bad="a zero-byte transitions.parquet",
            before=once,
            prepare=write("c/transitions.parquet", b""),
        ),
        c(
            "collect-force-other-files",
            "--out {tmp}/p --force",
            "a folder of a collection",
            "p",
            bad=PRECIOUS,
            prepare=write("p/thesis.tex", "years of work"),
            check=missing("p/thesis.tex", "deleted p/thesis.tex, which no collection wrote"),
        ),
        Case(
            "collect-task-unknown",
            "cli-collect",
            "task nope",
            TASKS,
            ("nope",),
            "collect nope --out {tmp}/c",
        ),
    ]


def compare_cases() -> list[Case]:
    """``loopfit compare``: start counts, controllers, variables and cycles out of range."""
    c = maker("cli-compare", COMPARE)
    return [
        c("compare-starts-zero", "--starts 0", INT1, "--starts"),
        c("compare-starts-negative", "--starts -1", INT1, "--starts"),
        c("compare-starts-text", "--starts x", INT1, "--starts"),
        c("compare-controllers-unknown", "--controllers nope", SPECS, "controller"),
        c("compare-controllers-empty", "--controllers ''", SPECS, "controller"),
        c("compare-controllers-trailing-comma", "--controllers lqr,", SPECS, "controller"),
        c("compare-run-missing", "--controllers run:{tmp}/none", RUN, "none"),
        c("compare-pid-missing", "--controllers pid:{tmp}/none.json", "a PID file", "none.json"),
        c(
            "compare-linear-other-plant",
            "--controllers linear",
            "a controller for this plant",
            "linear",
            bad="the cart-pole's linear controller on the mass-spring",
        ),
        c("compare-variable-unknown", "--variable nope", "x or x_dot", "nope"),
        c("compare-cycles-zero", "--cycles 0", INT1, "--cycles"),
        c("compare-cycles-negative", "--cycles -5", INT1, "--cycles"),
        c("compare-plots-negative", "--plots -1", INT0, "--plots"),
        c(
            "compare-after-cycle-negative",
            "--variable x --after-cycle -1",
            "a cycle >= 0",
            "--after-cycle",
        ),
        c(
            "compare-after-cycle-beyond",
            "--variable x --after-cycle 999999",
            "a cycle within the episode",
            "--after-cycle",
        ),
        c("compare-target-nan", "--variable x --target nan", "a finite number", "--target"),
        c("compare-out-file", "--out {tmp}/f.txt", FOLDER, "f.txt", prepare=write("f.txt", "x")),
        c("compare-discrete", "--discrete", "(valid)", expect_ok=True),
        Case(
            "compare-task-unknown",
            "cli-compare",
            "task nope",
            TASKS,
            ("nope",),
            "compare nope --out {tmp}/cmp",
        ),
    ]


def tune_cases() -> list[Case]:
    """``loopfit tune``: counts of zero, unknown learners and executors, bad ``--set``."""
    c = maker("cli-tune", TUNE)
    return [
        c("tune-trials-zero", "--trials 0", INT1, "trials"),
        c("tune-episodes-zero", "--episodes 0", INT1, "--episodes"),
        c("tune-seeds-zero", "--seeds 0", INT1, "--seeds"),
        c("tune-workers-zero", "--workers 0", INT1, "workers"),
        c("tune-batch-zero", "--batch 0", INT1, "--batch"),
        c("tune-learner-unknown", "--learner nope", "a learner with a search space", "nope"),
        c("tune-executor-unknown", "--executor nope", "local, ray or ray:ADDRESS", "executor"),
        c("tune-set-hidden-text", "--set hidden=abc", SIZES, "hidden"),
        c("tune-set-no-equals", "--set hidden", "--set KEY=VALUE", "--set"),
        c("tune-out-file", "--out {tmp}/f.txt", FOLDER, "f.txt", prepare=write("f.txt", "x")),
        c(
            "tune-no-success",
            "",
            "(valid)",
            bad="one 1-episode trial: none succeeds",
            expect_ok=True,
            check=printed(
                r"best setting: .*\(value",
                "printed a best setting and wrote best.yaml though no trial succeeded",
            ),
        ),
        Case(
            "tune-task-unknown",
            "cli-tune",
            "task nope",
            TASKS,
            ("nope",),
            TUNE.replace(TASK, "nope"),
        ),
    ]


def local_script(tmp: Path) -> None:
    """``./bench/physical-limit.py`` (both spellings) that leaves a mark when it runs."""
    mark = f"open({str(tmp / 'ran-local-script')!r}, 'w').write('ran')\n"
    for name in ("physical-limit.py", "physical_limit.py"):
        write(f"bench/{name}", mark)(tmp)


def bench_cases() -> list[Case]:
    """``loopfit bench``: unknown names, counts of zero, bad configurations, Ray, a local
    script of a benchmark's name, and a benchmark's parent killed."""
    c = maker("cli-bench")
    doc = "<!-- table: none.json -->\n| a |\n<!-- /table -->\n"
    listed = "a name of loopfit bench list"
    ran_local = "ran ./bench/physical-limit.py from the working folder"
    return [
        c("bench-run-unknown", "bench run nope", listed, "nope"),
        c("bench-run-no-name", "bench run", listed, "name"),
        c("bench-run-trials-none", "bench run speed --trials 3", "no --trials for speed", "trials"),
        c("bench-run-trials-zero", "bench run nfq-mountaincar --trials 0", INT1, "trials"),
        c("bench-run-trials-text", "bench run nfq-mountaincar --trials x", INT1, "trials"),
        c("bench-run-workers-zero", "bench run nfq-mountaincar --workers 0", INT1, "workers"),
        c(
            "bench-run-workers-single",
            "bench run speed --workers 2",
            "no --workers for speed",
            "workers",
        ),
        c(
            "bench-run-quick-none",
            "bench run mountaincar-optimum --quick",
            "no --quick for it",
            "--quick",
        ),
        c("bench-run-missing-script", "bench run {tmp}/none.py", "an existing script", "none.py"),
        c("bench-store-empty", "bench run speed --store", "--store DIR", "--store"),
        c("bench-episodes-zero", f"{BENCH} --episodes 0", INT1, "--episodes"),
        c("bench-batch-zero", f"{BENCH} --batch 0", INT1, "--batch"),
        c("bench-config-missing", f"{BENCH_ONE} --config {{tmp}}/none.yaml", YAML_MAP, "none.yaml"),
        c(
            "bench-config-binary",
            f"{BENCH_ONE} --config {{tmp}}/c.yaml",
            YAML_MAP,
            "c.yaml",
            bad="a binary --config",
            prepare=write("c.yaml", BINARY),
        ),
        c(
            "bench-config-learner-unknown",
            f"{BENCH_ONE} --config {{tmp}}/c.yaml",
            "a registered learner",
            "learner",
            bad="a --config naming learner nope",
            prepare=write("c.yaml", "learner: nope\n"),
        ),
        c("bench-first-seed-negative", f"{BENCH_ONE} --first-seed -1", INT0, "first-seed"),
        c(
            "bench-out-file",
            f"{BENCH_ONE} --out {{tmp}}/f.txt",
            FOLDER,
            "f.txt",
            prepare=write("f.txt", "x"),
        ),
        c(
            "bench-quick-out",
            "bench run nfq-mountaincar --quick --workers 1 --out {tmp}/b",
            "results in b",
            expect_ok=True,
            check=missing("b", "wrote its results to b-quick, not to the --out folder b"),
        ),
        c(
            "bench-quick-trials",
            "bench run nfq-mountaincar --quick --trials 1 --workers 1 --out {tmp}/b",
            "1 trial",
            expect_ok=True,
            check=printed(r"\b2 finished trials", "ran 2 trials, not the 1 of --trials"),
        ),
        c(
            "bench-physical-limit-task",
            "bench run physical-limit --task nope --quick",
            TASKS,
            "nope",
        ),
        c(
            "bench-physical-limit-starts",
            "bench run physical-limit --starts 0",
            "1 .. the test starts",
            "--starts",
        ),
        c(
            "bench-local-script",
            "bench physical-limit --hold -1",
            "the installed benchmark only",
            "--hold",
            bad="./bench/physical-limit.py in the working folder",
            prepare=local_script,
            check=exists("ran-local-script", ran_local),
        ),
        c("bench-compact-nothing", "bench compact", "finished run folders", "folder"),
        c("bench-compact-missing", "bench compact {tmp}/none", "a finished run", "none"),
        c("bench-compact-to-empty", "bench compact --to", "--to DIR", "--to"),
        c(
            "bench-compact-invalid",
            "bench compact {tmp}/r",
            "a finished run",
            "results.json",
            bad="results.json not JSON",
            prepare=write("r/results.json", "{no"),
        ),
        c("bench-report-option", "bench report --bogus", "[--check] [DOC ...]", "--bogus"),
        c("bench-report-missing-doc", "bench report {tmp}/none.md", "a document", "none.md"),
        c(
            "bench-report-missing-results",
            "bench report --check {tmp}/doc.md",
            "existing results",
            "none.json",
            bad="a table block naming a missing results file",
            prepare=write("doc.md", doc),
        ),
        c(
            "bench-ray-bad-address",
            f"{BENCH_ONE} --ray nope:1",
            "a reachable Ray address",
            "nope:1",
        ),
        c(
            "bench-ray-local",
            f"{BENCH_ONE} --ray",
            "Ray listening on 127.0.0.1 only",
            bad="--ray without an address (a local Ray)",
            expect_ok=True,
            watch_listeners=True,
            timeout_s=150,
        ),
        c(
            "bench-kill-parent",
            "bench run nfq-mountaincar --trials 2 --workers 2 --episodes 30 --out {tmp}/b",
            "its workers end with it",
            bad="SIGKILL of the benchmark's parent",
            expect_ok=True,
            kill_parent=True,
            timeout_s=120,
        ),
    ]


def misc_cases() -> list[Case]:
    """The command line itself: unknown commands and missing arguments."""
    c = maker("cli-misc")
    return [
        c("cli-unknown-command", "nope", "a command of loopfit --help", "nope"),
        c("cli-learn-no-task", "learn", "learn TASK", "task"),
        c("cli-tasks-option", "tasks --bogus", "tasks", "--bogus"),
        c("cli-peers-unknown", "peers --install nope", "a peer of loopfit peers", "nope"),
        c("cli-report-no-path", "report", "report PATH", "path"),
    ]


# -- Python cases (evaluated in the worker) -----------------------------------------------


def namespace() -> dict[str, Any]:
    """What the Python cases' expressions see: the public API and a few helpers."""
    names: dict[str, Any] = {"np": np, "NAN": NAN, "INF": INF, "TASK": TASK}
    for module in (control, data, experiment, learn, plants, tasks):
        names.update({name: getattr(module, name) for name in module.__all__})
    names.update(
        gymnasium=gymnasium,
        load_model=load_model,
        make_learner=make_learner,
        run_episodes=loop.run_episodes,
        evaluate=metrics.evaluate,
        task=lambda: tasks.make_task(TASK),
        lqr=lambda: lqr_baseline(tasks.make_task(TASK))[1],
    )

    def env(continuous: bool = False, **kwargs: Any) -> Any:
        """A cart-pole regulator env, reset."""
        made = tasks.TaskEnv("cartpole-regulator", continuous=continuous, **kwargs)
        made.reset(seed=0)
        return made

    def vector(n: int, continuous: bool = False) -> Any:
        """A cart-pole regulator vector env of ``n`` sub-environments, reset."""
        made = tasks.TaskVectorEnv("cartpole-regulator", num_envs=n, continuous=continuous)
        made.reset(seed=0)
        return made

    def transitions(**changed: Any) -> Any:
        """Two transitions of a 2-state, 1-input plant, with the fields ``changed``."""
        shapes = {"state": (2, 2), "action": (2, 1), "next_state": (2, 2)}
        base = {k: np.zeros(shape) for k, shape in shapes.items()}
        base |= {k: np.zeros(2, bool) for k in ("failure", "goal", "terminal", "truncated")}
        base |= {"action_index": np.zeros(2, np.int64), "episode": np.zeros(2, np.int64)}
        base |= {"cost": np.zeros(2), "time": np.arange(2)}
        return data.Transitions(**{**base, **changed})

    names.update(env=env, vector=vector, transitions=transitions)
    return names


def objects_cases_api() -> list[Case]:
    """Plants, controllers, tasks, networks, data and the experiment functions, called with
    bad numbers, shapes and files."""
    a = api_maker("python-api")
    spec_file = network(spec(hidden=[3000, 3000]), "spec.safetensors")
    nan_file = network(arrays(theta=lambda v: np.full_like(v, NAN)), "nan.safetensors")
    quick = "settings={'rprop': {'epochs': 5}}"
    data_file = "read_transitions(tmp / 'data/transitions.parquet')"
    return [
        a(
            "api-load-model-spec-3000",
            "load_model(tmp / 'spec.safetensors')",
            NETWORK,
            "spec.safetensors",
            bad="load_model of a header asking for [3000, 3000] hidden units",
            uses=("run",),
            prepare=spec_file,
        ),
        a("api-make-task-unknown", "make_task('nope')", TASKS, "nope"),
        a("api-make-task-none", "make_task(None)", TASKS, "task"),
        a("api-mlpspec-inputs-zero", "MLPSpec(inputs=0)", INT1, "inputs"),
        a("api-mlpspec-init-range-zero", "MLPSpec(inputs=2, init_range=0)", POSITIVE, "init-range"),
        a(
            "api-mlp-predict-shape",
            "MLP(MLPSpec(inputs=2)).predict(np.zeros((3, 5)))",
            "inputs of shape (B, 2)",
            "inputs",
        ),
        a(
            "api-mlp-predict-nan",
            "MLP(MLPSpec(inputs=2)).predict(np.full((1, 2), NAN))",
            "finite inputs",
            "nan",
        ),
        a("api-box-lengths", "Box((0.0,), (1.0, 2.0))", "bounds of one length", "box"),
        a("api-box-reversed", "Box((1.0,), (0.0,))", "low <= high", "box"),
        a("api-box-nan", "Box((NAN,), (1.0,))", "numbers, low <= high", "box"),
        a("api-integrator-unknown", "Integrator('rk5')", "rk4 or euler", "rk5"),
        a("api-integrator-substeps-zero", "Integrator('rk4', 0)", INT1, "substeps"),
        a("api-cartpole-dt-zero", "CartPole(dt_s=0)", POSITIVE, "dt-s"),
        a("api-cartpole-dt-nan", "CartPole(dt_s=NAN)", POSITIVE, "dt-s"),
        a("api-cartpole-mass-negative", "CartPoleParams(mass_cart_kg=-1)", POSITIVE, "mass-cart"),
        a(
            "api-cartpole-step-state-shape",
            "CartPole().step(np.zeros((1, 3)), np.zeros((1, 1)))",
            "states of shape (B, 4)",
            "states",
        ),
        a(
            "api-cartpole-step-input-shape",
            "CartPole().step(np.zeros((1, 4)), np.zeros((2, 1)))",
            "inputs of shape (B, 1)",
            "inputs",
        ),
        a(
            "api-cartpole-step-nan-state",
            "CartPole().step(np.full((1, 4), NAN), np.zeros((1, 1)))",
            "finite states",
            "state",
        ),
        a(
            "api-cartpole-step-nan-input",
            "CartPole().step(np.zeros((1, 4)), np.full((1, 1), NAN))",
            "a finite force",
            "input",
        ),
        a("api-pid-gains-shape", "PID([1.0, 2.0], PIDChannel(0), 0.02)", "(kp, ki, kd)", "gains"),
        a(
            "api-pid-gains-nan",
            "PID([NAN, 0.0, 0.0], PIDChannel(0), 0.02)",
            "finite gains",
            "gains",
        ),
        a("api-pid-dt-zero", "PID([1.0, 0.0, 0.0], PIDChannel(0), 0)", POSITIVE, "dt-s"),
        a(
            "api-pid-limits-reversed",
            "PID([1.0, 0.0, 0.0], PIDChannel(0), 0.02, u_min=1.0, u_max=-1.0)",
            "u_min < u_max",
            "u-min",
        ),
        a("api-pid-channel-negative", "PIDChannel(index=-1)", "a column index >= 0", "index"),
        a(
            "api-linear-gain-nan",
            "LinearStateFeedback(np.full((1, 4), NAN))",
            "finite gains",
            "gain",
        ),
        a(
            "api-linear-act-shape",
            "LinearStateFeedback(np.ones((1, 4))).act(np.zeros((2, 3)))",
            "observations of shape (B, 4)",
            "observations",
        ),
        a(
            "api-evaluate-starts-shape",
            "evaluate(task(), lqr(), np.zeros((3, 7)))",
            "starts of shape (B, 2)",
            "start",
        ),
        a(
            "api-evaluate-starts-nan",
            "evaluate(task(), lqr(), np.full((2, 2), NAN))",
            "finite starts",
            "start",
        ),
        a("api-evaluate-cycles-zero", "evaluate(task(), lqr(), cycles=0)", INT1, "cycles"),
        a(
            "api-run-episodes-negative",
            "run_episodes(task(), lqr(), np.zeros((2, 2)), -1)",
            INT1,
            "max-cycles",
        ),
        a("api-test-starts-negative", "task().test_start_states(-1)", "a count >= 1", "n"),
        a("api-sensor-noise-negative", "with_sensor_noise(task(), -1)", POSITIVE, "fraction"),
        a("api-input-delay-negative", "with_input_delay(task(), -1)", INT1, "cycles"),
        a(
            "api-parameter-change-unknown",
            "with_parameter_change(task(), 1.3, 'nope')",
            "a parameter of the plant",
            "nope",
        ),
        a("api-parameter-change-nan", "with_parameter_change(task(), NAN)", POSITIVE, "factor"),
        a(
            "api-transitions-rows",
            "transitions(action=np.zeros((3, 1)))",
            "one row per transition",
            "action",
        ),
        a(
            "api-transitions-nan",
            "transitions(state=np.full((2, 2), NAN))",
            "finite states",
            "state",
        ),
        a(
            "api-transitions-no-cost",
            f"Transitions.from_arrow({data_file}.to_arrow(['x', "
            "'x_dot'], ['F']).drop_columns(['cost']))",
            "a table with a cost column",
            "cost",
            uses=("data",),
        ),
        a(
            "api-read-transitions-zero",
            "read_transitions(tmp / 'bad.parquet')",
            TRANSITIONS,
            "bad.parquet",
            prepare=write("bad.parquet", b""),
        ),
        a(
            "api-relabel-dims",
            f"relabel({data_file}, make_task('cartpole-regulator'))",
            "data of the task's plant",
            "state",
            uses=("data",),
        ),
        a(
            "api-load-model-zero",
            "load_model(tmp / 'z.safetensors')",
            NETWORK,
            "z.safetensors",
            prepare=write("z.safetensors", b""),
        ),
        a(
            "api-load-model-nan",
            "load_model(tmp / 'nan.safetensors')",
            "finite weights",
            "nan.safetensors",
            uses=("run",),
            prepare=nan_file,
        ),
        a(
            "api-load-model-missing",
            "load_model(tmp / 'none.safetensors')",
            NETWORK,
            "none.safetensors",
        ),
        a(
            "api-make-learner-unknown",
            "make_learner('nope', task())",
            "a registered learner",
            "nope",
        ),
        a(
            "api-make-learner-hidden-zero",
            "make_learner('nfq', task(), {'hidden': [0]})",
            SIZES,
            "hidden",
        ),
        a(
            "api-nfq-iterate-empty",
            "make_learner('nfq', task()).iterate(Transitions.empty(2, 1), 1)",
            "at least one transition",
            "transitions",
        ),
        a(
            "api-nfq-iterate-nan",
            "make_learner('nfq', task()).iterate(transitions(state=np.full((2, 2), NAN)), 1)",
            "finite transitions",
            "state",
        ),
        a("api-collect-episodes-zero", "collect(task(), tmp / 'c', episodes=0)", INT1, "episodes"),
        a(
            "api-collect-controller-unknown",
            "collect(task(), tmp / 'c', 1, 'nope')",
            "random, uniform, lqr, ...",
            "controller",
        ),
        a("api-collect-seed-negative", "collect(task(), tmp / 'c', 1, seed=-1)", INT0, "seed"),
        a(
            "api-learn-seed-negative",
            f"learn(LearnConfig(task=TASK, episodes=1, seed=-1, {quick}), tmp / 'o')",
            INT0,
            "seed",
        ),
        a(
            "api-learn-offline-missing",
            "learn_offline(LearnConfig(task=TASK), tmp / 'none.parquet', tmp / 'o', 1)",
            TRANSITIONS,
            "none.parquet",
        ),
        a(
            "api-load-controller-which",
            "RunDirectory(tmp / 'run').load_controller('first')",
            "best or latest",
            "which",
            uses=("run",),
        ),
    ]


def config_cases_api() -> list[Case]:
    """The settings dataclasses, ``LearnConfig`` and every learner's, with bad numbers."""
    a = api_maker("python-api")
    return [
        a("api-learnconfig-episodes-zero", "LearnConfig(episodes=0)", INT1, "episodes"),
        a("api-learnconfig-episodes-fraction", "LearnConfig(episodes=2.5)", INT1, "episodes"),
        a("api-learnconfig-seed-negative", "LearnConfig(seed=-1)", INT0, "seed"),
        a("api-learnconfig-seed-text", "LearnConfig(seed='abc')", INT0, "seed"),
        a("api-learnconfig-task-unknown", "LearnConfig(task='nope')", TASKS, "nope"),
        a("api-learnconfig-gamma-nan", "LearnConfig(gamma=NAN)", UNIT_OPEN, "gamma"),
        a("api-learnconfig-epsilon-text", "LearnConfig(epsilon='lots')", UNIT, "epsilon"),
        a(
            "api-learnconfig-learner-unknown",
            "LearnConfig(learner='nope')",
            "a registered learner",
            "learner",
        ),
        a(
            "api-learnconfig-settings-scalar",
            "LearnConfig(settings=5)",
            "NFQConfig or a mapping",
            "settings",
        ),
        a(
            "api-learnconfig-settings-hidden-text",
            "LearnConfig(settings={'hidden': 'abc'})",
            SIZES,
            "hidden",
        ),
        a("api-learnconfig-prior-episodes", "LearnConfig(prior_episodes=-1)", INT0, "prior"),
        a(
            "api-learnconfig-growing-from",
            "LearnConfig(growing_starts_from=0)",
            UNIT_OPEN,
            "growing-starts-from",
        ),
        a(
            "api-learnconfig-from-dict",
            "LearnConfig.from_dict({'bogus': 1})",
            "LearnConfig fields",
            "bogus",
        ),
        a(
            "api-learnconfig-load-missing",
            "LearnConfig.load(tmp / 'none.yaml')",
            YAML_MAP,
            "none.yaml",
        ),
        a("api-nfq-hidden-zero", "NFQConfig(hidden=(0,))", SIZES, "hidden"),
        a("api-nfq-hidden-negative", "NFQConfig(hidden=(-3,))", SIZES, "hidden"),
        a("api-nfq-init-range-negative", "NFQConfig(init_range=-1)", POSITIVE, "init-range"),
        a(
            "api-nfq-activation-unknown",
            "NFQConfig(hidden_activation='softmax')",
            "sigmoid, tanh, relu or linear",
            "hidden-activation",
        ),
        a("api-nfq-htg-negative", "NFQConfig(hint_to_goal_repeat=-1)", INT0, "hint-to-goal-repeat"),
        a("api-nfq-average-zero", "NFQConfig(average=0)", INT1, "average"),
        a("api-nfq-advantage-nan", "NFQConfig(advantage=NAN)", "a number in [0, 1)", "advantage"),
        a("api-nfq-rprop-unknown", "NFQConfig(rprop={'bogus': 1})", "RpropConfig fields", "bogus"),
        a("api-rprop-epochs-zero", "RpropConfig(epochs=0)", INT1, "epochs"),
        a("api-rprop-delta0-negative", "RpropConfig(delta0=-1)", "0 < delta0", "delta0"),
        a("api-rprop-eta-plus", "RpropConfig(eta_plus=0.5)", "a number > 1", "eta-plus"),
        a(
            "api-rprop-weight-decay-nan",
            "RpropConfig(weight_decay=NAN)",
            "a number >= 0",
            "weight-decay",
        ),
        a("api-rprop-delta-max-nan", "RpropConfig(delta_max=NAN)", POSITIVE, "delta-max"),
        a("api-adam-batch-zero", "AdamConfig(batch_size=0)", INT1, "batch-size"),
        a("api-adam-lr-nan", "AdamConfig(learning_rate=NAN)", POSITIVE, "learning-rate"),
        a("api-nfqca-critic-empty", "NFQCAConfig(critic_hidden=())", SIZES, "critic-hidden"),
        a(
            "api-nfqca-saturation-one",
            "NFQCAConfig(saturation_limit=1)",
            "a number in (0, 1)",
            "saturation-limit",
        ),
        a(
            "api-nfqca-exploration-negative",
            "NFQCAConfig(exploration=-1)",
            "a number >= 0",
            "exploration",
        ),
        a("api-ddpg-tau-negative", "DDPGConfig(tau=-1)", UNIT_OPEN, "tau"),
        a("api-ddpg-batch-zero", "DDPGConfig(batch_size=0)", INT1, "batch-size"),
        a("api-ddpg-buffer-zero", "DDPGConfig(buffer_size=0)", INT1, "buffer-size"),
        a(
            "api-reinforce-lr-negative",
            "REINFORCEConfig(learning_rate=-1)",
            POSITIVE,
            "learning-rate",
        ),
        a(
            "api-reinforce-optimiser",
            "REINFORCEConfig(optimiser='sgd2')",
            "adam or sgd",
            "optimiser",
        ),
        a(
            "api-tabular-buckets-zero",
            "TabularConfig(buckets=(0, 0, 0, 0))",
            "buckets >= 1",
            "buckets",
        ),
        a("api-rbfq-components-zero", "RBFQConfig(n_components=0)", INT1, "n-components"),
        a("api-noise-sigma-negative", "NoiseConfig(sigma=-1)", "a number >= 0", "sigma"),
        a("api-ga-population-zero", "GAConfig(population=0)", "an integer >= 2", "population"),
    ]


def gym_cases() -> list[Case]:
    """The Gymnasium envs (``TaskEnv``, ``TaskVectorEnv``, ``gymnasium.make``): actions and
    start states of the wrong value, type or shape, and bad constructor arguments."""
    g = api_maker("gym-env")
    box = "a float array of shape (1,) within the input bounds"
    index = "an integer in [0, 2)"
    state = "4 finite numbers (x, x_dot, theta, theta_dot)"
    steps = "an integer >= 1 or None"
    return [
        g("gym-task-unknown", "TaskEnv('nope')", TASKS, "nope"),
        g("gym-continuous-nan", "env(continuous=True).step([NAN])", box, "action"),
        g("gym-continuous-inf", "env(continuous=True).step([INF])", box, "action"),
        g("gym-continuous-shape", "env(continuous=True).step([1.0, 2.0, 3.0])", box, "action"),
        g("gym-continuous-text", "env(continuous=True).step('abc')", box, "action"),
        g("gym-continuous-none", "env(continuous=True).step(None)", box, "action"),
        g(
            "gym-continuous-beyond-bounds",
            "env(continuous=True).step([1e6])",
            "beyond the bounds: clipped, as documented",
            expect_ok=True,
        ),
        g("gym-discrete-out-of-range", "env().step(5)", index, "action"),
        g("gym-discrete-negative", "env().step(-1)", index, "action"),
        g("gym-discrete-float", "env().step(0.5)", index, "action"),
        g("gym-discrete-nan", "env().step(NAN)", index, "action"),
        g("gym-discrete-text", "env().step('left')", index, "action"),
        g("gym-discrete-list", "env().step([0, 1])", index, "action"),
        g("gym-discrete-numpy", "env().step(np.int64(1))", index, expect_ok=True),
        g(
            "gym-step-before-reset",
            "TaskEnv('cartpole-regulator').step(0)",
            "reset() first",
            "reset",
        ),
        g("gym-reset-state-nan", "env().reset(options={'state': [NAN] * 4})", state, "state"),
        g("gym-reset-state-inf", "env().reset(options={'state': [INF] * 4})", state, "state"),
        g("gym-reset-state-short", "env().reset(options={'state': [0.0, 0.0]})", state, "state"),
        g("gym-reset-state-text", "env().reset(options={'state': 'abc'})", state, "state"),
        g("gym-reset-seed-negative", "TaskEnv().reset(seed=-1)", "a seed >= 0", "seed"),
        g("gym-max-steps-zero", "TaskEnv(max_episode_steps=0)", steps, "max-episode-steps"),
        g("gym-max-steps-negative", "TaskEnv(max_episode_steps=-5)", steps, "max-episode-steps"),
        g("gym-max-steps-fraction", "TaskEnv(max_episode_steps=2.5)", steps, "max-episode-steps"),
        g(
            "gym-render-mode-unknown",
            "TaskEnv(render_mode='human')",
            "rgb_array or None",
            "render-mode",
        ),
        g("gym-vector-num-envs-zero", "TaskVectorEnv(num_envs=0)", INT1, "num-envs"),
        g("gym-vector-action-count", "vector(3).step([0, 1])", "one action per env", "action"),
        g(
            "gym-vector-continuous-nan",
            "vector(2, continuous=True).step([[NAN], [0.0]])",
            box,
            "action",
        ),
        g("gym-make-unknown", "gymnasium.make('loopfit/Nope-v0')", "a registered id", "nope"),
        g(
            "gym-make-unknown-kwarg",
            "gymnasium.make('loopfit/CartpoleRegulator-v0', colour='red')",
            "TaskEnv's arguments",
            "colour",
        ),
        g("gym-task-from-gym-unknown", "task_from_gym('Nope-v0')", "a Gymnasium id", "nope"),
    ]


def all_cases() -> list[Case]:
    """Every case, in the catalogue's order."""
    return [
        *learn_cases(),
        *config_cases(),
        *data_cases(),
        *model_cases(),
        *eval_cases(),
        *report_cases(),
        *resume_cases(),
        *collect_cases(),
        *compare_cases(),
        *tune_cases(),
        *bench_cases(),
        *misc_cases(),
        *objects_cases_api(),  # first in the worker: its memory figure needs a low peak
        *config_cases_api(),
        *gym_cases(),
    ]


QUICK = (
    "learn-episodes-zero",
    "learn-seed-negative",
    "learn-out-file",
    "gym-discrete-out-of-range",
    "api-nfq-hidden-zero",
    "gym-continuous-nan",
    "gym-reset-state-nan",
    "api-learnconfig-episodes-zero",
    "api-load-model-zero",
    "api-box-reversed",
)
"""The ``--quick`` subset: known tracebacks, clear errors and silent acceptances."""


# -- running the cases --------------------------------------------------------------------

FIXTURES = {
    "run": f"learn {TASK} --episodes 2 --epochs 20 --no-plots --no-report --out {{out}}",
    "data": f"collect {TASK} --episodes 2 --out {{out}}",
}
"""How the fixtures are made: a finished 2-episode run, and 2 collected episodes."""
PROBE_ERROR = "probe error"
"""The outcome of a case the probe itself could not prepare (a bug here, not in loopfit)."""


class ProbeTimeout(BaseException):
    """A Python case ran past its time limit (raised by the alarm; not an ``Exception``, so
    that no ``except Exception`` of the code under test swallows it)."""


@dataclass
class Observed:
    """What a command did: its exit code (``None``: killed at the time limit), its output,
    and what the probe saw meanwhile (``note``)."""

    exit_code: int | None
    stdout: str
    stderr: str
    note: str = ""


def environment() -> dict[str, str]:
    """The environment of every subprocess: this one's, without the benchmark settings that
    would send results elsewhere."""
    env = {k: v for k, v in os.environ.items() if k not in ("LOOPFIT_EXECUTOR", "LOOPFIT_RESULTS")}
    env["PYTHONHASHSEED"] = "0"
    return env


def fill(text: str, tmp: Path) -> str:
    """``text`` with the placeholders ``{tmp}``, ``{run}`` and ``{data}`` of folder ``tmp``."""
    return (
        text.replace("{tmp}", str(tmp))
        .replace("{run}", str(tmp / "run"))
        .replace("{data}", str(tmp / "data"))
    )


def listening_on_all() -> set[str]:
    """TCP ports listening on every interface (0.0.0.0 or ::), from /proc/net."""
    ports = set()
    for name in ("tcp", "tcp6"):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields_ = line.split()
            address, _, port = fields_[1].partition(":")
            if fields_[3] == "0A" and set(address) == {"0"}:
                ports.add(str(int(port, 16)))
    return ports


def workers_of(pid: int) -> list[int]:
    """The multiprocessing workers (``spawn_main``) whose parent is ``pid``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and b"spawn_main" in cmdline:
            found.append(int(entry.name))
    return found


def alive(pids: Iterable[int]) -> list[int]:
    """Those of ``pids`` still running (not zombies)."""
    running = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state != "Z":
            running.append(pid)
    return running


class Watch:
    """What the probe watches while a command runs: new listeners on all interfaces, and
    (for a fault case) the moment to kill the parent and whether its workers outlive it."""

    def __init__(self, case: Case) -> None:
        self.case = case
        self.before = listening_on_all() if case.watch_listeners else set()
        self.opened: set[str] = set()
        self.workers: list[int] = []
        self.killed_at: float | None = None

    def poll(self, process: subprocess.Popen) -> None:
        """Look once (about every second while the command runs)."""
        if self.case.watch_listeners:
            self.opened |= listening_on_all() - self.before
        if self.case.kill_parent and self.killed_at is None:
            self.workers = workers_of(process.pid)
            if len(self.workers) >= 2:
                time.sleep(2)  # the trials are under way
                process.send_signal(signal.SIGKILL)
                self.killed_at = time.monotonic()

    def note(self) -> str:
        """A sentence on what was seen (empty: nothing)."""
        if self.opened:
            return (
                f"listened on all interfaces (0.0.0.0 / ::), ports {', '.join(sorted(self.opened))}"
            )
        if self.killed_at is not None:
            time.sleep(3)
            running = alive(self.workers)
            if running:
                return (
                    f"{len(running)} of {len(self.workers)} worker processes still ran 3 s "
                    "after SIGKILL of their parent"
                )
        return ""


def run_command(argv: Sequence[str], cwd: Path, timeout_s: int, case: Case | None = None):
    """Run ``argv`` in ``cwd`` (a session of its own, killed whole at the time limit or
    once its parent died: what it left running keeps no pipe open)."""
    watch = Watch(case) if case is not None else None
    process = subprocess.Popen(
        list(argv),
        cwd=cwd,
        env=environment(),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        errors="replace",
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout_s
    timed_out, output = False, None
    while output is None:
        try:
            output = process.communicate(timeout=1)
        except subprocess.TimeoutExpired:
            if watch is not None:
                watch.poll(process)
            timed_out = time.monotonic() > deadline
            orphaned = watch is not None and watch.killed_at and process.poll() is not None
            if timed_out or orphaned:
                break
    note = watch.note() if watch is not None else ""
    _kill_session(process)  # whatever it left running (workers of a killed parent, Ray)
    stdout, stderr = output if output is not None else process.communicate()
    return Observed(None if timed_out else process.returncode, stdout, stderr, note)


def _kill_session(process: subprocess.Popen) -> None:
    """SIGKILL to every process of the command's session (its process group)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signal.SIGKILL)


def loopfit(args: str, cwd: Path, timeout_s: int = TIMEOUT_S, case: Case | None = None):
    """``python -m loopfit.cli ARGS`` (shell words, placeholders filled for ``cwd``)."""
    argv = [sys.executable, "-m", "loopfit.cli", *shlex.split(fill(args, cwd))]
    return run_command(argv, cwd, timeout_s, case)


def make_fixtures(base: Path, needed: set[str]) -> dict[str, Path]:
    """The fixtures the cases need, made once (in parallel) under ``base``."""
    folder_ = base / "fixtures"
    folder_.mkdir(parents=True, exist_ok=True)
    paths = {name: folder_ / name for name in sorted(needed)}
    with ThreadPoolExecutor(len(paths) or 1) as pool:
        done = {
            name: pool.submit(loopfit, FIXTURES[name].replace("{out}", str(path)), folder_, 300)
            for name, path in paths.items()
        }
    for name, future in done.items():
        observed = future.result()
        if observed.exit_code != 0:
            raise RuntimeError(f"fixture {name!r} failed: {observed.stdout}{observed.stderr}")
    return paths


def case_folder(base: Path, case: Case, fixtures: dict[str, Path]) -> Path:
    """The case's own folder, with copies of the fixtures it uses."""
    tmp = base / case.id
    tmp.mkdir(parents=True)
    for name in case.fixtures:
        shutil.copytree(fixtures[name], tmp / name)
    return tmp


def record(
    case: Case, outcome: str, message: str, note: str = "", exit_code: int | None = None
) -> Record:
    """The results row of ``case``."""
    return Record(
        case.id,
        case.group,
        case.bad,
        case.valid,
        case.shown,
        outcome,
        exit_code,
        message.strip()[:EXCERPT],
        note,
    )


def run_cli_case(case: Case, base: Path, fixtures: dict[str, Path]) -> Record:
    """One command-line case: its folder, commands before, preparation, the command, its
    classification and check."""
    try:
        tmp = case_folder(base, case, fixtures)
        for command in case.before:
            loopfit(command, tmp)
        if case.prepare is not None:
            case.prepare(tmp)
    except Exception as error:  # the probe's own failure, reported as such
        return record(case, PROBE_ERROR, f"{type(error).__name__}: {error}")
    assert case.command is not None
    observed = loopfit(case.command, tmp, case.timeout_s, case)
    return record(case, *outcome_of(case, observed, tmp), observed.exit_code)


def outcome_of(case: Case, observed: Observed, tmp: Path) -> tuple[str, str, str]:
    """The outcome, message and note of a finished command: its classification, unless the
    probe saw (new listeners, surviving workers) or the case's check found a defect."""
    names = [fill(n, tmp) for n in case.names]
    outcome, message = classify_cli(
        observed.exit_code, observed.stdout, observed.stderr, names, case.expect_ok
    )
    note = observed.note
    if not note and case.check is not None:
        note = case.check(tmp, observed.stdout + observed.stderr) or ""
    if case.kill_parent and observed.exit_code != -signal.SIGKILL:
        return PROBE_ERROR, "no workers came up to kill the parent of", note
    if case.kill_parent:
        return (SILENT, note, note) if note else (OK, "the workers ended with their parent", "")
    if note and outcome in (OK, SILENT):
        return SILENT, note, note
    return outcome, message, note


def prepared(case: Case, base: Path, fixtures: dict[str, Path]) -> Path:
    """The case's folder with its fixtures, prepared."""
    tmp = case_folder(base, case, fixtures)
    if case.prepare is not None:
        case.prepare(tmp)
    return tmp


def run_worker(jobs: list[dict], base: Path) -> tuple[dict[str, dict], Observed]:
    """The worker subprocess over ``jobs`` (case ids and folders): its records by case id,
    and how it ended."""
    spec_path, results_path = base / "worker-cases.json", base / "worker-results.jsonl"
    spec_path.write_text(json.dumps(jobs))
    argv = [sys.executable, "-m", MODULE, "--worker", str(spec_path)]
    observed = run_command([*argv, "--worker-out", str(results_path)], base, TIMEOUT_S * len(jobs))
    return _read_worker_results(results_path), observed


def api_record(case: Case, result: dict | None, tmp: Path, worker_: Observed) -> Record:
    """The results row of a Python case from the worker's ``result`` (``None``: the worker
    died first)."""
    if result is None:
        died = f"the worker ended before this case returned (exit {worker_.exit_code})"
        return record(case, TRACEBACK, died, exception_line(worker_.stderr))
    if "probe_error" in result:
        return record(case, PROBE_ERROR, result["probe_error"])
    names = [fill(n, tmp) for n in case.names]
    return record(case, *classify_api(result, names, case.expect_ok), result.get("note", ""))


def run_api_cases(cases: Sequence[Case], base: Path, fixtures: dict[str, Path]) -> list[Record]:
    """The Python cases, prepared here and evaluated in one worker subprocess."""
    records: dict[str, Record] = {}
    jobs = []
    for case in cases:
        try:
            jobs.append({"id": case.id, "tmp": str(prepared(case, base, fixtures))})
        except Exception as error:  # the probe's own failure, reported as such
            records[case.id] = record(case, PROBE_ERROR, f"{type(error).__name__}: {error}")
    results, observed = run_worker(jobs, base)
    by_id = {case.id: case for case in cases}
    for job in jobs:
        case = by_id[job["id"]]
        records[case.id] = api_record(case, results.get(case.id), Path(job["tmp"]), observed)
    return [records[case.id] for case in cases]


def _read_worker_results(path: Path) -> dict[str, dict]:
    """The worker's records by case id (one JSON object a line, written as it went)."""
    if not path.exists():
        return {}
    return {r["id"]: r for r in map(json.loads, path.read_text().splitlines()) if r}


def describe(value: Any) -> str:
    """A short text of what a Python case returned."""
    with np.printoptions(threshold=8, precision=4):
        text = repr(value)
    return " ".join(text.split())[:EXCERPT]


def peak_mb() -> float:
    """This process's peak resident memory [MB] (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def call(case: Case, tmp: Path, names: dict[str, Any]) -> dict:
    """Evaluate one Python case: what it returned or raised, and how much memory it took.
    A ``NameError`` from the expression itself is the probe's error, not loopfit's."""

    def alarm(signum: int, frame: Any) -> None:
        raise ProbeTimeout

    before = peak_mb()
    signal.signal(signal.SIGALRM, alarm)
    signal.alarm(case.timeout_s)
    try:
        returned = eval(compile(str(case.api), case.id, "eval"), {**names, "tmp": tmp})
        result: dict[str, Any] = {"returned": describe(returned)}
    except ProbeTimeout:
        result = {"hang": True}
    except NameError as error:
        result = {"probe_error": f"NameError: {error}"}
    except (Exception, SystemExit) as error:
        result = {"raised": {
            "type": type(error).__name__,
            "message": str(error),
            "deliberate": deliberate(error),
        }}  # fmt: skip
    finally:
        signal.alarm(0)
    grew = peak_mb() - before
    if grew > 50:
        result["note"] = f"peak memory grew by {grew:.0f} MB during the call"
    return result


def worker(spec_path: Path, out: Path) -> None:
    """The worker subprocess: every Python case of ``spec_path``, one JSON line each."""
    import torch

    torch.set_num_threads(1)
    names = namespace()
    cases = {case.id: case for case in all_cases()}
    with open(out, "a") as f:
        for job in json.loads(spec_path.read_text()):
            result = call(cases[job["id"]], Path(job["tmp"]), names)
            f.write(json.dumps({"id": job["id"], **result}) + "\n")
            f.flush()


def run_cases(cases: Sequence[Case], jobs: int, base: Path) -> list[Record]:
    """Every case of ``cases``, ``jobs`` at a time (the Python ones as one job), in order."""
    needed = set().union(*(c.fixtures for c in cases)) if cases else set()
    fixtures = make_fixtures(base, needed) if needed else {}
    api = [c for c in cases if c.api is not None]
    cli = [c for c in cases if c.api is None]
    done: dict[str, Record] = {}
    total = len(cases)

    def finished(records: list[Record]) -> None:
        for r in records:
            done[r.id] = r
            print(f"[{len(done)}/{total}] {r.id}: {r.outcome}", flush=True)

    with ThreadPoolExecutor(max(1, jobs)) as pool:
        futures = [pool.submit(run_api_cases, api, base, fixtures)] if api else []
        futures += [pool.submit(lambda c: [run_cli_case(c, base, fixtures)], c) for c in cli]
        for future in as_completed(futures):
            finished(future.result())
    return [done[c.id] for c in cases]


# -- results and the catalogue ------------------------------------------------------------


def totals(records: Iterable[Record]) -> dict[str, int]:
    """Cases per outcome, in :data:`OUTCOMES`' order (a probe error last)."""
    counted = Counter(r.outcome for r in records)
    order = [o for o in (*OUTCOMES, PROBE_ERROR) if counted.get(o)]
    return {o: counted[o] for o in order}


def results_of(records: list[Record], command: str, quick: bool) -> dict:
    """The contents of ``results.json``."""
    return {
        "benchmark": BENCHMARK,
        "date": time.strftime("%Y-%m-%d"),
        "command": command,
        "quick": quick,
        "environment": {
            "loopfit": version("loopfit"),
            "python": platform.python_version(),
            "machine": platform.machine(),
        },
        "timeout_s": TIMEOUT_S,
        "totals": totals(records),
        "cases": [asdict(r) for r in records],
    }


def _cell(text: str) -> str:
    """``text`` safe inside a Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _code(text: str) -> str:
    """``text`` as inline code inside a table cell (backticks doubled where it has one)."""
    text = _cell(text)
    return f"`` {text} ``" if "`" in text else f"`{text}`"


def render(results: dict) -> str:
    """The totals per outcome of a stored probe (the registry's renderer)."""
    lines = ["| outcome | cases |", "|---|---|"]
    lines += [f"| {outcome} | {n} |" for outcome, n in results["totals"].items()]
    lines.append(f"| all | {len(results['cases'])} |")
    return "\n".join(lines)


HEADER = """# Bad inputs and faults: what loopfit does with each

A catalogue of {n} bad inputs and faults tried on loopfit, one by one, with what it did: the
command line's options out of range, of the wrong type, empty or naming missing files;
configuration, data and model files that are corrupt or hold NaN, inf or impossible values;
run folders changed under a resume; the Gymnasium envs and the public constructors given
garbage; a benchmark's parent killed. It records what happens **today**, defects included;
the goal is 0 tracebacks and 0 silent acceptances of invalid data.

Produced on {date} (loopfit {loopfit}, Python {python}) by

```sh
{command}
```

which regenerates it (`--from results.json` rewrites it from a stored run). Each case runs
in a temporary folder of its own: `{{tmp}}` is that folder, `{{run}}` a copy of a finished
2-episode run of {task} there, `{{data}}` a copy of 2 collected episodes.
Command-line cases run as subprocesses (limit {timeout} s), the Python ones in one worker
process.

Outcomes: **clear error** (non-zero exit, no traceback, a one-line message naming the input:
the option, file or field); **error without the input's name** (one line that does not name
it); **traceback** (a Python traceback on the terminal; for a Python call, an exception
nobody raised on purpose: from numpy, torch, safetensors, pyarrow, YAML or an operation
inside loopfit, not a `raise` of loopfit's own); **silent acceptance** (exit 0 or no
exception on invalid input, or a defect the probe found after an accepted command);
**hang** (no exit within the limit); **ok** (a valid but odd input, accepted as it should
be); **valid input refused**.

{totals}
"""


TABLE_HEAD = "| case | input | valid | observed | message |\n|---|---|---|---|---|\n"


def catalogue_row(r: dict) -> str:
    """One case's row of the catalogue: id, input (its description beside the command or
    call where they differ), what is valid, the outcome and the message."""
    shown = _code(r["input"])
    if r["input"] != r["description"]:
        shown = f"{_cell(r['description'])}: {shown}"
    observed = r["outcome"] + (f" (exit {r['exit_code']})" if r["exit_code"] else "")
    message = _cell(r["message"])
    if r["note"] and r["note"] != r["message"]:
        message += f" ({_cell(r['note'])})"
    return f"| {r['id']} | {shown} | {_cell(r['valid'])} | {observed} | {message} |\n"


def catalogue(results: dict) -> str:
    """The Markdown catalogue of ``results``: the header, then one table per group."""
    env = results["environment"]
    text = HEADER.format(
        n=len(results["cases"]),
        command=results["command"],
        date=results["date"],
        loopfit=env["loopfit"],
        python=env["python"],
        task=TASK,
        timeout=results["timeout_s"],
        totals=render(results),
    )
    groups: dict[str, list[dict]] = {}
    for row in results["cases"]:
        groups.setdefault(row["group"], []).append(row)
    for group, rows in groups.items():
        text += f"\n## {group}\n\n{TABLE_HEAD}" + "".join(map(catalogue_row, rows))
    return text


def selected(quick: bool, only: str | None) -> list[Case]:
    """The cases to run: :data:`QUICK`, those ``only`` names (ids or groups), or all."""
    cases = all_cases()
    if quick:
        return [c for c in cases if c.id in QUICK]
    if only:
        wanted = {w.strip() for w in only.split(",") if w.strip()}
        unknown = wanted - {c.id for c in cases} - {c.group for c in cases}
        if unknown:
            raise SystemExit(f"--only: no case or group {', '.join(sorted(unknown))}")
        return [c for c in cases if c.id in wanted or c.group in wanted]
    return cases


def probe(cases: Sequence[Case], jobs: int, keep: bool) -> list[Record]:
    """Run ``cases`` in a temporary folder (kept with ``keep``, else deleted)."""
    base = Path(tempfile.mkdtemp(prefix="loopfit-probe-"))
    try:
        return run_cases(cases, jobs, base)
    finally:
        if keep:
            print(f"case folders: {base}")
        else:
            shutil.rmtree(base, ignore_errors=True)


def command_line(argv: Sequence[str]) -> str:
    """How this run was started, to print in the catalogue."""
    program = (
        sys.argv[0]
        if sys.argv[0].startswith("loopfit ")
        else ("python -m loopfit.bench.scripts.input_probe")
    )
    return " ".join([program, *map(shlex.quote, argv)])


def arguments() -> argparse.ArgumentParser:
    """The probe's command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write DIR/results.json")
    parser.add_argument("--catalogue", type=Path, help="write the Markdown catalogue here")
    parser.add_argument("--quick", action="store_true", help=f"the {len(QUICK)} cases of QUICK")
    parser.add_argument("--jobs", type=int, default=2, help="cases run at a time (2)")
    parser.add_argument("--only", help="comma-separated case ids or groups")
    parser.add_argument("--keep", action="store_true", help="keep the cases' folders")
    parser.add_argument(
        "--from",
        dest="stored",
        type=Path,
        help="run nothing: write the catalogue (and --out) of a stored results.json",
    )
    parser.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--worker-out", type=Path, help=argparse.SUPPRESS)
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    """Run the probe (or its worker, or render a stored run); write the results."""
    parser = arguments()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if args.worker is not None:
        worker(args.worker, args.worker_out)
        return
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    started = time.perf_counter()
    if args.stored is not None:
        results = json.loads(args.stored.read_text())
    else:
        records = probe(selected(args.quick, args.only), args.jobs, args.keep)
        results = results_of(records, command_line(argv), args.quick)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    if args.catalogue is not None:
        args.catalogue.parent.mkdir(parents=True, exist_ok=True)
        args.catalogue.write_text(catalogue(results))
    print(render(results))
    print(f"{len(results['cases'])} cases in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
