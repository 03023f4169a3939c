"""Lyapunov exponents, two ways (paper §4.1, C5).

`spectrum`: the full spectrum of one point by Benettin's method (Benettin et al. 1980) on the
variational equations Phi' = J(t, x) Phi, integrated with the orbit by the same RK4 stages. J comes
from Pinocchio's analytic ABA derivatives (`systems.*.jacobian`), and Phi is re-orthonormalized by
QR QR_PER_PERIOD times per goal period; lambda_i = (1 / t) sum log |R_ii|, in 1/s. For a forced
system, chaos has lambda_1 > 0, a quasi-periodic torus lambda_1 = 0 and a periodic orbit all < 0.
Time is not a state here, so the zero exponent of its direction is not in the list.

`per_joint`: the largest exponent of each joint angle's time series by Rosenstein's method
(Rosenstein, Collins and De Luca 1993) as `nolds.lyap_r` implements it, from a delay embedding
(`Embedding`). nolds gives the exponent per sample; dividing by the sample interval gives 1/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

QR_PER_PERIOD = 16
"""Re-orthonormalizations per goal period: each keeps the fastest direction's shrinking above round-off."""


@dataclass
class Spectrum:
    """A Lyapunov spectrum of one point.

    exponents: (n_state,), in 1/s, descending. trace: (periods, n_state), the running estimates
    after each period. final_state: the state at the end. periods: the periods averaged over.
    """

    exponents: np.ndarray
    trace: np.ndarray
    final_state: np.ndarray
    periods: int


def spectrum(
    system, i: int, x0: np.ndarray, steps_per_period: int, transient: int, periods: int, t0: float = 0.0
) -> Spectrum:
    """The Lyapunov spectrum of point i of `system` by Benettin's method (module docstring).

    Parameters
    ----------
    system : systems.OPCLSystem
        A system with `rhs_point` and `jacobian`.
    i : int
        The point, 0-based.
    x0 : numpy.ndarray
        Its state at t0, shape (n_state,).
    steps_per_period : int
        RK4 steps per goal period.
    transient : int
        Periods integrated before the exponents are averaged.
    periods : int
        Periods averaged over.
    t0 : float
        The time of x0 (s). A giant rotation's goal is not periodic in the angle, so x0 must be
        paired with its own time.

    Returns
    -------
    Spectrum
        The exponents (1/s), descending, and their running estimates.
    """
    n = system.n_state
    period = float(system.period[i])
    h = period / steps_per_period
    x = np.array(x0, dtype=float)
    phi = np.eye(n)
    sums = np.zeros(n)
    trace = np.empty((periods, n))
    f, jac = system.rhs_point, system.jacobian
    stride = max(1, steps_per_period // QR_PER_PERIOD)
    for p in range(transient + periods):
        for k in range(steps_per_period):
            t = t0 + (p * steps_per_period + k) * h
            k1 = f(i, t, x)
            j1 = jac(i, t, x)
            x2 = x + 0.5 * h * k1
            k2 = f(i, t + 0.5 * h, x2)
            p1 = j1 @ phi
            p2 = jac(i, t + 0.5 * h, x2) @ (phi + 0.5 * h * p1)
            x3 = x + 0.5 * h * k2
            k3 = f(i, t + 0.5 * h, x3)
            p3 = jac(i, t + 0.5 * h, x3) @ (phi + 0.5 * h * p2)
            x4 = x + h * k3
            k4 = f(i, t + h, x4)
            p4 = jac(i, t + h, x4) @ (phi + h * p3)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            phi = phi + (h / 6.0) * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
            if (k + 1) % stride == 0 or k == steps_per_period - 1:
                q, r = np.linalg.qr(phi)
                diagonal = np.diag(r)
                phi = q * np.where(diagonal < 0.0, -1.0, 1.0)
                if p >= transient:
                    sums += np.log(np.abs(diagonal))
        if p >= transient:
            trace[p - transient] = sums / ((p - transient + 1) * period)
    order = np.argsort(-trace[-1])
    return Spectrum(exponents=trace[-1][order], trace=trace[:, order], final_state=x, periods=periods)


@dataclass(frozen=True)
class Embedding:
    """Rosenstein's parameters, as `nolds.lyap_r` takes them.

    dimension: the embedding dimension. lag, min_separation, trajectory_len: in samples, the delay,
    the minimal temporal separation of neighbours and the length of the divergence curve fitted.
    """

    dimension: int = 6
    lag: int = 4
    min_separation: int = 64
    trajectory_len: int = 24


def per_joint(series: np.ndarray, sample_s: float, embedding: Embedding = Embedding()) -> np.ndarray:
    """The largest Lyapunov exponent of each joint's time series by Rosenstein's method.

    Each angle is detrended first: a giant rotation's steady turning is not stationary.

    Parameters
    ----------
    series : numpy.ndarray
        The joint angles sampled at equal intervals, shape (samples, joints).
    sample_s : float
        The sample interval (s).
    embedding : Embedding
        The delay embedding.

    Returns
    -------
    numpy.ndarray
        The exponent of each joint (1/s).
    """
    import nolds

    out = []
    k = np.arange(len(series))
    for column in np.asarray(series, dtype=float).T:
        column = column - np.polyval(np.polyfit(k, column, 1), k)
        lam = nolds.lyap_r(
            column,
            emb_dim=embedding.dimension,
            lag=embedding.lag,
            min_tsep=embedding.min_separation,
            trajectory_len=embedding.trajectory_len,
            fit="poly",
        )
        out.append(lam / sample_s)
    return np.array(out)
