"""Chemical reactor (CSTR): an exothermic first-order reaction in a cooled stirred tank.

Description
    The "Control of a chemical reaction by heating/cooling" case study of Riedmiller, Neural RL for
    Control (lecture slides) (x1 concentration, x2 temperature in the reactor, measured; goal: keep
    a temperature; actions change the external heating/cooling by -0.05, 0 or +0.05). The slides
    give no model. This is the classic dimensionless CSTR of Uppal, Ray & Poore (1974) "On the
    dynamic behavior of continuous stirred tank reactors" (Chem. Eng. Sci. 29, 967-985) with the
    parameter set of Hoo & Kantor (1985) "An exothermic continuous stirred tank reactor is feedback
    equivalent to a linear system" (Chem. Eng. Commun. 37, 1-10), the model of many
    nonlinear-control studies: with the coolant at the feed temperature it has three steady states,
    the middle one unstable.

State (dimensionless)
    ``x1`` reactant concentration c_A / c_Af [-] (1 - conversion); ``x2`` reactor temperature
    (T - T_f) gamma / T_f [-]; ``h`` heating/cooling variable, the dimensionless coolant
    (jacket) temperature (T_c - T_f) gamma / T_f [-]. ``h`` is the integrating input of the slides:
    it is a state that each action increments.

Input
    ``dh`` change of the heating/cooling variable per control cycle [-] (the slides: -0.05, 0,
    +0.05). At the start of each cycle h <- clip(h + dh, -h_max,
    h_max), then h is held while the reactor evolves over the cycle; :meth:`Cstr.step` does this
    exactly (a jump, not a ramp).

Dynamics (time in units of the residence time V/q)
    r(x1, x2) = Da x1 exp(x2 / (1 + x2 / gamma))          reaction rate
    x1_dot    = 1 - x1 - r
    x2_dot    = -x2 + B r - beta (x2 - h)
    h_dot     = 0 (between the cycles' increments)
    Steady states for a given h: x1 = 1 / (1 + Da kappa(x2)), kappa(x2) = exp(x2/(1 + x2/gamma)),
    and x2 solves -x2 + B Da x1 kappa(x2) - beta (x2 - h) = 0. At h = 0 they are
    (x1, x2) = (0.856, 0.886), (0.553, 2.752) (unstable, eigenvalues -0.84 and +0.49) and
    (0.235, 4.705).

Parameters
    Damkoehler number Da = 0.072, activation energy gamma = 20, heat of reaction B = 8, heat
    transfer coefficient beta = 0.3 (Hoo & Kantor 1985; the same set in many later NMPC
    benchmarks). Heating limit h_max = 2 (our choice). Control period dt = 0.1 residence times
    (our choice; the slides are silent). RK4 with 2 substeps (checked against 64 in the tests).

Tasks/Costs
    ``cstr-temperature`` (loopfit.tasks.cstr): hold x2 at the unstable middle steady state
    2.752 +- 0.05 (NoTG), the slides' 0/1 cost scaled to c_trans = 0.01.

Start
    See the task.

End
    Failure when the temperature leaves [0, 6] (see the task); x1 stays in [0, 1] by itself.

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np
from scipy.optimize import brentq

from loopfit.plants.base import Integrator, Plant, Variable


@dataclass(frozen=True)
class CstrParams:
    """Dimensionless CSTR parameters (Hoo & Kantor 1985) and the heating limit."""

    damkoehler: float = 0.072
    activation_energy: float = 20.0
    heat_of_reaction: float = 8.0
    heat_transfer: float = 0.3
    heating_limit: float = 2.0

    def __post_init__(self) -> None:
        for name, value in zip(self.__dataclass_fields__, astuple(self), strict=True):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"CstrParams.{name} must be a positive number, got {value!r}")

    def kappa(self, x2: np.ndarray | float) -> np.ndarray | float:
        """Arrhenius factor exp(x2 / (1 + x2 / gamma))."""
        return np.exp(x2 / (1.0 + x2 / self.activation_energy))

    def steady_states(self, h: float = 0.0, x2_max: float = 10.0) -> np.ndarray:
        """All steady states (x1, x2) for a constant heating variable ``h``, shape (k, 2).

        The energy balance with x1 eliminated is scanned on a fine grid over [-2, x2_max] and
        each sign change refined with Brent's method.
        """
        Da, B, beta = self.damkoehler, self.heat_of_reaction, self.heat_transfer

        def residual(x2: float) -> float:
            k = self.kappa(x2)
            return float(-x2 + B * Da * k / (1.0 + Da * k) - beta * (x2 - h))

        grid = np.linspace(-2.0, x2_max, 4001)
        values = np.array([residual(v) for v in grid])
        roots = [
            brentq(residual, grid[i], grid[i + 1], xtol=1e-14)
            for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)
        ]
        x2 = np.array(roots)
        return np.stack([1.0 / (1.0 + Da * self.kappa(x2)), x2], axis=1)


class Cstr(Plant):
    """CSTR plant; see the module docstring for equations, units and sources."""

    name = "cstr"
    state_variables = (
        Variable("x1", "-", "reactant concentration c_A / c_Af"),
        Variable("x2", "-", "reactor temperature, dimensionless"),
        Variable("h", "-", "heating/cooling variable (coolant temperature), dimensionless"),
    )
    input_variables = (Variable("dh", "-", "change of the heating/cooling variable per cycle"),)

    def __init__(
        self,
        params: CstrParams | None = None,
        dt_s: float = 0.1,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(params or CstrParams(), dt_s, integrator or Integrator("rk4", 2))

    @staticmethod
    def derivatives(x: np.ndarray, u: np.ndarray, params: CstrParams) -> np.ndarray:
        """Flow of (x1, x2, h) at a held heating variable; ``u`` (the increment) is not used.

        The increment acts as a jump at the start of the cycle (:meth:`step`), so the flow's
        Jacobian with respect to ``u`` is zero; its Jacobian with respect to h is beta.
        """
        x1, x2, h = x[:, 0], x[:, 1], x[:, 2]
        rate = params.damkoehler * x1 * np.exp(x2 / (1.0 + x2 / params.activation_energy))
        x1_dot = 1.0 - x1 - rate
        x2_dot = -x2 + params.heat_of_reaction * rate - params.heat_transfer * (x2 - h)
        return np.stack([x1_dot, x2_dot, np.zeros_like(h)], axis=1)

    def apply_increment(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States with the heating variable incremented by ``u`` and clipped to +-h_max."""
        x, u = self.check_batch(x, u)
        out = x.copy()
        limit = self.params.heating_limit
        out[:, 2] = np.clip(x[:, 2] + u[:, 0], -limit, limit)
        return out

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Increment h by ``u`` (clipped), then integrate one period with h held."""
        x, u = self.check_batch(x, u)
        return self.integrator.step(
            self.derivatives, self.apply_increment(x, u), u, self.params, self.dt_s
        )
