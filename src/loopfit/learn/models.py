"""Stored models of any learner: MLPs and named-array models in one file format.

A run directory keeps every learner's models as safetensors files. An :class:`~loopfit.learn.
network.MLP` writes its parameters with its spec in the metadata; an :class:`ArrayModel`
(a Q table, the weights of a linear Q on random features, ...) writes named numpy arrays with
``kind`` and JSON settings in the metadata. :func:`load_model` reads either.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from loopfit.learn.network import MLP, safetensors_metadata


@dataclass
class ArrayModel:
    """Named float64 arrays and JSON-serialisable settings, stored as one safetensors file.

    ``kind`` names what the arrays are (``"q-table"``, ``"rbf-q"``); the learner that wrote
    the model rebuilds its controller from it (``controller_from_networks``).
    """

    kind: str
    arrays: dict[str, np.ndarray]
    settings: dict[str, Any] = field(default_factory=dict)

    def save(self, path: str | Path) -> None:
        from safetensors.numpy import save_file

        save_file(
            {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in self.arrays.items()},
            str(path),
            metadata={"kind": self.kind, "settings": json.dumps(self.settings)},
        )

    @classmethod
    def load(cls, path: str | Path) -> ArrayModel:
        from safetensors.numpy import load_file

        meta = safetensors_metadata(path)
        if "kind" not in meta:
            raise ValueError(f"{path} is not a loopfit array model (no 'kind' in its metadata)")
        return cls(meta["kind"], dict(load_file(str(path))), json.loads(meta.get("settings", "{}")))

    def copy(self) -> ArrayModel:
        return ArrayModel(
            self.kind, {k: v.copy() for k, v in self.arrays.items()}, dict(self.settings)
        )


#: what a learner's ``networks()`` may hold
Model = MLP | ArrayModel


def load_model(path: str | Path) -> Model:
    """The MLP or :class:`ArrayModel` stored at ``path`` (told apart by the file's metadata)."""
    meta = safetensors_metadata(path)
    if "spec" in meta:
        return MLP.load(path)
    if "kind" in meta:
        return ArrayModel.load(path)
    raise ValueError(f"{path} is neither a loopfit network nor an array model")
