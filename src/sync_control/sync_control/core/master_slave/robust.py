"""Robust synchronization against a bounded model error Delta (paper (25)-(28)).

The arm obeys M q'' + C q' + g + Delta(q, q', t) = tau (25) with |Delta| <= rho(e, e') (27). With
e = q - q_d, s = e' + delta e and the feed-forward on the desired motion,

    tau = M q_d'' + C q_d' + g + u,   u = -K s - phi - v,   phi = M delta e' + C delta e   (26), (28)
    v   = s rho^2 / (|s| rho + epsilon)

which is, in the Slotine-Li regressor's terms, tau = Y(q, q', q_d' - delta e, q_d'' - delta e') theta
- K s - v. Then M s' = -C s - K s - v - Delta, and V = 1/2 s^T M s has V' <= -s^T K s + epsilon,
M' - 2C being skew: s is uniformly ultimately bounded, and with Delta = 0 the only residue is
epsilon's. The paper leaves rho's form open; here rho = rho_0 + rho_1 |(e, e')|, which bounds a
Delta that does not vanish at e = 0.

Error convention: e = q - q_d, arm minus desired.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RobustSynchronization:
    """tau of (26), (28) for an arm with a known model `theta` in the Slotine-Li `regressor`."""

    regressor: object
    theta: np.ndarray  # the model's parameters in the regressor (known)
    delta: float  # 1/s
    k: np.ndarray  # (n,), N m s/rad
    rho0: float  # N m
    rho1: float  # N m per unit of |(e, e')|
    epsilon: float  # N m * (rad/s): the boundary layer

    def rho(self, e, e_dot) -> float:
        """The bound rho = rho_0 + rho_1 |(e, e')| of (27).

        Parameters
        ----------
        e, e_dot : numpy.ndarray
            The errors e = q - q_d and e' (rad, rad/s), (n,).

        Returns
        -------
        float
            rho (N m).
        """
        return self.rho0 + self.rho1 * float(np.sqrt(e @ e + e_dot @ e_dot))

    def torque(self, q, v, q_d, v_d, a_d):
        """tau of (26) and the sliding variable s.

        Parameters
        ----------
        q, v : numpy.ndarray
            The arm's joints q, q' (rad, rad/s), (n,).
        q_d, v_d, a_d : numpy.ndarray
            The desired motion q_d, q_d', q_d''.

        Returns
        -------
        tuple of numpy.ndarray
            (tau in N m, s = e' + delta e).
        """
        e, e_dot = q - q_d, v - v_d
        s = e_dot + self.delta * e
        rho = self.rho(e, e_dot)
        robust = s * rho * rho / (np.linalg.norm(s) * rho + self.epsilon)
        y = self.regressor(q, v, v_d - self.delta * e, a_d - self.delta * e_dot)
        return y @ self.theta - self.k * s - robust, s

    @staticmethod
    def lyapunov(inertia, s) -> float:
        """V = 1/2 s^T M s.

        Parameters
        ----------
        inertia : numpy.ndarray
            M(q), n x n.
        s : numpy.ndarray
            The sliding variable, (n,).

        Returns
        -------
        float
            V.
        """
        return 0.5 * s @ inertia @ s
