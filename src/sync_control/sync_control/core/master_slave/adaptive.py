"""Adaptive synchronization with online parameter estimation, Slotine-Li form (paper (22)-(24)).

The slave tracks the master's joint motion q_m(t) with a regressor Y linear in the slave's unknown
dynamic parameters P, Y P = M(q) a_r + C(q, q') v_r + g(q): Pinocchio's 10 per link,
`core.regressors.PinocchioRegressor`, in place of the paper's unlisted P in R^17.

    e = q_s - q_m,   v_r = q_m' - r e,   a_r = q_m'' - r e',   s = e' + r e     (the sliding variable)
    tau_s = Y(q_s, q_s', v_r, a_r) P^ - K_p e - K_v e'                          (23)
    P^'   = -Gamma Y(q_s, q_s', v_r, a_r)^T s                                     (24)

Error convention: e = q_s - q_m, slave minus master, the opposite of (11): (23)-(24) are stable as
printed only with this sign. Then M s' = Y P~ - C s - K_p e - K_v e' with P~ = P^ - P, and with
the skew symmetry of M' - 2C, Slotine and Li 1987,

    V = 1/2 s^T M s + 1/2 e^T (K_p + r K_v) e + 1/2 P~^T Gamma^-1 P~,   V' = -e'^T K_v e' - r e^T K_p e <= 0

so e, e' -> 0 for a bounded master motion (`lyapunov`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AdaptiveMasterSlaveSynchronization:
    """tau_s and P^' of (23)-(24) for one slave of n joints and p parameters.

    `regressor(q, v, v_r, a_r)` returns Y, n x p. r, kp, kv are per joint or scalars, gamma per
    parameter; a master that does not adapt has gamma = 0.
    """

    regressor: object
    r: np.ndarray  # (n,) or scalar, 1/s
    kp: np.ndarray  # (n,), N m/rad
    kv: np.ndarray  # (n,), N m s/rad
    gamma: np.ndarray  # (p,) adaptation gains

    def references(self, q, v, q_m, v_m, a_m):
        """The errors and references of (23): e, e', v_r, a_r and s.

        Parameters
        ----------
        q, v : numpy.ndarray
            The slave's joints q_s, q_s' (rad, rad/s).
        q_m, v_m, a_m : numpy.ndarray
            The master's motion q_m, q_m', q_m'' (rad, rad/s, rad/s^2).

        Returns
        -------
        tuple of numpy.ndarray
            (e, e', v_r, a_r, s) with e = q_s - q_m.
        """
        e, e_dot = q - q_m, v - v_m
        return e, e_dot, v_m - self.r * e, a_m - self.r * e_dot, e_dot + self.r * e

    def torque(self, q, v, p_hat, q_m, v_m, a_m):
        """tau_s of (23), with the regressor and sliding variable that (24) needs.

        Parameters
        ----------
        q, v : numpy.ndarray
            The slave's joints q_s, q_s' (rad, rad/s).
        p_hat : numpy.ndarray
            The estimate P^, (p,).
        q_m, v_m, a_m : numpy.ndarray
            The master's motion q_m, q_m', q_m''.

        Returns
        -------
        tuple of numpy.ndarray
            (tau_s in N m, Y of n x p, s).
        """
        e, e_dot, v_r, a_r, s = self.references(q, v, q_m, v_m, a_m)
        y = self.regressor(q, v, v_r, a_r)
        return y @ p_hat - self.kp * e - self.kv * e_dot, y, s

    def estimate_rate(self, y, s):
        """P^' = -Gamma Y^T s of (24).

        Parameters
        ----------
        y : numpy.ndarray
            Y, n x p, of the step.
        s : numpy.ndarray
            The sliding variable s = e' + r e, (n,).

        Returns
        -------
        numpy.ndarray
            P^', (p,).
        """
        return -self.gamma * (y.T @ s)

    def lyapunov(self, inertia, q, v, q_m, v_m, p_error):
        """V = 1/2 s^T M s + 1/2 e^T (K_p + r K_v) e + 1/2 P~^T Gamma^-1 P~, P~ = P^ - P.

        Parameters
        ----------
        inertia : numpy.ndarray
            The slave's M(q_s), n x n.
        q, v : numpy.ndarray
            The slave's joints q_s, q_s'.
        q_m, v_m : numpy.ndarray
            The master's q_m, q_m'.
        p_error : numpy.ndarray
            P~ = P^ - P, (p,); every gamma must be > 0.

        Returns
        -------
        float
            V.
        """
        e, _, _, _, s = self.references(q, v, q_m, v_m, np.zeros_like(q))
        return (
            0.5 * s @ inertia @ s
            + 0.5 * e @ ((self.kp + self.r * self.kv) * e)
            + 0.5 * p_error @ (p_error / self.gamma)
        )
