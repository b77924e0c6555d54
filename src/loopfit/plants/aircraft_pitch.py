"""Aircraft pitch: the linearised longitudinal short-period and pitch dynamics of an airliner.

Description
    The classic model of the University of Michigan "Control Tutorials for MATLAB and Simulink"
    (Messner, Tilbury, Hill, Taylor), page "Aircraft Pitch: System Modeling": a commercial aircraft
    (data from a Boeing airliner) in steady cruise at constant altitude and speed, pitched by the
    elevator. Riedmiller, Neural RL for Control (lecture slides) names it among the NFQCA examples
    ("Aircraft Pitch: NFQCA Profil 1/2; NFQ Profil 1/2"). A linear plant
    (:class:`loopfit.plants.linear.LinearPlant`).

State
    ``alpha`` angle of attack [rad], ``q`` pitch rate in the tutorial's scaling [rad/s]
    (theta_dot = 56.7 q; the tutorial's equations are written in normalised time, so q is the
    tutorial's state, not the physical pitch rate theta_dot), ``theta`` pitch angle [rad]. All
    are deviations from the trimmed cruise.

Input
    ``delta`` elevator deflection [rad] (deviation from trim).

Dynamics
    alpha_dot = -0.313 alpha + 56.7 q + 0.232 delta
    q_dot     = -0.0139 alpha - 0.426 q + 0.0203 delta
    theta_dot = 56.7 q
    Transfer function theta/delta = (1.151 s + 0.1774) / (s^3 + 0.739 s^2 + 0.921 s) (the
    tutorial's; the tests recompute it from A, B). theta is an integrator: with delta held at
    zero, every (0, 0, theta) is an equilibrium; a constant delta makes theta ramp.

Parameters
    A = [[-0.313, 56.7, 0], [-0.0139, -0.426, 0], [0, 56.7, 0]], B = [[0.232], [0.0203], [0]]
    (Control Tutorials for MATLAB and Simulink, "Aircraft Pitch: System Modeling",
    ctms.engin.umich.edu). Control period dt = 0.05 s (our choice; the tutorial is continuous);
    RK4 with 5 substeps (matches the exact discretisation to < 1e-12).

Tasks/Costs
    ``aircraft-pitch`` (loopfit.tasks.aircraft_pitch): bring theta to 0.2 rad (the tutorial's
    reference step) and hold it, minimum-time cost, NoTG.

Start
    See the task.

End
    See the task (failure outside the linear model's range of validity).

Version history
    v0: first version (loopfit 0.1).
"""

from __future__ import annotations

from loopfit.plants.base import Integrator, Variable
from loopfit.plants.linear import LinearParams, LinearPlant

AIRCRAFT_PITCH_A = ((-0.313, 56.7, 0.0), (-0.0139, -0.426, 0.0), (0.0, 56.7, 0.0))
AIRCRAFT_PITCH_B = ((0.232,), (0.0203,), (0.0,))


def aircraft_pitch_params() -> LinearParams:
    """The tutorial's (A, B) as :class:`LinearParams`."""
    return LinearParams(AIRCRAFT_PITCH_A, AIRCRAFT_PITCH_B)


class AircraftPitch(LinearPlant):
    """Aircraft pitch plant; see the module docstring for equations, units and sources."""

    name = "aircraft_pitch"
    state_variables = (
        Variable("alpha", "rad", "angle of attack"),
        Variable("q", "rad/s", "pitch rate in the tutorial's scaling (theta_dot = 56.7 q)"),
        Variable("theta", "rad", "pitch angle"),
    )
    input_variables = (Variable("delta", "rad", "elevator deflection"),)

    def __init__(
        self,
        params: LinearParams | None = None,
        dt_s: float = 0.05,
        integrator: Integrator | None = None,
    ) -> None:
        super().__init__(
            params or aircraft_pitch_params(), dt_s, integrator or Integrator("rk4", 5)
        )
