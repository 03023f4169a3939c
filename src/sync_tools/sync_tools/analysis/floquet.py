"""Floquet multipliers of a forced system's period-n orbits: how each periodic regime ends.

The monodromy matrix of a period-n orbit through x* is M = d phi_{nT}(x*) / d x, the flow over n goal
periods differentiated by its start. Its eigenvalues mu_i, the Floquet multipliers, are the orbit's
stability: it attracts if all |mu_i| < 1. The way the largest one leaves the unit circle names the
bifurcation that ends the orbit (Kuznetsov, Elements of Applied Bifurcation Theory, ch. 7):

- mu -> -1, a flip: the period doubles (a cascade of flips is the period-doubling road to chaos);
- mu -> +1, a fold: the orbit meets a saddle orbit and both vanish (chaos by intermittency);
- a complex pair with |mu| -> 1, a Neimark-Sacker bifurcation: a torus is born, the only road from a
  periodic orbit to quasi-periodic motion.

M comes from the batched integrator by the complex step, one column per state coordinate: n_state
copies of the point start at x* + i eta e_j, and after n periods Im x / eta is M e_j to round-off.
Only for stroboscopic sections, t = k T, where the section map is the flow over whole goal periods.
"""

from __future__ import annotations

import numpy as np

from .integrate import TANGENT_STEP, rk4_step
from .systems import build_system

COMPLEX_TOL = 1e-6
"""|Im mu| below this is a real multiplier: M is real, and round-off leaves far less."""


def monodromy(cases: list[dict], x: np.ndarray, t0: np.ndarray, steps_per_period: int, periods: int) -> np.ndarray:
    """The monodromy matrices M of B points of one system over `periods` goal periods.

    Parameters
    ----------
    cases : list of dict
        The points' checked cases, one per point.
    x : numpy.ndarray
        The orbits' states, shape (B, n_state).
    t0 : numpy.ndarray
        Their times (s), shape (B,).
    steps_per_period : int
        RK4 steps per goal period.
    periods : int
        The orbit's period n, in goal periods.

    Returns
    -------
    numpy.ndarray
        M of every point, shape (B, n_state, n_state).
    """
    b, m = x.shape
    system = build_system([case for case in cases for _ in range(m)])
    if hasattr(system, "prepare"):
        system.prepare(steps_per_period)
    h = system.period / steps_per_period
    start = np.repeat(np.asarray(t0, dtype=float), m)
    z = np.repeat(np.asarray(x, dtype=float), m, axis=0) + 1j * TANGENT_STEP * np.tile(np.eye(m), (b, 1))
    for p in range(periods):
        for k in range(steps_per_period):
            z, _ = rk4_step(system.rhs, start + (p * steps_per_period + k) * h, z, h, k)
    return (z.imag / TANGENT_STEP).reshape(b, m, m).transpose(0, 2, 1)


def multipliers(
    cases: list[dict], x: np.ndarray, t0: np.ndarray, steps_per_period: int, periods: list[int | None]
) -> list[np.ndarray | None]:
    """The Floquet multipliers, largest |mu| first, of each point whose period n is given.

    Points of equal n are integrated as one batch.

    Parameters
    ----------
    cases : list of dict
        The points' checked cases.
    x : numpy.ndarray
        Their states on the orbit, shape (B, n_state).
    t0 : numpy.ndarray
        Their times (s), shape (B,).
    steps_per_period : int
        RK4 steps per goal period.
    periods : list of int or None
        Each point's period n; None for a point that is not periodic.

    Returns
    -------
    list of numpy.ndarray or None
        Each point's multipliers; None where no period was given.
    """
    out: list[np.ndarray | None] = [None] * len(cases)
    for n in sorted({p for p in periods if p}):
        rows = [i for i, p in enumerate(periods) if p == n]
        matrices = monodromy([cases[i] for i in rows], x[rows], np.asarray(t0)[rows], steps_per_period, n)
        for i, matrix in zip(rows, matrices):
            mu = np.linalg.eigvals(matrix)
            out[i] = mu[np.argsort(-np.abs(mu), kind="stable")]
    return out


def evidence(mu: np.ndarray) -> dict:
    """The multipliers and the largest one's modulus and type, JSON-ready.

    Parameters
    ----------
    mu : numpy.ndarray
        The multipliers, largest |mu| first (`multipliers`).

    Returns
    -------
    dict
        multipliers: [re, im] pairs; leading_modulus: |mu_1|; leading_type: "negative", a flip at
        -1; "positive", a fold at +1; or "complex", a pair, Neimark-Sacker on the unit circle.
    """
    top = mu[0]
    kind = "complex" if abs(top.imag) > COMPLEX_TOL else ("negative" if top.real < 0 else "positive")
    return {
        "multipliers": [[float(m.real), float(m.imag)] for m in mu],
        "leading_modulus": float(abs(top)),
        "leading_type": kind,
    }


def add_to_evidence(
    cases: list[dict], regimes: list[dict], x_end: np.ndarray, t_end: np.ndarray, steps_per_period: int
) -> None:
    """Add each period-n point's multipliers to its regime evidence, in place.

    Parameters
    ----------
    cases : list of dict
        The points' checked cases.
    regimes : list of dict
        Their `regimes.classify` mappings, updated with `evidence`.
    x_end : numpy.ndarray
        Their final states, shape (B, n_state).
    t_end : numpy.ndarray
        Their times (s), shape (B,).
    steps_per_period : int
        RK4 steps per goal period.
    """
    found = multipliers(cases, x_end, t_end, steps_per_period, [r["period"] for r in regimes])
    for regime, mu in zip(regimes, found):
        if mu is not None:
            regime.update(evidence(mu))
