"""The neuron synchronization controller: two mutually inhibiting neurons (paper §2.1).

The paper's equations are lost; this is Matsuoka's half-centre oscillator, Matsuoka 1985, the
standard pair of reciprocally inhibiting neurons with self-adaptation:

    tau_r u_1' = -u_1 - beta v_1 - w y_2 + s - h q_2        y_i = max(0, u_i)
    tau_r u_2' = -u_2 - beta v_2 - w y_1 + s + h q_2
    tau_a v_i' = -v_i + y_i

u_i the membrane states, v_i the adaptation states, w the mutual inhibition, beta the
self-inhibition, s the tonic input and h the sensory feedback of the driven joint's angle, which
entrains the oscillator to the arm. The output drives joint 2 alone, tau_2 = K (y_1 - y_2): "the
first link gets energy from the second link", joint 1 is passive and pumped through the coupling.
With h = 0 the pair oscillates by itself when 1 + tau_r / tau_a < w < 1 + beta, Matsuoka's condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MatsuokaOscillator:
    """The two-neuron half-centre oscillator; its state xi = (u_1, u_2, v_1, v_2), shape (..., 4).

    tau_r, tau_a (s), beta, w and s are per batch point, shape (...).
    """

    tau_r: np.ndarray
    tau_a: np.ndarray
    beta: np.ndarray
    w: np.ndarray
    s: np.ndarray

    @staticmethod
    def initial_state() -> np.ndarray:
        """An asymmetric start, u_1 > u_2, since the symmetric state is an unstable equilibrium.

        Returns
        -------
        numpy.ndarray
            xi(0), (4,).
        """
        return np.array([0.1, 0.0, 0.0, 0.0])

    @staticmethod
    def output(xi):
        """The neurons' outputs y_i = max(0, u_i).

        Parameters
        ----------
        xi : numpy.ndarray
            The oscillator's state, (..., 4).

        Returns
        -------
        numpy.ndarray
            (y_1, y_2), (..., 2).
        """
        return np.maximum(xi[..., :2], 0.0)

    def rate(self, xi, inputs):
        """xi' of the oscillator, with external inputs added to each neuron.

        Parameters
        ----------
        xi : numpy.ndarray
            The state, (..., 4).
        inputs : numpy.ndarray
            The inputs to neurons 1 and 2, (..., 2).

        Returns
        -------
        numpy.ndarray
            xi', (..., 4).
        """
        y = self.output(xi)
        u, v = xi[..., :2], xi[..., 2:]
        u_dot = (
            -u - self.beta[..., None] * v - self.w[..., None] * y[..., ::-1] + self.s[..., None] + inputs
        ) / self.tau_r[..., None]
        v_dot = (-v + y) / self.tau_a[..., None]
        return np.concatenate((u_dot, v_dot), axis=-1)


@dataclass(frozen=True)
class NeuronController:
    """tau from the oscillator's output at one joint; the joint's angle feeds back into it.

    `feedback` is h and `torque_gain` K (N m), per batch point; `joint` the driven joint, 0-based.
    """

    oscillator: MatsuokaOscillator
    feedback: np.ndarray
    torque_gain: np.ndarray
    joint: int

    def torque(self, q, xi):
        """tau with tau_joint = K (y_1 - y_2) and 0 elsewhere.

        Parameters
        ----------
        q : numpy.ndarray
            The arm's joints, (..., n).
        xi : numpy.ndarray
            The oscillator's state, (..., 4).

        Returns
        -------
        numpy.ndarray
            tau (N m), shaped like q.
        """
        y = self.oscillator.output(xi)
        tau = np.zeros_like(q)
        tau[..., self.joint] = self.torque_gain * (y[..., 0] - y[..., 1])
        return tau

    def rate(self, q, xi):
        """xi' with the sensory feedback -h q_j into neuron 1 and +h q_j into neuron 2.

        Parameters
        ----------
        q : numpy.ndarray
            The arm's joints (rad), (..., n).
        xi : numpy.ndarray
            The oscillator's state, (..., 4).

        Returns
        -------
        numpy.ndarray
            xi', (..., 4).
        """
        h = self.feedback * q[..., self.joint]
        return self.oscillator.rate(xi, np.stack((-h, h), axis=-1))
