"""The plain data a law reads and writes at one control step (no ROS types here)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(slots=True)
class AgentState:
    """Measured state of one agent: position q and velocity v (per DOF, state units)."""

    q: np.ndarray
    v: np.ndarray


@dataclass(slots=True)
class Desired:
    """Desired motion x^d, x^d', x^d'' and coupling c, c', c'' of one agent at one instant."""

    x: np.ndarray
    x_dot: np.ndarray
    x_ddot: np.ndarray
    c: np.ndarray
    c_dot: np.ndarray
    c_ddot: np.ndarray


@dataclass(slots=True)
class SyncSignal:
    """What an agent publishes for its neighbours at step k, the payload of sync_msgs/SyncError.

    Parameters
    ----------
    e : numpy.ndarray
        The raw error e = x^d - x, per DOF.
    w, w_dot : numpy.ndarray
        w = c e and w' = c' e + c e'.
    z : numpy.ndarray
        A law-specific signal; may be empty.
    """

    e: np.ndarray
    w: np.ndarray
    w_dot: np.ndarray
    z: np.ndarray

    @staticmethod
    def virtual(n_dof: int) -> SyncSignal:
        """A virtual neighbour with w = 0 (book Ch.8 Remark 8.3): stands in for an abandoned agent.

        Parameters
        ----------
        n_dof : int
            The number of DOF.

        Returns
        -------
        SyncSignal
            e, w, w' and z all zero, of n_dof entries each.
        """
        zero = np.zeros(n_dof)
        return SyncSignal(e=zero, w=zero, w_dot=zero, z=zero)


def tracking_errors(own: AgentState, desired: Desired) -> tuple[np.ndarray, np.ndarray]:
    """e = x^d - x (2.1) and its rate e' = x^d' - x'.

    Parameters
    ----------
    own : AgentState
        The measured state, x = q and x' = v.
    desired : Desired
        The desired motion.

    Returns
    -------
    tuple of numpy.ndarray
        e, e'.
    """
    return desired.x - own.q, desired.x_dot - own.v


def weighted_errors(e: np.ndarray, e_dot: np.ndarray, desired: Desired) -> tuple[np.ndarray, np.ndarray]:
    """w = c e, the quantity the goal (2.7) equalizes, and w' = c' e + c e'.

    Parameters
    ----------
    e, e_dot : numpy.ndarray
        The error and its rate.
    desired : Desired
        Its c and c'.

    Returns
    -------
    tuple of numpy.ndarray
        w, w'.
    """
    return desired.c * e, desired.c_dot * e + desired.c * e_dot


def tracking_signal(own: AgentState, desired: Desired) -> SyncSignal:
    """The signal of a law that publishes only its errors: e, w, w' of the state itself.

    Parameters
    ----------
    own : AgentState
        The measured state.
    desired : Desired
        The desired motion.

    Returns
    -------
    SyncSignal
        e, w, w', and an empty z.
    """
    e, e_dot = tracking_errors(own, desired)
    w, w_dot = weighted_errors(e, e_dot, desired)
    return SyncSignal(e=e, w=w, w_dot=w_dot, z=np.zeros(0))
