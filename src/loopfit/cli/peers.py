"""`loopfit peers`: the peer libraries' own environments."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from loopfit.cli.common import console, fail
from loopfit.peers.env import PEER_ENVIRONMENTS, peer_environment


def peers_command(
    install: Annotated[
        list[str] | None,
        typer.Option("--install", help="build this peer's environment (repeatable): d3rlpy, ..."),
    ] = None,
    root: Annotated[Path, typer.Option(help="where the peer environments live")] = Path(
        ".venv-peers"
    ),
) -> None:
    """List the peers that run in environments of their own, or build them (--install)."""
    for name in install or []:
        try:
            env = peer_environment(name)
        except ValueError as e:
            fail(str(e))
        console.print(f"building {env.path(root)} (pip, several minutes the first time) ...")
        try:
            console.print(f"ready: {env.ensure(root)}")
        except (RuntimeError, OSError) as e:
            fail(str(e))
    table = Table(title=f"peer environments under {root}")
    for column in ("peer", "installs", "state"):
        table.add_column(column)
    for name, env in PEER_ENVIRONMENTS.items():
        installs = "; ".join(" ".join(step) for step in env.steps)
        table.add_row(name, installs, "ready" if env.is_ready(root) else "not built")
    console.print(table)
