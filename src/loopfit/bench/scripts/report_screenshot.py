"""Open a run's report.html in a real headless browser and check its images render.

Run with ``loopfit bench report-screenshot [--run runs/demo] [--out docs/figures/report]``.

Writes the report (``loopfit report RUN``) if the run has none, takes screenshots with
Debian's Chromium (``chromium --headless --screenshot``; install it with ``apt-get install
chromium``) of the page as it is and of the same page with every ``<img>`` removed, and
compares them: the page renders with its images when the screenshot with images has several
times the non-white pixels of the one without, and the browser's DOM holds every embedded
image. Writes ``<out>/report-screenshot.png`` (the top of the page, for the docs) and
``<out>/report-screenshot.json`` (the figures), and exits non-zero when the check fails.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from loopfit.report.reports import write_report

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars")


def browser() -> str | None:
    """The first Chromium-like browser on PATH."""
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


def screenshot(page: Path, out: Path, width: int, height: int, exe: str) -> Path:
    """A PNG of ``page`` rendered in a ``width`` x ``height`` window."""
    subprocess.run(
        [
            exe,
            *FLAGS,
            f"--window-size={width},{height}",
            "--virtual-time-budget=5000",
            f"--screenshot={out}",
            page.resolve().as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    return out


def rendered_images(page: Path, exe: str) -> int:
    """How many ``<img>`` elements with a data: source the browser's DOM holds after load."""
    dom = subprocess.run(
        [exe, *FLAGS, "--virtual-time-budget=5000", "--dump-dom", page.resolve().as_uri()],
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    return len(re.findall(r'<img[^>]+src="data:image/', dom))


def ink(path: Path) -> float:
    """Fraction of pixels that are not (nearly) white."""
    from PIL import Image

    pixels = np.asarray(Image.open(path).convert("L"), dtype=np.float64)
    return float((pixels < 245).mean())


def check(report: Path, out: Path, width: int = 1280, height: int = 6000) -> dict:
    """Screenshots of ``report`` with and without images, and what they show."""
    from PIL import Image

    exe = browser()
    if exe is None:
        raise RuntimeError(
            "no Chromium on PATH: install Debian's chromium (apt-get install chromium)"
        )
    out.mkdir(parents=True, exist_ok=True)
    text = report.read_text()
    embedded = len(re.findall(r'<img[^>]+src="data:image/', text))
    with tempfile.TemporaryDirectory() as tmp:
        bare = Path(tmp) / "bare.html"
        bare.write_text(re.sub(r"<img[^>]*>", "", text))
        full = screenshot(report, Path(tmp) / "full.png", width, height, exe)
        empty = screenshot(bare, Path(tmp) / "bare.png", width, height, exe)
        with_images, without_images = ink(full), ink(empty)
        top = out / "report-screenshot.png"
        Image.open(full).crop((0, 0, width, min(height, 2200))).save(top, optimize=True)
    in_dom = rendered_images(report, exe)
    version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.strip()
    result = {
        "report": str(report),
        "browser": version,
        "embedded_images": embedded,
        "images_in_browser_dom": in_dom,
        "ink_with_images": with_images,
        "ink_without_images": without_images,
        "ink_ratio": with_images / max(without_images, 1e-9),
        "screenshot": str(top),
    }
    result["renders_with_images"] = bool(
        embedded > 0 and in_dom == embedded and result["ink_ratio"] > 2.0
    )
    (out / "report-screenshot.json").write_text(json.dumps(result, indent=2))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description="Screenshot a report in headless Chromium")
    parser.add_argument("--run", type=Path, default=Path("runs/demo"))
    parser.add_argument("--out", type=Path, default=Path("docs/figures/report"))
    parser.add_argument("--rewrite", action="store_true", help="write the report afresh")
    args = parser.parse_args()
    report = args.run / "report.html"
    if args.rewrite or not report.exists():
        report = write_report(args.run)
    result = check(report, args.out)
    print(json.dumps(result, indent=2))
    sys.exit(0 if result["renders_with_images"] else 1)


if __name__ == "__main__":
    main()
