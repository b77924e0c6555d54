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


def test_the_readme_demo_figures_are_the_recorded_lockstep_trial_of_seed_0():
    """`make demo` learns seed 0 with the Table 3 setting and the compiled kernel: the trial of
    seed 0 of the recorded lockstep run is that same run, so its first success is the README's."""
    import json
    import re

    root = ROOT
    demo = next(
        line for line in (root / "Makefile").read_text().splitlines() if "loopfit learn" in line
    )
    assert "cartpole-regulator" in demo and "--seed 0" in demo and "--reinit" in demo
    assert "--set rprop.kernel=compiled" in demo
    episodes = int(re.search(r"--episodes (\d+)", demo).group(1))
    results = json.loads((root / "bench/results/nfq-cartpole-regulator-lockstep.json").read_text())
    assert results["overrides"] == {
        "gamma": 0.98,
        "iterations_per_episode": 3,
        "nfq": {"reinitialise": True, "rprop": {"kernel": "compiled"}},
    }
    [trial] = [t for t in results["per_trial"] if t["seed"] == 0]
    first = trial["summary"]["first_success"]["episode"]
    assert first <= episodes
    readme = (root / "README.md").read_text()
    assert f"first successful policy after {first} episodes" in readme
