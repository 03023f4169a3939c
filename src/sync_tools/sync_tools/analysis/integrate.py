"""Offline, deterministic integration of closed-loop systems, never through ROS timers.

`strobe` is the sweeps' engine: fixed-step RK4 over a batch of points at once, every array
(B, n_state), t and h per point. The step h = T / steps_per_period puts the stroboscopic section
t_k = k T on step boundaries, so no interpolation enters the Poincare points. With a tangent it
integrates z = x + i eta delta in complex arithmetic: for the analytic vector fields of `systems`,
Im f(x + i eta delta) / eta is J(x) delta to round-off, the complex step of Squire and Trapp
(1998). The largest Lyapunov exponent of every point thus comes with its orbit, with Benettin's
renormalization once per period. Events, crossings of q'_j = 0, are located inside a step on the
cubic Hermite interpolant of the step's end states and slopes.

`solve_adaptive` is the adaptive method for one point: scipy's DOP853 with recorded rtol and atol.
It checks the fixed-step results with error control, and integrates systems whose step cannot
divide a period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TANGENT_STEP = 1e-20
"""eta of the complex step; 1e-20 keeps eta |delta| far above the smallest double for |delta| = 1.

Any tiny number works, as the complex step has no subtractive cancellation.
"""


@dataclass
class Strobe:
    """What `strobe` returns for B points: the section, the exponent, events, sampled series.

    points: (B, P, n_state), the state at t = (transient + p) T, p = 1..P. lyapunov: (B,), the
    largest exponent (1/s) over the sampled periods; lyapunov_trace: (B, P), its running estimate
    after each sampled period. events: (B, E, n_state), event states, NaN past each point's count;
    event_times: (B, E) in s; event_counts: (B,). series: (B, P * samples, n_state), the state
    sampled within the sampled periods. steps: RK4 steps taken. Unrequested parts are None.
    """

    points: np.ndarray
    lyapunov: np.ndarray | None
    lyapunov_trace: np.ndarray | None
    events: np.ndarray | None
    event_times: np.ndarray | None
    event_counts: np.ndarray | None
    series: np.ndarray | None
    steps: int


def rk4_step(rhs, t, x, h, phase: int | None = None):
    """One classical RK4 step for a batch of points.

    Parameters
    ----------
    rhs : callable
        The vector field `rhs(t, x, phase)`, x of shape (B, n).
    t, h : numpy.ndarray
        Each point's time and step (s), shape (B,).
    x : numpy.ndarray
        The states, shape (B, n), real or complex.
    phase : int, optional
        The step's index k within its period. The stages are then at half-step phases 2k, 2k + 1
        and 2k + 2 of the period, which `rhs` may use to look up periodic terms.

    Returns
    -------
    x_next, k1 : numpy.ndarray
        The states after the step, and the first stage, the slope at (t, x).
    """
    hc = h[:, None]
    j = None if phase is None else 2 * phase
    k1 = rhs(t, x, j)
    k2 = rhs(t + 0.5 * h, x + (0.5 * hc) * k1, None if j is None else j + 1)
    k3 = rhs(t + 0.5 * h, x + (0.5 * hc) * k2, None if j is None else j + 1)
    k4 = rhs(t + h, x + hc * k3, None if j is None else j + 2)
    return x + (hc / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4), k1


def _hermite(x0, x1, f0, f1, h, s):
    """The cubic Hermite interpolant at fraction s in [0, 1] of a step, s of shape (B,) per point."""
    s = s[:, None]
    hc = h[:, None]
    s2, s3 = s * s, s * s * s
    return (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + s) * hc * f0 + (-2 * s3 + 3 * s2) * x1 + (s3 - s2) * hc * f1


def _root_fraction(x0, x1, f0, f1, h, index, mask):
    """Where in the step the component `index` of the Hermite interpolant crosses 0, for the points in `mask`.

    Bisection with 40 halvings, below 1e-12 of a step.
    """
    lo = np.zeros(len(h))
    hi = np.ones(len(h))
    sign0 = np.sign(x0[:, index])
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        value = _hermite(x0, x1, f0, f1, h, mid)[:, index]
        same = np.sign(value) == sign0
        lo = np.where(same & mask, mid, lo)
        hi = np.where(~same & mask, mid, hi)
    return 0.5 * (lo + hi)


def strobe(
    system,
    x0,
    steps_per_period: int,
    transient: int,
    sampled: int,
    *,
    period=None,
    tangent: bool = False,
    event: tuple[int, int] | None = None,
    max_events: int = 0,
    samples: int = 0,
    progress=None,
) -> Strobe:
    """Integrate B points of `system` for `transient` + `sampled` periods from t = 0.

    `system.rhs(t, x, phase)` is the vector field; `system.prepare(steps_per_period)`, if the system
    has one, tabulates its periodic terms at the stages' phases.

    Parameters
    ----------
    system : systems.ArmSystem
        The closed loop of B points.
    x0 : array_like
        The initial states, shape (B, n_state).
    steps_per_period : int
        RK4 steps per period: h = T / steps_per_period.
    transient, sampled : int
        Periods integrated before the section is sampled, and periods sampled.
    period : float or array_like, optional
        The period T (s) per point; by default `system.period`, the goal period. An autonomous
        system gives one, and then only the event section is meaningful.
    tangent : bool
        Also the largest Lyapunov exponent; `rhs` must then accept complex states.
    event : (int, int), optional
        (component, direction): record the crossings of x[component] through 0 with slope of that
        sign, +1 up, -1 down, during the sampled periods.
    max_events : int
        The most events kept per point.
    samples : int
        Also sample the state `samples` times per sampled period, for the FFT and the time-series
        exponents; it must divide steps_per_period.
    progress : callable, optional
        Called with the number of periods done.

    Returns
    -------
    Strobe
        The section, exponents, events and series asked for.
    """
    x = np.array(x0, dtype=complex if tangent else float)
    b, n_state = x.shape
    period = system.period if period is None else period
    period = np.broadcast_to(np.asarray(period, dtype=float), (b,)).copy()
    rhs = system.rhs
    if hasattr(system, "prepare"):
        system.prepare(steps_per_period)
    h = period / steps_per_period
    if samples and steps_per_period % samples:
        raise ValueError(f"samples: {samples} per period must divide steps_per_period {steps_per_period}")
    if tangent:
        rng = np.random.default_rng(0)
        delta = rng.standard_normal(n_state)
        x = x.real + 1j * TANGENT_STEP * np.broadcast_to(delta / np.linalg.norm(delta), x.shape)
    points = np.empty((b, sampled, n_state))
    trace = np.empty((b, sampled)) if tangent else None
    log_growth = np.zeros(b)
    events = np.full((b, max_events, n_state), np.nan) if event else None
    event_times = np.full((b, max_events), np.nan) if event else None
    counts = np.zeros(b, dtype=int)
    series = np.empty((b, sampled * samples, n_state)) if samples else None
    stride = steps_per_period // samples if samples else 0
    for p in range(transient + sampled):
        start = p * period
        for k in range(steps_per_period):
            t = start + k * h
            x_next, f0 = rk4_step(rhs, t, x, h, k)
            if event and p >= transient:
                _record_events(rhs, event, x.real, x_next.real, f0.real, t, h, 2 * k + 2, events, event_times, counts)
            if samples and p >= transient and k % stride == 0:
                series[:, (p - transient) * samples + k // stride] = x.real
            x = x_next
        if tangent:
            direction = x.imag / TANGENT_STEP
            norm = np.linalg.norm(direction, axis=1)
            log_growth += np.log(norm)
            x = x.real + 1j * TANGENT_STEP * (direction / norm[:, None])
            if p < transient:
                log_growth[:] = 0.0
        if p >= transient:
            points[:, p - transient] = x.real
            if tangent:
                trace[:, p - transient] = log_growth / ((p - transient + 1) * period)
        if progress is not None:
            progress(p + 1)
    return Strobe(
        points=points,
        lyapunov=trace[:, -1].copy() if tangent else None,
        lyapunov_trace=trace,
        events=events,
        event_times=event_times,
        event_counts=counts if event else None,
        series=series,
        steps=(transient + sampled) * steps_per_period,
    )


def _record_events(rhs, event, x0, x1, f0, t, h, phase, events, times, counts):
    """Record, in place, the event crossings within one step of every point."""
    index, direction = event
    a, b = x0[:, index], x1[:, index]
    crossed = (a < 0.0) & (b >= 0.0) if direction > 0 else (a > 0.0) & (b <= 0.0)
    if not crossed.any():
        return
    f1 = rhs(t + h, x1, phase)
    s = _root_fraction(x0, x1, f0, f1, h, index, crossed)
    state = _hermite(x0, x1, f0, f1, h, s)
    capacity = events.shape[1]
    for i in np.flatnonzero(crossed):
        if counts[i] < capacity:
            events[i, counts[i]] = state[i]
            times[i, counts[i]] = t[i] + s[i] * h[i]
        counts[i] += 1


def solve_adaptive(rhs_one, x0, t_span, t_eval, rtol: float = 1e-10, atol: float = 1e-10):
    """One point integrated by scipy's DOP853.

    Parameters
    ----------
    rhs_one : callable
        The vector field `rhs_one(t, x)` of one state x of shape (n_state,).
    x0 : array_like
        The initial state.
    t_span : (float, float)
        The start and end time (s).
    t_eval : array_like
        The times (s) of the states returned.
    rtol, atol : float
        DOP853's relative and absolute tolerances, in (0, 1).

    Returns
    -------
    states : numpy.ndarray
        The states at `t_eval`, shape (len(t_eval), n_state).
    nfev : int
        The vector field's evaluations.

    Raises
    ------
    RuntimeError
        DOP853 failed.
    """
    from scipy.integrate import solve_ivp

    if not (0 < rtol < 1 and 0 < atol < 1):
        raise ValueError(f"integration: rtol and atol must be in (0, 1), got {rtol!r}, {atol!r}")
    result = solve_ivp(
        rhs_one, t_span, np.asarray(x0, dtype=float), method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol
    )
    if not result.success:
        raise RuntimeError(f"DOP853 failed: {result.message}")
    return result.y.T, int(result.nfev)
