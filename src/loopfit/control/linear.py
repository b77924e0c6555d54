"""Linear state feedback u = u0 - K (x - x0), saturated to input limits."""

from __future__ import annotations

import numpy as np

from loopfit.control.base import Controller
from loopfit.control.designed import register_designed
from loopfit.tasks.base import Task


class LinearStateFeedback(Controller):
    """u = clip(u0 - K (x - x0), u_min, u_max) on observations x (B, n); K is (m, n).

    The python-control sign convention (u = -K x) is used throughout.
    """

    def __init__(
        self,
        K: np.ndarray,
        x0: np.ndarray | None = None,
        u0: np.ndarray | None = None,
        u_min: np.ndarray | float = -np.inf,
        u_max: np.ndarray | float = np.inf,
    ) -> None:
        self.K = np.atleast_2d(np.asarray(K, dtype=np.float64))
        m, n = self.K.shape
        self.x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=np.float64).reshape(n)
        self.u0 = np.zeros(m) if u0 is None else np.asarray(u0, dtype=np.float64).reshape(m)
        self.u_min = np.broadcast_to(np.asarray(u_min, dtype=np.float64), (m,))
        self.u_max = np.broadcast_to(np.asarray(u_max, dtype=np.float64), (m,))

    def act(self, observations: np.ndarray) -> np.ndarray:
        x = np.asarray(observations, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.K.shape[1]:
            raise ValueError(f"observations must have shape (B, {self.K.shape[1]}), got {x.shape}")
        u = self.u0 - (x - self.x0) @ self.K.T
        return np.clip(u, self.u_min, self.u_max)


def nfq2005_cartpole_controller(u_limit_n: float = 10.0) -> LinearStateFeedback:
    """The linear cart-pole controller R = (30.61, 7.77, 0.45, 1.72) of NFQ 2005 (Table 3).

    R acts on CLS^2's state order (theta, theta_dot, x, x_dot) as u = R . s, in the convention where
    a positive force decreases theta_ddot (Barto/Sutton; CLS^2 CartPole). loopfit's cart-pole has
    Gymnasium's order (x, x_dot, theta, theta_dot) and the same sign convention, so K = -(0.45,
    1.72, 30.61, 7.77). Saturated to +-``u_limit_n`` N.
    """
    r_theta, r_theta_dot, r_x, r_x_dot = 30.61, 7.77, 0.45, 1.72
    K = -np.array([[r_x, r_x_dot, r_theta, r_theta_dot]])
    return LinearStateFeedback(K, u_min=-u_limit_n, u_max=u_limit_n)


@register_designed("nfq2005-linear", "linear (NFQ 2005)")
def nfq2005_for(task: Task) -> LinearStateFeedback:
    """The NFQ 2005 linear controller saturated to the task's largest action [N]."""
    return nfq2005_cartpole_controller(float(task.actions.max(axis=0)[0]))
