"""Controllers: the batched interface, PID, linear state feedback, LQR, random and greedy.

Importing the package registers every designed controller kind (:mod:`loopfit.control.designed`).
"""

from loopfit.control.analytic import CstrLinearisingController, MaglevScheduledLQR
from loopfit.control.base import (
    ConstantController,
    Controller,
    DiscreteController,
    EpsilonGreedy,
    NearestAction,
    RandomController,
    StackedController,
    StackedDiscreteController,
    UniformRandomController,
    stack_controllers,
)
from loopfit.control.designed import designed_controller, register_designed
from loopfit.control.linear import LinearStateFeedback, nfq2005_cartpole_controller
from loopfit.control.lqr import LQRDesign, design_lqr
from loopfit.control.multipoint import MultiPointController, bang_bang
from loopfit.control.pid import PID, PIDChannel, PIDSetup

__all__ = [
    "PID",
    "ConstantController",
    "Controller",
    "CstrLinearisingController",
    "DiscreteController",
    "EpsilonGreedy",
    "LQRDesign",
    "LinearStateFeedback",
    "MaglevScheduledLQR",
    "MultiPointController",
    "NearestAction",
    "PIDChannel",
    "PIDSetup",
    "RandomController",
    "StackedController",
    "StackedDiscreteController",
    "UniformRandomController",
    "bang_bang",
    "design_lqr",
    "designed_controller",
    "nfq2005_cartpole_controller",
    "register_designed",
    "stack_controllers",
]
