"""Per-episode metrics of a learning run as TensorBoard scalars (the optional extra).

``loopfit learn TASK --tensorboard DIR`` (or ``learn(..., tensorboard=DIR)``) writes every row
of ``metrics.csv`` also as scalars ``loopfit/<column>`` at step = episode, so ``tensorboard
--logdir DIR`` shows cost, evaluation and fitting error live. Needs the ``tensorboard``
package (``pip install 'loopfit[tensorboard]'``); ``metrics.csv`` stays the record.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any


class TensorBoardLog:
    """Writes metrics rows as scalars through ``torch.utils.tensorboard.SummaryWriter``."""

    def __init__(self, folder: str | Path) -> None:
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError as e:  # torch raises this when the tensorboard package is missing
            raise ImportError(
                "TensorBoard logging needs the tensorboard package, which is not installed"
            ) from e
        self.folder = Path(folder)
        self._writer = SummaryWriter(log_dir=str(self.folder))

    def write(self, row: dict[str, Any]) -> None:
        """Every finite numeric (or boolean) value of ``row`` at step ``row["episode"]``."""
        step = int(row["episode"])
        for name, value in row.items():
            if name == "episode" or isinstance(value, str) or value is None:
                continue
            number = float(value)
            if math.isfinite(number):
                self._writer.add_scalar(f"loopfit/{name}", number, global_step=step)
        self._writer.flush()

    def close(self) -> None:
        self._writer.close()
