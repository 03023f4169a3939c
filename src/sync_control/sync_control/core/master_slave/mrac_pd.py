"""MRAC-PD: model-reference adaptive control with PD-like adaptive gains, per joint (paper (11)-(15)).

The master is a reference model per joint, driven by a reference input r(t):

    q_m'' + 2 zeta omega_n q_m' + omega_n^2 q_m = omega_n^2 r                    (12), its left side

and the slave joint's torque has three adaptive gains,

    tau_s = k_0 r + k_1 q_s + k_2 q_s'                                          (15)
    e = q_m - q_s (11),  eps = [e, e'],  e^ = p_1 e + p_2 e' = b^T P eps          (13)-(14)
    k_0' = lambda_0 e^ r,   k_1' = lambda_1 e^ q_s,   k_2' = lambda_2 e^ q_s'    (15)

with A^T P + P A = -Q for the reference model's A = [[0, 1], [-omega_n^2, -2 zeta omega_n]], b = [0, 1].
Two readings of the printed (12), (15): the k_0 channel multiplies r, not q_m, and k_2' uses q_s',
not q_s. For a joint that obeys q'' = beta tau - a q' - c q with beta > 0, the matched plant,
V = eps^T P eps + beta sum (k_i - k_i*)^2 / lambda_i then has V' = -eps^T Q eps (`lyapunov`); on
the nonlinear arm the matching is only approximate.

Error convention: e = q_m - q_s, master minus slave, as (11).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def lyapunov_p(zeta: float, omega_n: float, q1: float = 1.0, q2: float = 1.0) -> np.ndarray:
    """P of A^T P + P A = -diag(q1, q2) for the reference model's A.

    Parameters
    ----------
    zeta : float
        The reference model's damping ratio.
    omega_n : float
        Its natural frequency (rad/s).
    q1, q2 : float
        The diagonal of Q.

    Returns
    -------
    numpy.ndarray
        The symmetric P, 2 x 2; p_1, p_2 of (13) are P_12, P_22.
    """
    a = np.array([[0.0, 1.0], [-(omega_n**2), -2.0 * zeta * omega_n]])
    # vec(A^T P + P A) = (I kron A^T + A^T kron I) vec(P)
    k = np.kron(np.eye(2), a.T) + np.kron(a.T, np.eye(2))
    p = np.linalg.solve(k, -np.array([q1, 0.0, 0.0, q2])).reshape(2, 2)
    return 0.5 * (p + p.T)


@dataclass(frozen=True)
class MRACPD:
    """Per-joint MRAC-PD; its state xi = (q_m, q_m', k_0, k_1, k_2) per joint, arrays (..., n) each.

    `zeta`, `omega_n` are the reference model's per joint, `rates` lambda_0..2 as (3, n) and `p`
    p_1, p_2 as (2,) or (n, 2).
    """

    zeta: np.ndarray
    omega_n: np.ndarray
    rates: np.ndarray  # (3, n): lambda_0, lambda_1, lambda_2
    p: np.ndarray  # (2,) or (n, 2): p_1, p_2 = P_12, P_22

    def torque(self, r, q, v, k):
        """tau_s = k_0 r + k_1 q_s + k_2 q_s' of (15).

        Parameters
        ----------
        r : numpy.ndarray
            The reference input r(t), (..., n).
        q, v : numpy.ndarray
            The slave's joints q_s, q_s', (..., n).
        k : numpy.ndarray
            The gains k_0, k_1, k_2, (3, ..., n).

        Returns
        -------
        numpy.ndarray
            tau_s (N m), (..., n).
        """
        return k[0] * r + k[1] * q + k[2] * v

    def error(self, q_m, v_m, q, v):
        """e^ = p_1 e + p_2 e' of (13)-(14), with e = q_m - q_s.

        Parameters
        ----------
        q_m, v_m : numpy.ndarray
            The reference model's q_m, q_m'.
        q, v : numpy.ndarray
            The slave's q_s, q_s'.

        Returns
        -------
        numpy.ndarray
            e^, (..., n).
        """
        return self.p[..., 0] * (q_m - q) + self.p[..., 1] * (v_m - v)

    def model_acceleration(self, r, q_m, v_m):
        """q_m'' of the reference model (12).

        Parameters
        ----------
        r : numpy.ndarray
            The reference input r(t).
        q_m, v_m : numpy.ndarray
            The model's q_m, q_m'.

        Returns
        -------
        numpy.ndarray
            q_m'' = omega_n^2 (r - q_m) - 2 zeta omega_n q_m'.
        """
        w = self.omega_n
        return w * w * (r - q_m) - 2.0 * self.zeta * w * v_m

    def gain_rates(self, r, q_m, v_m, q, v):
        """(k_0', k_1', k_2') of (15).

        Parameters
        ----------
        r : numpy.ndarray
            The reference input r(t).
        q_m, v_m : numpy.ndarray
            The reference model's q_m, q_m'.
        q, v : numpy.ndarray
            The slave's q_s, q_s'.

        Returns
        -------
        numpy.ndarray
            The gains' rates, stacked as (3, ..., n).
        """
        e_hat = self.error(q_m, v_m, q, v)
        return np.stack((self.rates[0] * e_hat * r, self.rates[1] * e_hat * q, self.rates[2] * e_hat * v))

    def lyapunov(self, q_m, v_m, q, v, k, k_star, beta, p_matrix):
        """V = eps^T P eps + beta sum (k_i - k_i*)^2 / lambda_i per joint, the matched plant's.

        Parameters
        ----------
        q_m, v_m : numpy.ndarray
            The reference model's q_m, q_m'.
        q, v : numpy.ndarray
            The slave's q_s, q_s'.
        k, k_star : numpy.ndarray
            The gains and their matching values k_i*, (3, ..., n).
        beta : float or numpy.ndarray
            The matched plant's input gain beta > 0.
        p_matrix : numpy.ndarray
            P, 2 x 2 (`lyapunov_p`).

        Returns
        -------
        numpy.ndarray
            V per joint, (..., n).
        """
        e, e_dot = q_m - q, v_m - v
        quad = p_matrix[0, 0] * e * e + 2.0 * p_matrix[0, 1] * e * e_dot + p_matrix[1, 1] * e_dot * e_dot
        return quad + beta * np.sum((k - k_star) ** 2 / self.rates, axis=0)
