"""``report.html`` of a benchmark's stored results: its protocol, table, figures and trials.

A benchmark's page is rendered from one results file, a compact file
(``bench/results/<set>.json``) or a run's ``results.json`` in the store
(:mod:`loopfit.bench.store`), with the table and the figure beside the published one that its
protocol's script module defines (:mod:`loopfit.bench.scripts`). :func:`write_report` is
``loopfit report``'s dispatch: a benchmark's results here, a run directory or a comparison
folder by :func:`loopfit.report.reports.write_report`.
"""

from __future__ import annotations

import json
from pathlib import Path

from loopfit.bench.store import RESULTS_FILE
from loopfit.bench.tables import renderer, script_module, table_of
from loopfit.report.html import Page, markdown_table
from loopfit.report.plots import plot_benchmark_vs_published
from loopfit.report.reports import report_stamp, table_cell
from loopfit.report.reports import write_report as write_run_or_comparison_report


def write_report(path: str | Path, out: str | Path | None = None) -> Path:
    """Write the report of whatever ``path`` holds (a benchmark's results file, a folder with
    ``results.json``, a run directory, a comparison folder); returns the page's path."""
    path = Path(path)
    if path.is_file() and path.suffix == ".json":
        return write_benchmark_report(path, out)
    if path.is_dir() and not (
        (path / "config.yaml").exists() or (path / "comparison.json").exists()
    ):
        if (path / RESULTS_FILE).exists():
            return write_benchmark_report(path / RESULTS_FILE, out)
        raise FileNotFoundError(
            f"{path} holds no run (config.yaml), comparison (comparison.json) or benchmark "
            f"results ({RESULTS_FILE})"
        )
    if not path.is_dir():
        raise FileNotFoundError(f"{path} is neither a folder nor a benchmark results .json file")
    return write_run_or_comparison_report(path, out)


def write_benchmark_report(results: str | Path, out: str | Path | None = None) -> Path:
    """The report of a benchmark's stored results: settings, its table, figures, trials."""
    results = Path(results)
    data = json.loads(results.read_text())
    name = data.get("benchmark", results.stem)
    folder = results.parent
    page = Page(
        f"Benchmark {name}",
        f"{results} - recorded {data.get('date', '?')} - report written {report_stamp()}",
    )
    try:
        module = script_module(name)
    except ValueError:
        module = None
    if module is not None and module.__doc__:
        page.heading("Protocol")
        page.pre(module.__doc__.strip())
    page.heading("Results")
    text = _table(data) if module is not None else None
    if text:
        page.raw(markdown_table(text))
    else:
        page.note("The benchmark script's table could not be rendered from these results.")
    target = Path(
        out
        or (
            folder / "report.html" if results.name == RESULTS_FILE else results.with_suffix(".html")
        )
    )
    figure = _published_figure(data, target.parent / "plots", name) if module else None
    if figure is not None:
        page.image(figure, "loopfit beside the published figure.")
    for picture in sorted(folder.glob("*.png")):  # a run's own figures beside its results
        page.image(picture, picture.stem)
    trials = data.get("per_trial") or data.get("trials")
    if isinstance(trials, list) and trials and isinstance(trials[0], dict):
        page.heading(f"Trials ({len(trials)})")
        columns = [k for k, v in trials[0].items() if _is_scalar(v)]
        page.table(columns, [[table_cell(t.get(c)) for c in columns] for t in trials])
    if data.get("errors"):
        page.heading("Failed trials")
        page.pre(json.dumps(data["errors"], indent=2))
    page.heading("Settings and machine")
    scalars = {k: v for k, v in data.items() if _is_scalar(v)}
    page.table(("setting", "value"), [(k, table_cell(v)) for k, v in scalars.items()])
    for key in ("settings", "overrides", "environment"):
        if isinstance(data.get(key), dict):
            page.paragraph(key)
            page.pre(json.dumps(data[key], indent=2))
    return page.write(target)


def _table(data: dict) -> str | None:
    """The benchmark's table of ``data``, or ``None`` where these results do not fit it."""
    try:
        return table_of(data)
    except Exception:  # results of another shape: the page says so and shows the rest
        return None


def _is_scalar(value: object) -> bool:
    return isinstance(value, str | int | float | bool) or value is None


def _published_figure(data: dict, folder: Path, name: str) -> Path | None:
    """The protocol's ``published_comparison(results)`` rows as a figure, if it has one."""
    function = renderer(name, "published_comparison")
    if function is None:
        return None
    rows, ylabel = function(data)
    if not rows:
        return None
    return plot_benchmark_vs_published(
        rows,
        folder / "published",
        title=f"{name}: loopfit beside the published figure",
        ylabel=ylabel,
    )
