"""Lyapunov exponents, two ways (paper §4.1, C5).

`spectrum`: the full spectrum of one point by Benettin's method (Benettin et al. 1980) on the
variational equations Phi' = J(t, x) Phi, integrated with the orbit by the same RK4 stages, J from
Pinocchio's analytic ABA derivatives (`systems.*.jacobian`), Phi re-orthonormalized by QR
QR_PER_PERIOD times per goal period; lambda_i = (1 / t) sum log |R_ii|. In 1/s. (Once per period is
too rare: the friction-damped directions shrink by 1e-17 and more in a period of the rotation, below
the round-off of the growing ones, and their exponents came out as log 0.) A forced system's
exponents: chaos has lambda_1 > 0, a quasi-periodic torus lambda_1 = 0, a periodic orbit all < 0
(the phase direction of time is not a state here, so its zero exponent is not in the list).

`per_joint`: the largest exponent of each joint angle's time series by Rosenstein's method
(Rosenstein, Collins and De Luca 1993) as `nolds.lyap_r` implements it, from the delay embedding
whose dimension, lag and fit range are returned with the result. nolds gives the exponent per
sample; dividing by the sample interval gives 1/s. This is what the paper's two per-joint
numbers (0.5496, 0.1431) most likely are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

QR_PER_PERIOD = 16
"""Re-orthonormalizations per goal period: each keeps the fastest direction's shrinking (about
-20 1/s over T / 16 = 0.125 s: a factor 0.08) far above round-off."""


@dataclass
class Spectrum:
    exponents: np.ndarray  # (n_state,), 1/s, descending
    trace: np.ndarray  # (periods, n_state): the running estimates after each period
    final_state: np.ndarray
    periods: int


def spectrum(
    system, i: int, x0: np.ndarray, steps_per_period: int, transient: int, periods: int, t0: float = 0.0
) -> Spectrum:
    """The Lyapunov spectrum of point i of `system` from x0 at time t0 (s; a giant rotation's goal
    is not periodic in the angle, so x0 must be paired with its own time), after `transient` periods.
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
    """Rosenstein's parameters (nolds.lyap_r): dimension, lag (samples), the minimal temporal
    separation of neighbours (samples) and the length of the divergence curve fitted (samples).
    """

    dimension: int = 6
    lag: int = 4
    min_separation: int = 64
    trajectory_len: int = 24


def per_joint(series: np.ndarray, sample_s: float, embedding: Embedding = Embedding()) -> np.ndarray:
    """The largest exponent (1/s) of each column of `series` (samples, joints) by Rosenstein's
    method, each angle detrended first (a giant rotation's steady turning is not stationary).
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
