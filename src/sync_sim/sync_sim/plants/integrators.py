"""Fixed-step integrators for second-order plants q' = v, v' = a(t, q, v) over one control period.

The controller's command is held for the whole period (zero-order hold, as a digital drive does
between position-loop samples: 0.25 ms in the book's Ch.3 test bed), so `accel_fn(t, q, v)`
closes over tau and the disturbance. The period dt is split into `substeps` equal steps h = dt /
substeps.

q and v may be floats or ndarrays of any shape (one axis, or the joints of an arm): only
arithmetic is used, with no conversions, so floats stay floats (several times faster for a single
axis than 1-element arrays). Neither argument is modified; new (q, v) are returned. accel_fn must
return a new value each call: RK4 keeps all four stages.
"""
from __future__ import annotations

import math


def _check(dt: float, substeps: int) -> None:
    if not 0.0 < dt < math.inf:
        raise ValueError(f"control period dt must be finite and > 0 s, got {dt!r}")
    if not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")


def step_rk4(accel_fn, t: float, q, v, dt: float, substeps: int = 1):
    """Classic 4th-order Runge-Kutta on (q, v) from t to t + dt; global error O(h^4)."""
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
    """Semi-implicit (symplectic) Euler: v += h a(t, q, v), then q += h v_new; O(h), one call.

    Symplectic for conservative forces, so an undamped oscillator's energy oscillates within
    O(h) of its true value forever instead of drifting as with explicit Euler. Damping terms are
    still explicit: stable only while h times the largest damping rate (C/H, F_c / (H v_s)) is < 2.
    """
    _check(dt, substeps)
    h = dt / substeps
    for k in range(substeps):
        v = v + h * accel_fn(t + k * h, q, v)
        q = q + h * v
    return q, v
