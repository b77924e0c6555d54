"""Output folders: made ready for a new run, replaced only when they hold one.

``--force`` deletes an output folder and starts afresh, so it must never delete what is not
loopfit's: a folder counts as a run's when it is empty or holds the run's defining file
(``config.yaml`` of a learning run, ``collection.json`` of a collection). Every refusal is one
error naming the folder.
"""

from __future__ import annotations

import shutil
from pathlib import Path


def prepare_output(folder: Path, marker: str, *, force: bool = False, keep: bool = False) -> None:
    """Make ``folder`` ready to be written: refuse a file in its place (or above it), refuse a
    folder holding files unless ``force`` (delete it; only a run's folder, one holding
    ``marker``) or ``keep`` (continue in it), and create it."""
    for place in (folder, *folder.parents):
        if place.exists():
            if not place.is_dir():
                raise NotADirectoryError(f"output folder {folder}: {place} is a file, not a folder")
            break
    held = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []
    if held and not keep:
        if not force:
            raise FileExistsError(
                f"output folder {folder} already holds a run; pass --force to overwrite it "
                "or --resume to continue it"
            )
        if marker not in held:
            shown = ", ".join(held[:5]) + (", ..." if len(held) > 5 else "")
            raise FileExistsError(
                f"--force replaces only a loopfit run folder (one with {marker}); {folder} "
                f"holds {shown}: choose another --out or empty it yourself"
            )
        shutil.rmtree(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise PermissionError(f"cannot create output folder {folder}: {e.strerror}") from None
