"""Coupling coefficients c_i from the task geometry (book Ch.2 (2.2)-(2.9), Ch.3 (3.1)-(3.12)).

The task constrains every agent by x_i(t) = A_i(t) C(t) + B_i(t) with a vector C(t) common to all;
with A_i invertible, c_i = A_i^-1 and the synchronization goal is c_1 e_1 = ... = c_n e_n (2.7).
Coefficients here are diagonal (one per DOF), which covers the book's multi-axis and joint-space
examples; a scale common to all agents does not change the goal.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def coupling_from_constraint(a: Sequence[float]) -> np.ndarray:
    """c_i = A_i^-1 for diagonal constraint matrices A_i (2.2).

    Parameters
    ----------
    a : sequence of float
        The diagonal entries of A_i.

    Returns
    -------
    numpy.ndarray
        c_i, one per entry.

    Raises
    ------
    ValueError
        An entry 0 or not finite: A_i is singular.
    """
    a = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a == 0.0):
        raise ValueError(f"constraint coefficients A_i must be finite and non-zero (A_i invertible), got {a.tolist()}")
    return 1.0 / a


def line_coupling(displacement: Sequence[float]) -> np.ndarray:
    """Coupling of n axes moving together along an n-D straight line (3.9).

    Axis i moves x_i = A_i d(t) with A_i = D_i / D_ref, D_i its total displacement and D_ref the
    largest |D_i|; so c_i = D_ref / D_i, and equal displacements give the book's c_i = 1 (3.37).

    Parameters
    ----------
    displacement : sequence of float
        D_i, one per axis, n >= 2 (state units).

    Returns
    -------
    numpy.ndarray
        c_i, one per axis.

    Raises
    ------
    ValueError
        Fewer than two axes, or an axis that does not move: the line must not be perpendicular to
        any axis.
    """
    d = np.asarray(displacement, dtype=float)
    if d.ndim != 1 or d.size < 2:
        raise ValueError(f"a line needs one displacement per axis (n >= 2), got {d.tolist()}")
    reference = np.max(np.abs(d))
    return coupling_from_constraint(d / reference)
