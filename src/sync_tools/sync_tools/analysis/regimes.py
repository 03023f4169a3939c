"""Reading a Poincare section: period-n, quasi-periodic or chaotic, with the evidence kept.

The rules, in order, for a forced system sampled once per goal period T, on the arm's own
coordinates q, q'. A controller's states, such as MRAC-PD's adaptive gains, are not part of the
motion whose regime is read.

1. period-n: the smallest n <= MAX_PERIOD with |P_{k+n} - P_k| <= POINT_TOL for every sampled k,
   angles compared modulo 2 pi, so a giant rotation's whole turns do not count;
2. chaotic: the largest Lyapunov exponent grows by lambda_1 T > EXPONENT_TOL per period;
3. quasi-periodic: |lambda_1 T| <= EXPONENT_TOL, neutral as on a torus, and the section is a
   curve, not near a period-n orbit. For every n <= MAX_PERIOD the distances |P_{k+n} - P_k| of
   the last quarter of the window are not below CONVERGING times those of the first quarter, and
   the n subsequences P_{j::n} do not each stay within CLUSTER of the section's spread;
4. otherwise "unsettled": attracting, lambda_1 T < -EXPONENT_TOL, or neutral but closing in, and
   not within POINT_TOL of a period-n orbit after the transient. The evidence says which n it
   approaches, if any.

The evidence per point: the detected n, lambda_1 in 1/s and per period, the section's spread per
coordinate, and the amplitude spectrum of q_1 over the sampled window: its largest peaks in
multiples of the goal frequency omega, and the share of power at multiples of omega / n. A
periodic motion puts all power on that comb, a quasi-periodic one adds incommensurate lines, a
chaotic one spreads it over a broad band.
"""

from __future__ import annotations

import numpy as np

MAX_PERIOD = 16
POINT_TOL = 1e-5
"""Return distance (rad and rad/s) of a periodic orbit: far above the integrator's round-off."""
EXPONENT_TOL = 0.01
"""|lambda_1| T below this is neutral: 1 % growth or decay per period."""
CLUSTER = 0.05
"""A subsequence spread below this fraction of the section's: the points are n clusters."""
CONVERGING = 0.8
"""A quarter-window's median return distance below this fraction of the first quarter's: closing in."""
REGIMES = ("period-1", "period-n", "quasi-periodic", "chaotic", "unsettled")


def wrapped(points: np.ndarray, n_angles: int) -> np.ndarray:
    """The section with the first `n_angles` coordinates wrapped to (-pi, pi].

    Parameters
    ----------
    points : numpy.ndarray
        Section points, shape (..., n_state).
    n_angles : int
        How many leading coordinates are angles.

    Returns
    -------
    numpy.ndarray
        A wrapped copy.
    """
    out = np.array(points, dtype=float)
    out[..., :n_angles] = np.pi - np.mod(np.pi - out[..., :n_angles], 2.0 * np.pi)
    return out


def _distance(a: np.ndarray, b: np.ndarray, n_angles: int) -> np.ndarray:
    """The largest |component| of a - b, angles modulo 2 pi."""
    d = a - b
    d[..., :n_angles] = np.pi - np.mod(np.pi - d[..., :n_angles], 2.0 * np.pi)
    return np.max(np.abs(d), axis=-1)


def period_of(points: np.ndarray, n_angles: int, tol: float = POINT_TOL, max_period: int = MAX_PERIOD) -> int | None:
    """The smallest n with every P_{k+n} within `tol` of P_k, or None.

    Parameters
    ----------
    points : numpy.ndarray
        The section, shape (P, n_state).
    n_angles : int
        How many leading coordinates are angles, compared modulo 2 pi.
    tol : float
        The largest return distance of a periodic orbit (rad, rad/s).
    max_period : int
        The largest n tried.

    Returns
    -------
    int or None
        The period n in goal periods; None if none up to `max_period`.
    """
    for n in range(1, min(max_period, len(points) - 1) + 1):
        if np.all(_distance(points[n:], points[:-n], n_angles) <= tol):
            return n
    return None


def approaching(points: np.ndarray, n_angles: int, max_period: int = MAX_PERIOD) -> int | None:
    """The smallest n whose return distances |P_{k+n} - P_k| shrink over the window, or None.

    They shrink when the last quarter's median is below CONVERGING times the first quarter's.

    Parameters
    ----------
    points : numpy.ndarray
        The section, shape (P, n_state).
    n_angles : int
        How many leading coordinates are angles.
    max_period : int
        The largest n tried.

    Returns
    -------
    int or None
        The n approached.
    """
    for n in range(1, min(max_period, len(points) // 4) + 1):
        d = _distance(points[n:], points[:-n], n_angles)
        quarter = max(1, len(d) // 4)
        if np.median(d[-quarter:]) < CONVERGING * np.median(d[:quarter]):
            return n
    return None


def clustered(points: np.ndarray, n_angles: int, max_period: int = MAX_PERIOD) -> int | None:
    """The smallest n whose subsequences P_{j::n} each stay within CLUSTER of the section's spread, or None.

    Spreads are per coordinate, angles wrapped.

    Parameters
    ----------
    points : numpy.ndarray
        The section, shape (P, n_state).
    n_angles : int
        How many leading coordinates are angles.
    max_period : int
        The largest n tried.

    Returns
    -------
    int or None
        The number of clusters.
    """
    section = wrapped(points, n_angles)
    whole = np.ptp(section, axis=0)
    for n in range(1, min(max_period, len(points) // 2) + 1):
        if all(np.all(np.ptp(section[j::n], axis=0) <= CLUSTER * whole) for j in range(n)):
            return n
    return None


def spectrum_evidence(q1: np.ndarray, samples_per_period: int, period_n: int | None, peaks: int = 5) -> dict:
    """The amplitude spectrum of one sampled coordinate, detrended: its top peaks and comb share.

    Parameters
    ----------
    q1 : numpy.ndarray
        The coordinate sampled `samples_per_period` times per goal period.
    samples_per_period : int
        Samples per goal period.
    period_n : int or None
        The detected period n; the comb is that of multiples of omega / n, n = 1 if None.
    peaks : int
        How many peaks to report.

    Returns
    -------
    dict
        peaks_over_omega: the peaks' frequencies over omega; peak_amplitudes: their amplitudes
        relative to the largest; comb_power_share: the share of power on the comb.
    """
    x = np.asarray(q1, dtype=float)
    k = np.arange(len(x))
    x = x - np.polyval(np.polyfit(k, x, 1), k)  # a giant rotation's steady turning is no line
    periods = len(x) / samples_per_period
    amplitude = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    frequency = np.arange(len(amplitude)) / periods  # in multiples of omega
    power = amplitude**2
    total = power[1:].sum()
    top = np.argsort(-amplitude[1:])[:peaks] + 1
    n = period_n or 1
    comb = np.abs(frequency * n - np.round(frequency * n)) * periods / n <= 1.0  # within a bin of k omega / n
    share = float(power[1:][comb[1:]].sum() / total) if total > 0 else 1.0
    return {
        "peaks_over_omega": [round(float(frequency[k]), 4) for k in top],
        "peak_amplitudes": [round(float(amplitude[k] / amplitude[top[0]]), 4) for k in top],
        "comb_power_share": round(share, 4),
    }


def classify(
    points: np.ndarray,
    lyapunov_per_s: float | None,
    period_s: float,
    n_angles: int,
    q1_series: np.ndarray | None = None,
    samples_per_period: int = 0,
) -> dict:
    """The regime of one sweep point and its evidence (module docstring).

    Parameters
    ----------
    points : numpy.ndarray
        The Poincare section, shape (P, n_state).
    lyapunov_per_s : float or None
        The largest Lyapunov exponent lambda_1 (1/s); None if not computed.
    period_s : float
        The goal period T (s).
    n_angles : int
        How many leading coordinates are angles.
    q1_series : numpy.ndarray, optional
        q_1 sampled within the sampled periods, for the spectrum evidence.
    samples_per_period : int
        Samples of `q1_series` per period; 0 for no spectrum.

    Returns
    -------
    dict
        JSON-ready: regime, one of REGIMES; period; approaching; lyapunov_per_s;
        lyapunov_per_period; section_spread; and spectrum if a series was given.
    """
    n = period_of(points, n_angles)
    lam_t = None if lyapunov_per_s is None else float(lyapunov_per_s) * period_s
    if n == 1:
        regime = "period-1"
    elif n is not None:
        regime = "period-n"
    elif lam_t is None:
        regime = "unsettled"
    elif lam_t > EXPONENT_TOL:
        regime = "chaotic"
    elif abs(lam_t) <= EXPONENT_TOL and approaching(points, n_angles) is None and clustered(points, n_angles) is None:
        regime = "quasi-periodic"
    else:
        regime = "unsettled"
    spread = np.ptp(wrapped(points, n_angles), axis=0)
    near = (approaching(points, n_angles) or clustered(points, n_angles)) if regime == "unsettled" else None
    evidence = {
        "period": n,
        "approaching": near,
        "lyapunov_per_s": None if lam_t is None else float(lyapunov_per_s),
        "lyapunov_per_period": lam_t,
        "section_spread": [float(s) for s in spread],
    }
    if q1_series is not None and samples_per_period:
        evidence["spectrum"] = spectrum_evidence(q1_series, samples_per_period, n)
    return {"regime": regime, **evidence}
