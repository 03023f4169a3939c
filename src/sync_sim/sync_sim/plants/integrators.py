"""Fixed-step integrators for second-order plants q' = v, v' = a(t, q, v) over one control period.

The controller's command is held for the whole period, a zero-order hold as a digital drive does
between position-loop samples, so `accel_fn(t, q, v)` closes over tau and the disturbance. The
period dt is split into `substeps` equal steps h = dt / substeps.

q and v may be floats or arrays of any shape: only arithmetic is used, without conversions, so
floats stay floats. Neither argument is modified; new (q, v) are returned. accel_fn must return a
new value each call: RK4 keeps all four stages.

Each integrator has a tangent twin that also returns the exact Jacobian of its one-period map,
(Phi, Gamma) with d[q; v](t + dt) = Phi d[q; v](t) + Gamma d(tau), from the plant's derivatives
`jacobian_fn(t, q, v) -> (dq''/dq, dq''/dv, dq''/dtau)` at every stage: what the sampled-loop check
analyses. `INTEGRATORS` and `TANGENTS` map the scenario's `integrator` names to them.
"""

from __future__ import annotations

import math

import numpy as np


def _check(dt: float, substeps: int) -> None:
    if not 0.0 < dt < math.inf:
        raise ValueError(f"control period dt must be finite and > 0 s, got {dt!r}")
    if not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")


def step_rk4(accel_fn, t: float, q, v, dt: float, substeps: int = 1):
    """Classic 4th-order Runge-Kutta on (q, v) from t to t + dt; global error O(h^4), 4 calls per substep.

    Parameters
    ----------
    accel_fn : callable
        a(t, q, v) -> q'' (state units/s^2), a new value each call.
    t : float
        The period's start (s).
    q, v : float or numpy.ndarray
        The state at t (state units, and per s); not modified.
    dt : float
        The control period (s), finite and > 0.
    substeps : int
        The number of equal steps h = dt / substeps, >= 1.

    Returns
    -------
    tuple
        (q, v) at t + dt, new values of q's and v's type.

    Raises
    ------
    ValueError
        If dt or substeps is out of range.
    """
    _check(dt, substeps)
    h = dt / substeps
    h2 = 0.5 * h
    h6 = h / 6.0
    for k in range(substeps):
        tk = t + k * h  # not accumulated, so t + dt is hit to round-off
        a1 = accel_fn(tk, q, v)
        q2 = q + h2 * v
        v2 = v + h2 * a1
        a2 = accel_fn(tk + h2, q2, v2)
        q3 = q + h2 * v2
        v3 = v + h2 * a2
        a3 = accel_fn(tk + h2, q3, v3)
        q4 = q + h * v3
        v4 = v + h * a3
        a4 = accel_fn(tk + h, q4, v4)
        q = q + h6 * (v + 2.0 * (v2 + v3) + v4)
        v = v + h6 * (a1 + 2.0 * (a2 + a3) + a4)
    return q, v


def step_semi_implicit_euler(accel_fn, t: float, q, v, dt: float, substeps: int = 1):
    """Semi-implicit Euler: v += h a(t, q, v), then q += h v_new; O(h), one call per substep.

    Symplectic for conservative forces: an undamped oscillator's energy stays within O(h) of its
    true value instead of drifting as with explicit Euler. Damping terms are still explicit, stable
    only while h times the largest damping rate, C/H or F_c / (H v_s), is below 2.

    Parameters
    ----------
    accel_fn, t, q, v, dt, substeps
        As for `step_rk4`.

    Returns
    -------
    tuple
        (q, v) at t + dt.

    Raises
    ------
    ValueError
        If dt or substeps is out of range.
    """
    _check(dt, substeps)
    h = dt / substeps
    for k in range(substeps):
        v = v + h * accel_fn(t + k * h, q, v)
        q = q + h * v
    return q, v


def _tangent_seeds(q: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """d q / d[q0, v0, tau], d v / d[...] at the start, and d tau / d[...] (held over the period)."""
    n = q.size
    eye = np.eye(2 * n + m)
    return eye[:n], eye[n : 2 * n], eye[2 * n :]


def _stage(jacobian_fn, t, q, v, dq, dv, du):
    a_q, a_v, a_u = jacobian_fn(t, q, v)
    return a_q @ dq + a_v @ dv + a_u @ du


def _split(dq: np.ndarray, dv: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    tangent = np.vstack((dq, dv))
    return tangent[:, : 2 * n], tangent[:, 2 * n :]


def step_rk4_tangent(
    accel_fn, jacobian_fn, t: float, q: np.ndarray, v: np.ndarray, dt: float, substeps: int, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`step_rk4` on arrays, with (Phi, Gamma) of its map, forward-mode through every stage.

    Parameters
    ----------
    accel_fn : callable
        a(t, q, v) -> q'', as for `step_rk4`, on 1-D arrays of n.
    jacobian_fn : callable
        (t, q, v) -> (dq''/dq, dq''/dv, dq''/dtau): n x n, n x n and n x m arrays, tau held.
    t, q, v, dt, substeps
        As for `step_rk4`; q and v are 1-D arrays of n.
    m : int
        The number of inputs, the length of tau.

    Returns
    -------
    tuple of numpy.ndarray
        (q, v, Phi, Gamma): the state at t + dt, Phi (2n x 2n) and Gamma (2n x m) with
        d[q; v](t + dt) = Phi d[q; v](t) + Gamma d(tau).

    Raises
    ------
    ValueError
        If dt or substeps is out of range.
    """
    _check(dt, substeps)
    h = dt / substeps
    h2, h6 = 0.5 * h, h / 6.0
    dq, dv, du = _tangent_seeds(q, m)
    for k in range(substeps):
        tk = t + k * h
        a1, d1 = accel_fn(tk, q, v), _stage(jacobian_fn, tk, q, v, dq, dv, du)
        q2, v2, dq2, dv2 = q + h2 * v, v + h2 * a1, dq + h2 * dv, dv + h2 * d1
        a2, d2 = accel_fn(tk + h2, q2, v2), _stage(jacobian_fn, tk + h2, q2, v2, dq2, dv2, du)
        q3, v3, dq3, dv3 = q + h2 * v2, v + h2 * a2, dq + h2 * dv2, dv + h2 * d2
        a3, d3 = accel_fn(tk + h2, q3, v3), _stage(jacobian_fn, tk + h2, q3, v3, dq3, dv3, du)
        q4, v4, dq4, dv4 = q + h * v3, v + h * a3, dq + h * dv3, dv + h * d3
        a4, d4 = accel_fn(tk + h, q4, v4), _stage(jacobian_fn, tk + h, q4, v4, dq4, dv4, du)
        q, dq = q + h6 * (v + 2.0 * (v2 + v3) + v4), dq + h6 * (dv + 2.0 * (dv2 + dv3) + dv4)
        v, dv = v + h6 * (a1 + 2.0 * (a2 + a3) + a4), dv + h6 * (d1 + 2.0 * (d2 + d3) + d4)
    return (q, v, *_split(dq, dv, q.size))


def step_semi_implicit_euler_tangent(
    accel_fn, jacobian_fn, t: float, q: np.ndarray, v: np.ndarray, dt: float, substeps: int, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`step_semi_implicit_euler` on arrays, with (Phi, Gamma) of its map.

    Parameters
    ----------
    accel_fn, jacobian_fn, t, q, v, dt, substeps, m
        As for `step_rk4_tangent`.

    Returns
    -------
    tuple of numpy.ndarray
        (q, v, Phi, Gamma), as `step_rk4_tangent`'s.

    Raises
    ------
    ValueError
        If dt or substeps is out of range.
    """
    _check(dt, substeps)
    h = dt / substeps
    dq, dv, du = _tangent_seeds(q, m)
    for k in range(substeps):
        tk = t + k * h
        a, da = accel_fn(tk, q, v), _stage(jacobian_fn, tk, q, v, dq, dv, du)
        v, dv = v + h * a, dv + h * da
        q, dq = q + h * v, dq + h * dv
    return (q, v, *_split(dq, dv, q.size))


INTEGRATORS = {"rk4": step_rk4, "semi_implicit_euler": step_semi_implicit_euler}
TANGENTS = {"rk4": step_rk4_tangent, "semi_implicit_euler": step_semi_implicit_euler_tangent}
