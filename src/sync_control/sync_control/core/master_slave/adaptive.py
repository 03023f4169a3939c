"""Adaptive synchronization with online parameter estimation, Slotine-Li form (paper (22)-(24)).

The slave tracks the master's joint motion q_m(t) with a regressor Y that is linear in the
slave's unknown dynamic parameters P (Pinocchio's, 10 per link, in place of the paper's unlisted
P in R^17; `core.regressors.PinocchioRegressor`, Y P = M(q) a_r + C(q, q') v_r + g(q)):

    e = q_s - q_m,   v_r = q_m' - r e,   a_r = q_m'' - r e',   s = e' + r e     (the sliding variable)
    tau_s = Y(q_s, q_s', v_r, a_r) P^ - K_p e - K_v e'                          (23)
    P^'   = -Gamma Y(q_s, q_s', v_r, a_r)^T s                                     (24)

Error convention: e = q_s - q_m (slave minus master). (23)-(24) are stable as printed only with
this sign, the opposite of (11) (the digest's flag). Then M s' = Y P~ - C s - K_p e - K_v e'
(P~ = P^ - P), and with the skew symmetry of M' - 2C

    V = 1/2 s^T M s + 1/2 e^T (K_p + r K_v) e + 1/2 P~^T Gamma^-1 P~,   V' = -e'^T K_v e' - r e^T K_p e <= 0

(`lyapunov`; Slotine and Li 1987): e, e' -> 0 for a bounded master motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AdaptiveMasterSlaveSynchronization:
    """tau_s and P^' of (23)-(24); `regressor(q, v, v_r, a_r)` returns Y (n x p)."""

    regressor: object
    r: np.ndarray  # (n,) or scalar, 1/s
    kp: np.ndarray  # (n,), N m/rad
    kv: np.ndarray  # (n,), N m s/rad
    gamma: np.ndarray  # (p,) adaptation gains

    def references(self, q, v, q_m, v_m, a_m):
        """(e, e', v_r, a_r, s)."""
        e, e_dot = q - q_m, v - v_m
        return e, e_dot, v_m - self.r * e, a_m - self.r * e_dot, e_dot + self.r * e

    def torque(self, q, v, p_hat, q_m, v_m, a_m):
        """(tau_s, Y, s)."""
        e, e_dot, v_r, a_r, s = self.references(q, v, q_m, v_m, a_m)
        y = self.regressor(q, v, v_r, a_r)
        return y @ p_hat - self.kp * e - self.kv * e_dot, y, s

    def estimate_rate(self, y, s):
        """P^' = -Gamma Y^T s."""
        return -self.gamma * (y.T @ s)

    def lyapunov(self, inertia, q, v, q_m, v_m, p_error):
        """V = 1/2 s^T M s + 1/2 e^T (K_p + r K_v) e + 1/2 P~^T Gamma^-1 P~ (P~ = P^ - P)."""
        e, _, _, _, s = self.references(q, v, q_m, v_m, np.zeros_like(q))
        return (
            0.5 * s @ inertia @ s
            + 0.5 * e @ ((self.kp + self.r * self.kv) * e)
            + 0.5 * p_error @ (p_error / self.gamma)
        )
