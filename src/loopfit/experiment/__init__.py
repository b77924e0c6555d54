"""Experiments: configurations, the outer learning loop, run directories, data collection.

Modules: ``config`` (:class:`LearnConfig`), ``rundir`` (the run directory format),
``controllers`` (controller spec strings), ``rounds`` (collection rounds, growing starts,
priors), ``run`` (the learning loop), ``lockstep`` (trials advanced together), ``offline``
(learning from stored transitions), ``collect`` (collecting a dataset), ``compare``
(controllers side by side), ``tensorboard``.
"""

from loopfit.experiment.collect import Collection, collect
from loopfit.experiment.config import LearnConfig
from loopfit.experiment.controllers import ControllerSpec
from loopfit.experiment.lockstep import learn_many
from loopfit.experiment.offline import learn_offline
from loopfit.experiment.run import learn
from loopfit.experiment.rundir import LearnSummary, PolicyRecord, RunDirectory

__all__ = [
    "Collection",
    "ControllerSpec",
    "LearnConfig",
    "LearnSummary",
    "PolicyRecord",
    "RunDirectory",
    "collect",
    "learn",
    "learn_many",
    "learn_offline",
]
