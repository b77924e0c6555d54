"""LQR design on a plant linearised at an operating point, with python-control.

:func:`task_lqr_design` designs a task's LQR from the weights its profile records
(:class:`loopfit.tasks.profile.LQRWeights`); it is the designed controller kind ``"lqr"``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control
import numpy as np

from loopfit.control.designed import register_designed
from loopfit.control.linear import LinearStateFeedback
from loopfit.plants.base import Plant
from loopfit.tasks.base import Task


@dataclass(frozen=True)
class LQRDesign:
    """An LQR gain with everything it was designed from.

    ``A``, ``B`` are the Jacobians at (``x0``, ``u0``) the gain was designed on: for
    ``linearisation="flow"`` the continuous-time ones (a discrete design discretises them with
    a zero-order hold at ``dt_s``), for ``"step"`` the discrete Jacobians of the plant's
    one-cycle map. ``K`` is (m, n) in the convention u = u0 - K (x - x0); ``poles`` are the
    closed-loop eigenvalues. With ``coordinates`` T the gain was designed on z = T (x - x0)
    (``Q`` weights z, ``poles`` are those of z's closed loop) and ``K`` = K_z T acts on x.
    """

    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    discrete: bool
    dt_s: float
    poles: np.ndarray
    linearisation: str = "flow"
    coordinates: np.ndarray | None = None

    def controller(
        self, u_min: np.ndarray | float = -np.inf, u_max: np.ndarray | float = np.inf
    ) -> LinearStateFeedback:
        return LinearStateFeedback(self.K, self.x0, self.u0, u_min, u_max)

    def as_dict(self) -> dict[str, object]:
        return {
            "K": self.K.tolist(),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "Q": self.Q.tolist(),
            "R": self.R.tolist(),
            "x0": self.x0.tolist(),
            "u0": self.u0.tolist(),
            "discrete": self.discrete,
            "dt_s": self.dt_s,
            "poles": [complex(p).real for p in self.poles],
            "linearisation": self.linearisation,
            "coordinates": None if self.coordinates is None else self.coordinates.tolist(),
        }


def _on_coordinates(A: np.ndarray, B: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A_z, B_z) of z = T x, for coordinates that evolve on their own: T A = A_z T.

    For the continuous model and for its discretisation alike (T exp(A t) = exp(A_z t) T).
    """
    A_z = T @ A @ np.linalg.pinv(T)
    mismatch = np.abs(T @ A - A_z @ T).max()
    if mismatch > 1e-9 * max(1.0, np.abs(A).max()):
        raise ValueError(
            f"LQR coordinates z = T x do not evolve on their own (T A differs from A_z T by "
            f"{mismatch:.3g}): the rows of T must span an invariant set of coordinates, e.g. "
            "positions measured from an exogenous state that moves them all"
        )
    return A_z, T @ B


def design_lqr(
    plant: Plant,
    Q: np.ndarray,
    R: np.ndarray,
    x0: np.ndarray | None = None,
    u0: np.ndarray | None = None,
    discrete: bool = True,
    linearisation: Literal["flow", "step"] = "flow",
    coordinates: np.ndarray | None = None,
) -> LQRDesign:
    """LQR for ``plant`` linearised at (x0, u0) (default: the origin) by central differences.

    With ``discrete`` the linearisation is discretised with a zero-order hold at the plant's
    control period and ``control.dlqr`` is used (the controller acts once per cycle); otherwise
    ``control.lqr`` on the continuous-time model. ``linearisation="step"`` linearises the
    plant's one-cycle map instead (:meth:`~loopfit.plants.base.Plant.linearize_step`), for
    inputs that act as jumps at the start of a cycle; it needs ``discrete``.

    ``coordinates`` T (k, n) designs on z = T (x - x0) with Q (k, k): the model (A_z, B_z)
    with T A = A_z T (checked), the gain K = K_z T. That regulates a plant with an exogenous
    state no input moves (which makes (A, B) not stabilisable, so no Riccati solution exists
    on x) in coordinates taken from that state.
    """
    n, m = plant.state_dim, plant.input_dim
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=np.float64)
    u0 = np.zeros(m) if u0 is None else np.asarray(u0, dtype=np.float64)
    Q = np.atleast_2d(np.asarray(Q, dtype=np.float64))
    R = np.atleast_2d(np.asarray(R, dtype=np.float64))
    T = None if coordinates is None else np.atleast_2d(np.asarray(coordinates, dtype=np.float64))
    if T is not None and (T.ndim != 2 or T.shape[1] != n):
        raise ValueError(f"need coordinates of shape (k, {n}), got {T.shape}")
    k = n if T is None else T.shape[0]
    if Q.shape != (k, k) or R.shape != (m, m):
        raise ValueError(
            f"need Q of shape ({k}, {k}) and R of shape ({m}, {m}), got {Q.shape}, {R.shape}"
        )
    if linearisation not in ("flow", "step"):
        raise ValueError(f"linearisation must be 'flow' or 'step', got {linearisation!r}")
    if linearisation == "step" and not discrete:
        raise ValueError("linearisation='step' gives a discrete model; it needs discrete=True")
    A, B = plant.linearize_step(x0, u0) if linearisation == "step" else plant.linearize(x0, u0)
    A_design, B_design = A, B
    if linearisation == "flow" and discrete:
        sys_d = control.c2d(control.ss(A, B, np.eye(n), np.zeros((n, m))), plant.dt_s, "zoh")
        A_design, B_design = sys_d.A, sys_d.B
    if T is not None:
        A_design, B_design = _on_coordinates(A_design, B_design, T)
    if discrete:
        K, _, poles = control.dlqr(A_design, B_design, Q, R)
    else:
        K, _, poles = control.lqr(A_design, B_design, Q, R)
    K = np.asarray(K) if T is None else np.asarray(K) @ T
    return LQRDesign(
        K, A, B, Q, R, x0, u0, discrete, plant.dt_s, np.asarray(poles), linearisation, T
    )


def task_lqr_design(task: Task) -> LQRDesign:
    """Discrete LQR for the task's plant with the weights of its profile (``profile.lqr``)."""
    weights = task.profile.lqr
    if weights is None:
        raise KeyError(f"task {task.name!r} records no LQR weights (its profile's lqr is None)")
    x0 = None
    if weights.at_hint_state:
        if task.hint_states is None:
            raise ValueError(f"task {task.name!r} has no hint state to linearise the LQR at")
        x0 = np.asarray(task.hint_states[0], dtype=np.float64)
    return design_lqr(
        task.plant,
        weights.Q,
        weights.R,
        x0=x0,
        discrete=True,
        linearisation=weights.linearisation,
        coordinates=weights.coordinates,
    )


@register_designed("lqr", "LQR", lqr=True)
def task_lqr(task: Task) -> LinearStateFeedback:
    """The task's LQR (:func:`task_lqr_design`) saturated to the span of its action set."""
    u_min, u_max = task.actions.min(axis=0), task.actions.max(axis=0)
    return task_lqr_design(task).controller(u_min, u_max)
