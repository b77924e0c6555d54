"""Model files: a stored network loads back whole; a file that is not one, or one whose
weights are not finite, is refused with one error naming it, before a network is built."""

import json

import pytest
import torch
from safetensors.torch import save_file

from loopfit.learn.models import load_model
from loopfit.learn.network import MLP, MLPSpec

SCALING = {"input_mean": torch.zeros(2), "input_std": torch.ones(2)}


def _spec(**fields) -> dict[str, str]:
    return {"spec": json.dumps({"inputs": 2, "hidden": [5, 5], **fields})}


def _nan_network(path):
    net = MLP(MLPSpec(inputs=2))
    net.theta[3] = float("nan")
    net.save(path)


BAD_FILES = {
    "empty": (lambda p: p.write_bytes(b""), "is not a readable safetensors file"),
    "garbage": (
        lambda p: p.write_bytes(b"\x10" + b"\x00" * 7 + b"not a header"),
        "is not a readable safetensors file",
    ),
    "nan weights": (_nan_network, "hold NaN or inf values"),
    "a spec of 9 million parameters over 46 stored": (
        lambda p: save_file(
            {"theta": torch.zeros(46), **SCALING}, str(p), metadata=_spec(hidden=[3000, 3000])
        ),
        "needs 9015001 parameters, the file holds",
    ),
    "a spec that is not JSON": (
        lambda p: save_file({"theta": torch.zeros(51), **SCALING}, str(p), {"spec": "{"}),
        "network spec is not valid",
    ),
    "a spec with an unknown field": (
        lambda p: save_file({"theta": torch.zeros(46), **SCALING}, str(p), _spec(colour=1)),
        "network spec is not valid",
    ),
    "no parameters": (
        lambda p: save_file(SCALING, str(p), _spec()),
        r"lacks \[.theta.\]",
    ),
    "zero std": (
        lambda p: save_file(
            {"theta": torch.zeros(51), "input_mean": torch.zeros(2), "input_std": torch.zeros(2)},
            str(p),
            _spec(),
        ),
        "std <= 0",
    ),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_a_bad_model_file_is_one_error_naming_it(tmp_path, case):
    write, message = BAD_FILES[case]
    path = tmp_path / "network.safetensors"
    write(path)
    with pytest.raises(ValueError, match=message) as raised:
        load_model(path)
    assert str(path) in str(raised.value) and "\n" not in str(raised.value)


def test_a_stored_network_loads_back_whole(tmp_path):
    net = MLP(MLPSpec(inputs=2, hidden=(3,)))
    net.set_input_scaling([1.0, 2.0], [3.0, 4.0])
    net.save(tmp_path / "n.safetensors")
    back = load_model(tmp_path / "n.safetensors")
    assert back.spec == net.spec
    torch.testing.assert_close(back.theta, net.theta)
    torch.testing.assert_close(back.input_std, net.input_std)
    with pytest.raises(FileNotFoundError, match="no model file"):
        load_model(tmp_path / "none.safetensors")
