"""Harmonic goals: the joint trajectories the paper's controllers entrain the arm to (paper §2.2, §4.1).

    g_j(t) = o_j + r_j t + A_j sin(omega t) + B_j cos(omega t)

o the offset (rad), r a steady rotation rate (rad/s: r_1 = omega with A = B = 0 on joint 2 is the
giant rotation, r = 0 the small swing), A and B the harmonic coefficients (rad) and omega (rad/s).
The goal's period is T = 2 pi / omega. Every field broadcasts (per joint, or per sweep point and
joint); t broadcasts against the batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HarmonicGoal:
    """g(t) = offset + rate t + A sin(omega t) + B cos(omega t), per joint (module docstring)."""

    omega: np.ndarray
    A: np.ndarray
    B: np.ndarray
    offset: np.ndarray
    rate: np.ndarray

    @property
    def period(self) -> np.ndarray:
        """T = 2 pi / omega (s)."""
        return 2.0 * np.pi / self.omega

    def at(self, t):
        """The goal and its rates at time t.

        Parameters
        ----------
        t : float or numpy.ndarray
            Time (s), of shape (...) or (..., 1) against fields of shape (..., n).

        Returns
        -------
        tuple of numpy.ndarray
            (g, g', g'') in rad, rad/s, rad/s^2.
        """
        wt = self.omega * t
        s, c = np.sin(wt), np.cos(wt)
        w2 = self.omega * self.omega
        g = self.offset + self.rate * t + self.A * s + self.B * c
        g_dot = self.rate + self.omega * (self.A * c - self.B * s)
        g_ddot = -w2 * (self.A * s + self.B * c)
        return g, g_dot, g_ddot
