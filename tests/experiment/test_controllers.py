"""Controller specs: one parser for compare, collect and the prior of a learning run."""

import pytest

from loopfit.experiment import ControllerSpec, LearnConfig


@pytest.mark.parametrize(
    ("text", "spec"),
    [
        ("lqr", ControllerSpec("lqr")),
        ("linear", ControllerSpec("linear")),
        ("analytic", ControllerSpec("analytic")),
        ("pid", ControllerSpec("pid")),
        ("pid:gains.json", ControllerSpec("pid", "gains.json")),
        ("run:runs/a", ControllerSpec("run", "runs/a", "best")),
        ("run:runs/a:latest", ControllerSpec("run", "runs/a", "latest")),
    ],
)
def test_specs_parse_and_print_back(text, spec):
    assert ControllerSpec.parse(text) == spec
    assert ControllerSpec.parse(str(spec)) == spec


def test_collection_specs_and_unknown_ones_name_the_valid_specs():
    assert ControllerSpec.parse("random", collection=True) == ControllerSpec("random")
    assert ControllerSpec.parse("uniform", collection=True).kind == "uniform"
    with pytest.raises(ValueError, match=r"unknown controller 'random'; valid: lqr, linear"):
        ControllerSpec.parse("random")
    with pytest.raises(ValueError, match="valid: random, uniform, lqr"):
        ControllerSpec.parse("mpc", collection=True)
    for bad in ("lqr:x", "run", "run:"):
        with pytest.raises(ValueError, match="unknown controller"):
            ControllerSpec.parse(bad)
    with pytest.raises(ValueError, match="best or latest, got 'newest'"):
        ControllerSpec.parse("run:runs/a:newest")


def test_a_learning_runs_prior_is_checked_when_configured():
    with pytest.raises(ValueError, match="unknown controller 'lqrr'"):
        LearnConfig(prior="lqrr", prior_episodes=1)
