"""Experiments: configurations, the outer learning loop, run directories, data collection."""

from loopfit.experiment.collect import Collection, collect
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.offline import learn_offline
from loopfit.experiment.run import LearnSummary, PolicyRecord, RunDirectory, learn

__all__ = [
    "Collection",
    "LearnConfig",
    "LearnSummary",
    "PolicyRecord",
    "RunDirectory",
    "collect",
    "learn",
    "learn_offline",
]
