"""Learners: networks, the shared batch fitting (Rprop, Adam) and the NFQ family.

``NFQ`` (discrete actions, Q of state and action), ``NFQCA`` (continuous actions: a critic
and a policy network), ``NFVI`` (fitted value iteration with the
plant model) and ``NFPI`` (fitted policy iteration, model-based or with rollouts) are
:class:`BatchLearner` s, built by name with :func:`make_learner` (``nfq``, ``nfqca``, ``nfvi``,
``nfpi``). The online baselines ``QLearning``, ``SARSA``, ``RBFQLearning``, ``REINFORCE`` and
``DDPG`` (``qlearning``, ``sarsa``, ``rbfq``, ``reinforce``, ``ddpg``) are
:class:`~loopfit.learn.online.OnlineLearner` s of the same loop (docs/online.md).
``FittedQEvaluation`` (:mod:`loopfit.learn.fqe`) estimates a given policy's path cost from
stored transitions, to choose among offline policies (:func:`rank_policies`).
:func:`tune_pid` tunes a PID's gains with a genetic algorithm on simulated episodes
(:mod:`loopfit.learn.pid_tuning`).
"""

from loopfit.control.tabular import TabularPolicy
from loopfit.learn.base import BatchLearner
from loopfit.learn.ddpg import DDPG, DDPGConfig
from loopfit.learn.discretise import DiscretiserSettings, StateDiscretiser
from loopfit.learn.fitting import AdamConfig, AdamFitter, FitResult, RpropConfig, RpropFitter
from loopfit.learn.fqe import FittedQEvaluation, evaluate_offline, rank_policies
from loopfit.learn.lookahead import LookAheadController
from loopfit.learn.network import MLP, MLPSpec
from loopfit.learn.nfq import NFQ, GreedyQController, NFQConfig, q_all_actions
from loopfit.learn.nfqca import NFQCA, NFQCAConfig, PolicyController
from loopfit.learn.noise import GaussianNoise, NoiseConfig, OrnsteinUhlenbeckNoise
from loopfit.learn.pid_tuning import GAConfig, GAResult, genetic_algorithm, tune_pid
from loopfit.learn.policy_iteration import NFPI, NFPIConfig
from loopfit.learn.rbf_q import RBFFeatures, RBFQConfig, RBFQController, RBFQLearning
from loopfit.learn.registry import LEARNERS, learner_class, make_learner
from loopfit.learn.reinforce import REINFORCE, REINFORCEConfig, SoftmaxPolicy
from loopfit.learn.tabular import SARSA, QLearning, TabularConfig
from loopfit.learn.value_iteration import NFVI, NFVIConfig

__all__ = [
    "DDPG",
    "LEARNERS",
    "MLP",
    "NFPI",
    "NFQ",
    "NFQCA",
    "NFVI",
    "REINFORCE",
    "SARSA",
    "AdamConfig",
    "AdamFitter",
    "BatchLearner",
    "DDPGConfig",
    "DiscretiserSettings",
    "FitResult",
    "FittedQEvaluation",
    "GAConfig",
    "GAResult",
    "GaussianNoise",
    "GreedyQController",
    "LookAheadController",
    "MLPSpec",
    "NFPIConfig",
    "NFQCAConfig",
    "NFQConfig",
    "NFVIConfig",
    "NoiseConfig",
    "OrnsteinUhlenbeckNoise",
    "PolicyController",
    "QLearning",
    "RBFFeatures",
    "RBFQConfig",
    "RBFQController",
    "RBFQLearning",
    "REINFORCEConfig",
    "RpropConfig",
    "RpropFitter",
    "SoftmaxPolicy",
    "StateDiscretiser",
    "TabularConfig",
    "TabularPolicy",
    "evaluate_offline",
    "genetic_algorithm",
    "learner_class",
    "make_learner",
    "q_all_actions",
    "rank_policies",
    "tune_pid",
]
