"""The coupled sliding reference shared by the laws of Ch.4-8 (one ring, w_j = c_j e_j published).

    eps_i = w_i - w_{i+1},  eps_{i-1} = w_{i-1} - w_i                          (4.7, 8.7)
    E_i = c_i e_i + beta Int_0^t (eps_i - eps_{i-1})                          (4.8, 8.8)
    E_i' = c_i' e_i + c_i e_i' + beta (eps_i - eps_{i-1})                     (4.9)
    u_i = c_i x_id' + c_i' e_i + beta (eps_i - eps_{i-1}) + Lambda E_i        (4.10, 8.10)
    r_i = u_i - c_i x_i' = E_i' + Lambda E_i                                  (4.11, 8.11)
    u_i' = c_i' x_id' + c_i x_id'' + c_i'' e_i + c_i' e_i' + beta (eps_i' - eps_{i-1}') + Lambda E_i'

Only w and w' of the two neighbours enter (`Topology.laplacian`); a missing neighbour (the ends of
an open chain) contributes eps = 0. c is diagonal: every product is per DOF.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..signals import Desired, SyncSignal
from ..topology import Topology


@dataclass(frozen=True, slots=True)
class CoupledReference:
    """eps_i, eps_i - eps_{i-1}, u_i and u_i' of one step (per DOF)."""

    eps: np.ndarray
    d_eps: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray


def coupled_reference(
    beta,
    lam,
    desired: Desired,
    e: np.ndarray,
    e_dot: np.ndarray,
    own: SyncSignal,
    integral: np.ndarray,
    predecessor: SyncSignal | None,
    successor: SyncSignal | None,
) -> CoupledReference:
    """u_i and u_i' of (4.10) from the agent's own errors, its integral and its neighbours' signals.

    Parameters
    ----------
    beta, lam : numpy.ndarray
        The gains beta (1/s) and Lambda (1/s), per DOF.
    desired : Desired
        The agent's desired motion x^d, x^d', x^d'' and coupling c, c', c'' of step k.
    e, e_dot : numpy.ndarray
        The agent's errors e = x^d - x and e' of step k (task coordinates).
    own : SyncSignal
        The agent's own signal of step k, whose w and w' enter.
    integral : numpy.ndarray
        Int_0^t (eps_i - eps_{i-1}) up to step k.
    predecessor, successor : SyncSignal or None
        The neighbours' signals of step k; None where there is none (eps = 0 on that side).

    Returns
    -------
    CoupledReference
        eps_i, eps_i - eps_{i-1}, u_i and u_i'.
    """
    c, c_dot = desired.c, desired.c_dot
    w, w_dot = own.w, own.w_dot
    eps = Topology.eps(w, successor.w if successor is not None else None)
    d_eps = Topology.laplacian(
        predecessor.w if predecessor is not None else None, w, successor.w if successor is not None else None
    )
    d_eps_dot = Topology.laplacian(
        predecessor.w_dot if predecessor is not None else None,
        w_dot,
        successor.w_dot if successor is not None else None,
    )
    big_e = w + beta * integral
    big_e_dot = w_dot + beta * d_eps
    u = c * desired.x_dot + c_dot * e + beta * d_eps + lam * big_e
    u_dot = (
        c_dot * desired.x_dot
        + c * desired.x_ddot
        + desired.c_ddot * e
        + c_dot * e_dot
        + beta * d_eps_dot
        + lam * big_e_dot
    )
    return CoupledReference(eps, d_eps, u, u_dot)
