"""The worker side of :class:`loopfit.peers.env.PeerPolicy`: load, report, serve.

Wire format (little-endian): loopfit sends a header of two int64 (rows B, columns n) and
B x n float64 observations; the worker answers B int64 action indices. A header (-1, L)
followed by L bytes of a UTF-8 path asks for a refit on the dataset at that path (the worker
answers one JSON line again: the iterative protocols grow their data between fits). A header
of rows 0 ends the worker. Anything the peer library prints goes to stderr (the worker's log),
because file descriptor 1 is moved to stderr before the peer is imported.
"""

from __future__ import annotations

import json
import os
import struct
import sys
import time
from collections.abc import Callable
from importlib import metadata
from typing import Any

import numpy as np


def versions(*packages: str) -> dict[str, str]:
    found = {"python": sys.version.split()[0]}
    for name in packages:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


Fit = Callable[[dict[str, np.ndarray], dict[str, Any]], Callable[[np.ndarray], np.ndarray]]


def load(path: str) -> dict[str, np.ndarray]:
    with np.load(path) as npz:
        return {key: npz[key] for key in npz.files}


def run(fit: Fit, packages: tuple[str, ...]) -> None:
    """The whole worker: fit on the dataset of ``argv``, report, serve, refit on request.

    ``fit(data, settings)`` returns the greedy function (observations (B, n) -> indices (B,));
    its wall time and the ``packages``' versions go into every JSON line.
    """
    if len(sys.argv) != 3:
        raise SystemExit(f"usage: {sys.argv[0]} DATASET.npz SETTINGS_JSON")
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # the peer's prints and progress bars land in the log, not in the protocol
    sys.stdout = sys.stderr
    settings = json.loads(sys.argv[2])
    found = versions(*packages)

    def fit_and_report(path: str) -> Callable[[np.ndarray], np.ndarray]:
        data = load(path)
        started = time.perf_counter()
        greedy = fit(data, settings)
        info = {"fit_s": time.perf_counter() - started, "transitions": len(data["state"])}
        out.write((json.dumps({**info, "versions": found}) + "\n").encode())
        out.flush()
        return greedy

    greedy = fit_and_report(sys.argv[1])
    stdin = sys.stdin.buffer
    while True:
        header = stdin.read(16)
        if len(header) < 16:
            return
        rows, cols = struct.unpack("<qq", header)
        if rows == 0:
            return
        if rows == -1:
            greedy = fit_and_report(stdin.read(cols).decode())
            continue
        obs = np.frombuffer(stdin.read(8 * rows * cols), dtype="<f8").reshape(rows, cols)
        index = np.asarray(greedy(obs), dtype="<i8").reshape(rows)
        out.write(index.tobytes())
        out.flush()
