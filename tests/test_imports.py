"""Every loopfit module imports on its own, as the first loopfit module of a fresh interpreter.

An import cycle (``loopfit.loop`` -> ``loopfit.control`` -> ``loopfit.learn.pid_tuning`` ->
``loopfit.loop``) fails only when a module of the cycle is imported first: a script that began
with ``from loopfit.metrics import response_metrics`` once did, while the test suite, which
imports ``loopfit`` through other modules first, passed.
"""

from __future__ import annotations

import subprocess
import sys

PEER_WORKERS = "loopfit.peers.workers."
"""Scripts that run inside a peer's own environment, beside their ``_protocol`` module."""

SCRIPT = f"""
import importlib, pkgutil, sys
import loopfit
names = [m.name for m in pkgutil.walk_packages(loopfit.__path__, "loopfit.")]
failed = []
for name in names:
    if name.startswith({PEER_WORKERS!r}):
        continue
    for key in [k for k in sys.modules if k == "loopfit" or k.startswith("loopfit.")]:
        del sys.modules[key]
    try:
        importlib.import_module(name)
    except Exception as error:
        failed.append(f"{{name}}: {{error!r}}")
print(len(names))
print("\\n".join(failed))
sys.exit(1 if failed else 0)
"""


def test_every_module_imports_first() -> None:
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert int(result.stdout.split()[0]) > 50  # the walk found the package's modules
