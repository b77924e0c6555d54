"""TensorBoard logging of a learning run's metrics rows."""

import csv

import pytest

from loopfit.experiment import LearnConfig, RunDirectory, learn
from loopfit.learn import NFQConfig, RpropConfig

pytest.importorskip("tensorboard")


def test_every_metrics_row_is_logged_as_scalars(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = LearnConfig(
        task="pole-balance", episodes=3, seed=1, settings=NFQConfig(rprop=RpropConfig(epochs=10))
    )
    learn(config, tmp_path / "run", tensorboard=tmp_path / "tb")
    events = EventAccumulator(str(tmp_path / "tb"))
    events.Reload()
    tags = events.Tags()["scalars"]
    assert {"loopfit/episode_cost", "loopfit/eval_failures", "loopfit/nfq_mse"} <= set(tags)
    with open(RunDirectory(tmp_path / "run").metrics, newline="") as f:
        rows = list(csv.DictReader(f))
    logged = events.Scalars("loopfit/episode_cost")
    assert [e.step for e in logged] == [int(r["episode"]) for r in rows]
    assert [e.value for e in logged] == pytest.approx([float(r["episode_cost"]) for r in rows])
