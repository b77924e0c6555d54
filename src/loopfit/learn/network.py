"""Multilayer perceptrons with flat parameters, built-in input scaling and safe storage.

The NFQ networks are small (5-5-5-1 in Riedmiller 2005) and are fitted on tens of thousands of
patterns for hundreds of full-batch epochs, so the parameters live in one flat float32 tensor (one
Rprop state, views per layer) and the fitting code in :mod:`loopfit.learn.fitting` backpropagates by
hand in a (features, patterns) layout. Inputs are normalised to zero mean and unit standard
deviation from the data (Riedmiller et al. 2009); changing the scaling re-parametrises the first
layer so the network's function is unchanged.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from safetensors.torch import load_file, save_file

Activation = Literal["sigmoid", "tanh", "relu", "linear"]
_ACTIVATIONS = ("sigmoid", "tanh", "relu", "linear")


def activate_(name: str, z: torch.Tensor) -> torch.Tensor:
    """Apply the activation ``name`` to ``z`` in place and return it."""
    if name == "sigmoid":
        return z.sigmoid_()
    if name == "tanh":
        return z.tanh_()
    if name == "relu":
        return z.relu_()
    return z


@dataclass(frozen=True)
class MLPSpec:
    """Topology and activations of an MLP, e.g. the NFQ 2005 5-5-5-1 sigmoid network.

    ``init_range`` r draws initial weights and biases from U[-r, r] (NFQ 2005 uses 0.5).
    """

    inputs: int
    hidden: tuple[int, ...] = (5, 5)
    outputs: int = 1
    hidden_activation: Activation = "sigmoid"
    output_activation: Activation = "sigmoid"
    init_range: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.inputs < 1 or self.outputs < 1 or any(h < 1 for h in self.hidden):
            raise ValueError(f"layer sizes must be >= 1, got {self.topology}")
        for name in ("hidden_activation", "output_activation"):
            if getattr(self, name) not in _ACTIVATIONS:
                raise ValueError(
                    f"unknown {name} {getattr(self, name)!r}; valid: {', '.join(_ACTIVATIONS)}"
                )
        if not self.init_range > 0:
            raise ValueError(f"init_range must be positive, got {self.init_range!r}")

    @property
    def topology(self) -> tuple[int, ...]:
        return (self.inputs, *self.hidden, self.outputs)

    @property
    def n_parameters(self) -> int:
        sizes = self.topology
        return sum(o * i + o for i, o in zip(sizes[:-1], sizes[1:], strict=True))

    def activations(self) -> list[str]:
        return [self.hidden_activation] * len(self.hidden) + [self.output_activation]


def safetensors_metadata(path: str | Path) -> dict[str, str]:
    """The metadata of the safetensors file at ``path``; an error naming the file when it is
    missing or is not a safetensors file (empty, truncated, another format)."""
    from safetensors import safe_open

    if not Path(path).is_file():
        raise FileNotFoundError(f"no model file at {path}")
    try:
        with safe_open(str(path), framework="numpy") as f:
            return f.metadata() or {}
    except Exception as e:  # safetensors raises its own SafetensorError for a bad header
        raise ValueError(f"{path} is not a readable safetensors file ({e})") from None


class MLP:
    """A fully connected network on normalised inputs; parameters in one flat tensor."""

    def __init__(self, spec: MLPSpec, generator: torch.Generator | None = None) -> None:
        self.spec = spec
        self.theta = torch.zeros(spec.n_parameters, dtype=torch.float32)
        self.input_mean = torch.zeros(spec.inputs, dtype=torch.float32)
        self.input_std = torch.ones(spec.inputs, dtype=torch.float32)
        self.reset_parameters(generator)

    def reset_parameters(self, generator: torch.Generator | None = None) -> None:
        r = self.spec.init_range
        self.theta.copy_((torch.rand(len(self.theta), generator=generator) * 2 - 1) * r)

    def layers(self, flat: torch.Tensor | None = None) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """(W, b) views per layer into ``flat`` (default: the parameters); W is (out, in)."""
        flat = self.theta if flat is None else flat
        out, k = [], 0
        sizes = self.spec.topology
        for i, o in zip(sizes[:-1], sizes[1:], strict=True):
            W = flat[k : k + o * i].view(o, i)
            k += o * i
            b = flat[k : k + o]
            k += o
            out.append((W, b))
        return out

    # -- inference ------------------------------------------------------------------------
    def normalise(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.input_mean) / self.input_std

    @torch.no_grad()
    def forward_normalised(self, z: torch.Tensor) -> torch.Tensor:
        """Outputs (B, outputs) for already normalised inputs z (B, inputs)."""
        h = z
        for (W, b), act in zip(self.layers(), self.spec.activations(), strict=True):
            h = activate_(act, torch.addmm(b, h, W.T))
        return h

    def forward(self, x: torch.Tensor, theta: torch.Tensor | None = None) -> torch.Tensor:
        """Differentiable outputs (B, outputs) for raw inputs ``x`` (B, inputs).

        Autograd flows into ``x`` and into ``theta`` (default: the parameters; pass a tensor
        with ``requires_grad`` to train with a torch optimiser, as the online learners do).
        Nothing is done in place.
        """
        h = self.normalise(x)
        for (W, b), act in zip(self.layers(theta), self.spec.activations(), strict=True):
            h = torch.addmm(b, h, W.T)
            if act == "sigmoid":
                h = torch.sigmoid(h)
            elif act == "tanh":
                h = torch.tanh(h)
            elif act == "relu":
                h = torch.relu(h)
        return h

    def predict(self, x: np.ndarray | torch.Tensor) -> np.ndarray:
        """Network outputs (B, outputs) for raw inputs x (B, inputs)."""
        t = torch.as_tensor(np.asarray(x, dtype=np.float32))
        if t.ndim != 2 or t.shape[1] != self.spec.inputs:
            raise ValueError(
                f"inputs must have shape (B, {self.spec.inputs}), got {tuple(t.shape)}"
            )
        return self.forward_normalised(self.normalise(t)).numpy()

    # -- input scaling --------------------------------------------------------------------
    def set_input_scaling(self, mean: np.ndarray, std: np.ndarray, keep_function: bool = True):
        """Use new input statistics; with ``keep_function`` the network's outputs stay the same.

        The first layer sees z = (x - mean) / std. Changing (mean, std) to (m', s') while
        replacing W by W s' / s and b by b + W (m' - m) / s leaves W z + b unchanged.
        """
        mean_t = torch.as_tensor(np.asarray(mean, dtype=np.float32)).reshape(self.spec.inputs)
        std = np.asarray(std, dtype=np.float64)
        std_t = torch.as_tensor(np.where(std > 1e-8, std, 1.0).astype(np.float32)).reshape(
            self.spec.inputs
        )
        if keep_function:
            W, b = self.layers()[0]
            b += W @ ((mean_t - self.input_mean) / self.input_std)
            W *= std_t / self.input_std
        self.input_mean, self.input_std = mean_t, std_t

    # -- storage --------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write parameters and scaling as safetensors, the spec in the file's metadata."""
        tensors = {"theta": self.theta, "input_mean": self.input_mean, "input_std": self.input_std}
        save_file(
            {k: v.contiguous() for k, v in tensors.items()},
            str(path),
            metadata={"spec": json.dumps(asdict(self.spec))},
        )

    @classmethod
    def load(cls, path: str | Path) -> MLP:
        """The network stored at ``path`` by :meth:`save`. A file that is not one, whose spec
        does not match its parameters, or whose weights or input scaling are not finite is
        refused with an error naming the file; the spec is checked against the stored
        parameter count before any network is built from it."""
        from safetensors import safe_open

        meta = safetensors_metadata(path)
        if "spec" not in meta:
            raise ValueError(f"{path} is not a loopfit network file (no 'spec' in its metadata)")
        try:
            fields = json.loads(meta["spec"])
            fields["hidden"] = tuple(fields["hidden"])
            spec = MLPSpec(**fields)
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}: its network spec is not valid ({e})") from None
        with safe_open(str(path), framework="pt") as f:
            missing = {"theta", "input_mean", "input_std"} - set(f.keys())
            if missing:
                raise ValueError(f"{path}: the network file lacks {sorted(missing)}")
            stored = tuple(f.get_slice("theta").get_shape())
        if stored != (spec.n_parameters,):
            raise ValueError(
                f"{path}: the spec {spec.topology} needs {spec.n_parameters} parameters, "
                f"the file holds {stored}"
            )
        tensors = load_file(str(path))
        scaling = (tensors["input_mean"], tensors["input_std"])
        if any(t.shape != (spec.inputs,) for t in scaling):
            raise ValueError(f"{path}: the input scaling does not have {spec.inputs} values")
        if not all(torch.isfinite(t).all() for t in (tensors["theta"], *scaling)):
            raise ValueError(f"{path}: the network's weights or scaling hold NaN or inf values")
        if not (tensors["input_std"] > 0).all():
            raise ValueError(f"{path}: the network's input scaling has a std <= 0")
        net = cls(spec)
        net.theta.copy_(tensors["theta"])
        net.input_mean = tensors["input_mean"].clone().to(net.theta.dtype)
        net.input_std = tensors["input_std"].clone().to(net.theta.dtype)
        return net

    def assign(self, other: MLP) -> None:
        """Take ``other``'s parameters and input scaling (same spec), in place."""
        if other.spec != self.spec:
            raise ValueError(f"cannot assign a network of {other.spec} to one of {self.spec}")
        self.theta.copy_(other.theta)
        self.input_mean = other.input_mean.clone()
        self.input_std = other.input_std.clone()

    def copy(self) -> MLP:
        clone = MLP.__new__(MLP)
        clone.spec = self.spec
        clone.theta = self.theta.clone()
        clone.input_mean = self.input_mean.clone()
        clone.input_std = self.input_std.clone()
        return clone
