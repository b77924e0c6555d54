"""The generated documentation is current: docs/plants.md matches the registry and the pages."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_docs_plants_md_is_generated_from_the_current_registry_and_pages():
    spec = importlib.util.spec_from_file_location("assemble", ROOT / "docs/plants/assemble.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    expected = module.build()
    assert (ROOT / "docs/plants.md").read_text() == expected, (
        "docs/plants.md is stale: run .venv/bin/python docs/plants/assemble.py"
    )
    for line in expected.splitlines():
        if line.startswith("!["):
            image = line[line.index("(") + 1 : line.index(")")]
            assert (ROOT / "docs" / image).exists(), f"missing picture {image}"


def test_every_picture_docs_reports_md_shows_exists():
    text = (ROOT / "docs/reports.md").read_text()
    images = [
        line[line.index("(") + 1 : line.index(")")]
        for line in text.splitlines()
        if "](figures/" in line and line.startswith("![")
    ]
    assert len(images) >= 6
    for image in images:
        assert (ROOT / "docs" / image).exists(), f"missing picture {image}"


def test_benchmark_tables_match_the_stored_results():
    """Every generated table of every docs page (results page and notebook) is current."""
    from loopfit.bench.tables import blocks, documents, update

    pages = documents(ROOT / "docs")
    assert {p.name for p in pages} >= {"benchmarks.md", "notebook.md"}
    assert len(blocks((ROOT / "docs/benchmarks.md").read_text())) >= 10
    stale = [p.name for p in pages if update(p, ROOT, check=True)]
    assert not stale, f"stale tables in {stale}: run loopfit bench report"


def test_the_readme_demo_figures_are_the_recorded_demo_run():
    """`make demo` learns the regulator with its recommended setting (the command names no
    setting of its own); bench/results/demo.json holds that run's summary, and the README
    quotes its figures."""
    import json
    import re

    from loopfit.cli.learn import SHORTHANDS
    from loopfit.experiment.recommended import recommendation

    demo = next(
        line for line in (ROOT / "Makefile").read_text().splitlines() if "loopfit learn" in line
    )
    assert "cartpole-regulator" in demo
    own = [
        f"--{s.flag}" for s in SHORTHANDS if s.path.startswith("settings.") or s.flag == "learner"
    ]
    assert not [flag for flag in [*own, "--set", "--config", "--no-recommended"] if flag in demo]
    seed = int(re.search(r"--seed (\d+)", demo).group(1))
    recorded = json.loads((ROOT / "bench/results/demo.json").read_text())
    r = recommendation("cartpole-regulator")
    summary = recorded["summary"]
    assert summary["task"] == r.learn_task and summary["seed"] == seed
    assert summary["episodes"] == r.episodes
    readme = " ".join((ROOT / "README.md").read_text().split())
    first, best = summary["first_success"], summary["best"]
    assert f"first successful policy after {first['episode']} episodes" in readme
    assert f"best after {best['episode']} episodes" in readme
    assert recorded["verdict"] in readme
