"""One-step look-ahead with the plant model, and the state-value learners built on it.

Neural fitted value iteration (Riedmiller et al. 2009, sect. 3.2.1) and the model-based neural
fitted policy iteration (sect. 3.2.3) learn a state-value (cost-to-go) function J(s) and act
greedily on it through the model (Riedmiller et al. 2009, eqs. 2 and 7):

    pi(s) = argmin_a  c(s, a, s'_a) + gamma J(s'_a),    s'_a = model(s, a)

with the task's own rules for the end of a transition, the same as NFQ's targets:

* s'_a in S- (failure):               value = C- (the task's ``failure_cost``)
* s'_a in S+ under TG (goal-terminal): value = c(s, a, s'_a)
* otherwise:                          value = c(s, a, s'_a) + gamma J(s'_a)

The model is the task's plant stepped without the task's input noise or exogenous changes: the
deterministic p_ss'(a) of Riedmiller et al. 2009, as case study I uses the known soccer-server model
with an idle opponent (sect. 4.3). For a stochastic task the look-ahead therefore plans for the
noise-free plant.

The look-ahead needs the plant state: the value function is defined on states, and the model
steps states. A task whose controller sees something else (``task.observe`` set: history
features, a Gym observation) is refused with :func:`require_state_observation`.

This module also holds what NFVI and NFPI share beyond the controller: the value network's
settings (:class:`ValueNetworkConfig`), its construction and fitting, and the learner base
:class:`LookAheadLearner` (controllers, exploration, named networks).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import get_args

import numpy as np
import torch

from loopfit.control.base import DiscreteController
from loopfit.learn.base import BatchLearner, epsilon_greedy
from loopfit.learn.fitting import RpropConfig, RpropFitter
from loopfit.learn.network import MLP, Activation, MLPSpec
from loopfit.tasks.base import Task

ValueFunction = Callable[[np.ndarray], np.ndarray]
"""Maps plant states (B, n) to their estimated path costs J(s), shape (B,)."""


def require_state_observation(task: Task, who: str) -> None:
    """Raise ``ValueError`` unless the controller of ``task`` observes the plant state itself.

    One-step look-ahead evaluates J on the model's successor *states* and the greedy controller
    is handed observations, so the two must be the same (``task.observe is None``).
    """
    if task.observe is not None:
        raise ValueError(
            f"{who} looks ahead with the plant model and needs the observation to be the plant "
            f"state, but task {task.name!r} maps states to other observations (task.observe is "
            "set); use a task that observes its state, or a model-free learner (NFQ, or NFPI "
            "with mode='rollouts')"
        )


class NetworkValue:
    """J(s) of a value network with one (sigmoid) output: states (B, n) -> (B,) float64."""

    def __init__(self, net: MLP) -> None:
        if net.spec.outputs != 1:
            raise ValueError(
                f"a value network has one output, got a network with {net.spec.outputs}"
            )
        self.net = net

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return self.net.predict(states)[:, 0].astype(np.float64)


def action_values(task: Task, value: ValueFunction, states: np.ndarray) -> np.ndarray:
    """One-step look-ahead values of every action, shape (B, K) for states (B, n).

    All B x K successors are computed in one batched ``task.plant.step``; J is evaluated only on
    the successors that do not end the episode (see the module docstring for the rules).

    Raises
    ------
    FloatingPointError
        When the model returns a non-finite successor (naming the state and the action).
    """
    x = np.asarray(states, dtype=np.float64)
    plant = task.plant
    if x.ndim != 2 or x.shape[1] != plant.state_dim:
        raise ValueError(
            f"states must have shape (B, {plant.state_dim}) ({', '.join(plant.state_names)}), "
            f"got {x.shape}"
        )
    B, K = len(x), task.n_actions
    x_rep = np.repeat(x, K, axis=0)
    u_rep = np.tile(task.actions, (B, 1))
    x_next = plant.step(x_rep, u_rep)
    finite = np.all(np.isfinite(x_next), axis=1)
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        raise FloatingPointError(
            f"the model's successor of state {x_rep[bad].tolist()} under action "
            f"{u_rep[bad].tolist()} is not finite: {x_next[bad].tolist()}"
        )
    outcome = task.outcome(x_rep, u_rep, x_next)
    values = np.array(outcome.cost, dtype=np.float64)
    bootstrap = ~outcome.terminal
    if bootstrap.any():
        values[bootstrap] += task.gamma * np.asarray(value(x_next[bootstrap]), dtype=np.float64)
    values[outcome.failure] = task.failure_cost
    return values.reshape(B, K)


class LookAheadController(DiscreteController):
    """Greedy one-step look-ahead on a state-value function: argmin_k of :func:`action_values`.

    ``value`` is a value network (one output) or any callable mapping states (B, n) to (B,).
    The observations the controller is given are plant states (checked at construction). Ties
    go to the lowest action index.
    """

    def __init__(self, task: Task, value: MLP | ValueFunction) -> None:
        require_state_observation(task, "the look-ahead controller")
        super().__init__(task.actions)
        self.task = task
        self.net = value if isinstance(value, MLP) else None
        self.value: ValueFunction = NetworkValue(value) if isinstance(value, MLP) else value

    def action_values(self, observations: np.ndarray) -> np.ndarray:
        """Look-ahead values (B, K) of every action in the observed states."""
        return action_values(self.task, self.value, observations)

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        return self.action_values(observations).argmin(axis=1)


# -- the value network shared by NFVI and NFPI ------------------------------------------------
@dataclass(frozen=True)
class ValueNetworkConfig:
    """Settings of a learner's network and its fitting (the base of NFVI's and NFPI's configs).

    hidden
        Hidden layer sizes. Case study I of Riedmiller et al. 2009 (sect. 4.4) uses one hidden layer
        of 18 sigmoid units (9:18:1).
    hidden_activation
        ``"sigmoid"`` (Riedmiller et al. 2009), ``"tanh"``, ``"relu"`` or ``"linear"``; the output
        is a sigmoid (path costs lie in [0, C-] = [0, 1], Riedmiller et al. 2009, sect. 3.3).
    init_range
        Initial weights from U[-init_range, init_range].
    rprop
        Full-batch Rprop settings for every fit ("Rprop using default parameters", Riedmiller et al.
        2009 sect. 4.4); 300 epochs per iteration by default.
    reinitialise
        Draw fresh weights before every fit instead of continuing from the last ones.
    """

    hidden: tuple[int, ...] = (18,)
    hidden_activation: str = "sigmoid"
    init_range: float = 0.5
    rprop: RpropConfig = field(default_factory=RpropConfig)
    reinitialise: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if not self.hidden or any(h < 1 for h in self.hidden):
            raise ValueError(f"hidden must list one or more layer sizes >= 1, got {self.hidden}")
        valid = get_args(Activation)
        if self.hidden_activation not in valid:
            raise ValueError(
                f"hidden_activation must be one of {', '.join(valid)}, "
                f"got {self.hidden_activation!r}"
            )
        if not self.init_range > 0:
            raise ValueError(f"init_range must be positive, got {self.init_range!r}")

    def network(self, inputs: int, generator: torch.Generator) -> MLP:
        """A freshly initialised network with ``inputs`` inputs and one sigmoid output."""
        spec = MLPSpec(
            inputs=inputs,
            hidden=self.hidden,
            outputs=1,
            hidden_activation=self.hidden_activation,  # type: ignore[arg-type]
            output_activation="sigmoid",
            init_range=self.init_range,
        )
        return MLP(spec, generator)


def fit_network(
    net: MLP,
    fitter: RpropFitter,
    inputs: np.ndarray,
    targets: np.ndarray,
    reinitialise: bool,
    generator: torch.Generator,
) -> float:
    """Fit ``net`` in place to one pattern set; returns the final MSE.

    The input scaling is set from the pattern set (zero mean, unit standard deviation, Riedmiller et
    al. 2009), keeping the network's function unless it is re-initialised first.
    """
    if reinitialise:
        net.reset_parameters(generator)
    net.set_input_scaling(inputs.mean(0), inputs.std(0), keep_function=not reinitialise)
    return fitter.fit(net, inputs, targets).final_mse


class LookAheadLearner(BatchLearner):
    """A batch learner whose policy is the look-ahead on a state-value network ``net``.

    Subclasses build the pattern sets (:meth:`iterate`); this base provides the controllers and
    the named network ``"value"`` (stored as ``network.safetensors`` in a run directory).
    """

    model_based = True
    net: MLP

    def state_values(self, states: np.ndarray) -> np.ndarray:
        """J(s) (B,) of the current network for plant states (B, n)."""
        return NetworkValue(self.net)(states)

    def controller(self) -> DiscreteController:
        """The look-ahead policy of the current network (a snapshot: later learning leaves it)."""
        return LookAheadController(self.task, self.net.copy())

    def exploring_controller(
        self, exploration: float, rng: np.random.Generator
    ) -> DiscreteController:
        """Greedy, or epsilon-greedy over the discrete actions with ``exploration`` as epsilon."""
        return epsilon_greedy(self.controller(), exploration, rng)

    def networks(self) -> dict[str, MLP]:
        return {"value": self.net}

    def load_networks(self, networks: dict[str, MLP]) -> None:
        self.net = _value_network(networks, self.task)

    @classmethod
    def controller_from_networks(cls, task: Task, networks: dict[str, MLP]) -> DiscreteController:
        return LookAheadController(task, _value_network(networks, task))


def _value_network(networks: dict[str, MLP], task: Task) -> MLP:
    if "value" not in networks:
        raise KeyError(f"expected a network named 'value', got {sorted(networks)}")
    net = networks["value"]
    if net.spec.inputs != task.plant.state_dim or net.spec.outputs != 1:
        raise ValueError(
            f"the value network has {net.spec.inputs} inputs and {net.spec.outputs} outputs; "
            f"task {task.name!r} needs {task.plant.state_dim} inputs (its state) and 1 output"
        )
    return net
