"""Progress bars: silent in library calls and off a terminal, nested bars under a display."""

from __future__ import annotations

import io

from rich.console import Console

from loopfit.progress import active_display, default_columns, progress_display, track


def test_track_is_the_iterable_itself_without_a_display():
    items = [1, 2, 3]
    assert track(items, "loop") is items
    assert track(items, None) is items
    assert active_display() is None


def test_display_is_off_when_not_a_terminal_or_switched_off(monkeypatch):
    console = Console(file=io.StringIO(), force_terminal=False)
    with progress_display(console=console) as progress:
        assert progress is None
        assert list(track(range(3), "loop", standalone=True)) == [0, 1, 2]
    monkeypatch.setenv("LOOPFIT_PROGRESS", "0")
    terminal = Console(file=io.StringIO(), force_terminal=True)
    with progress_display(console=terminal) as progress:
        assert progress is None


def test_nested_bars_advance_and_are_removed():
    out = io.StringIO()
    console = Console(file=out, force_terminal=True, width=120)
    with progress_display(*default_columns("cost"), console=console, enabled=True) as progress:
        assert progress is not None and active_display() is progress
        outer = progress.add_task("episode", total=2, cost="1.00")
        seen = []
        for i in track(range(5), "fitting"):
            seen.append(i)
            if i == 2:
                inner = [t for t in progress.tasks if t.description == "fitting"]
                assert len(inner) == 1 and inner[0].completed == 2
        for _ in track(range(10), "evaluation"):
            break
        assert [t.id for t in progress.tasks] == [outer]  # both nested bars removed
        assert seen == [0, 1, 2, 3, 4]
    assert active_display() is None
    assert "episode" in out.getvalue()
