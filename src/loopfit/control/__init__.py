"""Controllers: the batched interface, PID, linear state feedback, LQR, random and greedy."""

from loopfit.control.base import (
    ConstantController,
    Controller,
    DiscreteController,
    EpsilonGreedy,
    NearestAction,
    RandomController,
    UniformRandomController,
)
from loopfit.control.linear import LinearStateFeedback, nfq2005_cartpole_controller
from loopfit.control.lqr import LQRDesign, design_lqr
from loopfit.control.multipoint import MultiPointController, bang_bang
from loopfit.control.pid import PID, PIDChannel, PIDSetup

__all__ = [
    "PID",
    "ConstantController",
    "Controller",
    "DiscreteController",
    "EpsilonGreedy",
    "LQRDesign",
    "LinearStateFeedback",
    "MultiPointController",
    "NearestAction",
    "PIDChannel",
    "PIDSetup",
    "RandomController",
    "UniformRandomController",
    "bang_bang",
    "design_lqr",
    "nfq2005_cartpole_controller",
]
