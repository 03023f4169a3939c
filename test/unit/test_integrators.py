"""RK4 and semi-implicit Euler over one control period with the command held."""

import math

import numpy as np
import pytest

from sync_sim.plants.integrators import step_rk4, step_semi_implicit_euler

OMEGA = 2 * math.pi * 5.0  # 5 Hz oscillator, q'' = -omega^2 q


def oscillator(t, q, v):
    return -(OMEGA**2) * q


def rk4_error(substeps: int, t_end: float = 1.0) -> float:
    q, v = step_rk4(oscillator, 0.0, 1.0, 0.0, t_end, substeps)
    return math.hypot(q - math.cos(OMEGA * t_end), v / OMEGA + math.sin(OMEGA * t_end))


def test_rk4_is_fourth_order():
    errors = [rk4_error(n) for n in (200, 400, 800)]
    for coarse, fine in zip(errors, errors[1:]):
        assert coarse / fine == pytest.approx(16.0, rel=0.02)


def test_semi_implicit_euler_is_first_order():
    # Off a whole number of periods: there the O(h) amplitude error of this scheme cancels.
    t_end = 1.025

    def error(n):
        q, v = step_semi_implicit_euler(oscillator, 0.0, 1.0, 0.0, t_end, n)
        return math.hypot(q - math.cos(OMEGA * t_end), v / OMEGA + math.sin(OMEGA * t_end))

    assert error(4000) / error(8000) == pytest.approx(2.0, rel=0.02)


def test_semi_implicit_euler_energy_stays_bounded_without_drift():
    h = 1e-3  # omega h = 0.031
    q, v = 1.0, 0.0
    energy = []
    for k in range(200_000):  # 1000 periods
        q, v = step_semi_implicit_euler(oscillator, k * h, q, v, h, 1)
        energy.append(0.5 * v * v + 0.5 * OMEGA**2 * q * q)
    e0 = 0.5 * OMEGA**2
    rel = np.abs(np.array(energy) / e0 - 1.0)
    assert rel.max() < OMEGA * h  # O(h) band ...
    first, last = rel[:2000].max(), rel[-2000:].max()
    assert last == pytest.approx(first, rel=1e-3)  # ... that does not grow


def test_semi_implicit_euler_conserves_its_modified_energy():
    # v' = v - h w^2 q, q' = q + h v' preserves v^2 + w^2 q^2 - h w^2 q v exactly.
    h = 1e-3
    q, v = 1.0, 0.0
    invariant = lambda q, v: v * v + OMEGA**2 * q * q - h * OMEGA**2 * q * v
    i0 = invariant(q, v)
    q, v = step_semi_implicit_euler(oscillator, 0.0, q, v, 10.0, 10_000)
    assert invariant(q, v) == pytest.approx(i0, rel=1e-10)


def test_explicit_time_is_passed_to_each_stage():
    # q'' = t is integrated exactly by RK4 (cubic q); semi-implicit Euler sees the left end times.
    accel = lambda t, q, v: t
    q, v = step_rk4(accel, 0.5, 0.0, 0.0, 0.25, 3)
    t0, t1 = 0.5, 0.75
    assert v == pytest.approx((t1**2 - t0**2) / 2, rel=1e-13)
    assert q == pytest.approx((t1**3 - t0**3) / 6 - t0**2 / 2 * (t1 - t0), rel=1e-13)
    seen = []
    step_semi_implicit_euler(lambda t, q, v: seen.append(t) or 0.0, 0.5, 0.0, 0.0, 0.25, 5)
    assert seen == pytest.approx([0.5, 0.55, 0.6, 0.65, 0.7])


def test_vector_state_and_inputs_untouched():
    # Two uncoupled oscillators as one 2-DOF state: each matches its scalar run.
    w = np.array([OMEGA, 2 * OMEGA])
    q0, v0 = np.array([1.0, 0.5]), np.array([0.0, 1.0])
    q, v = step_rk4(lambda t, q, v: -(w**2) * q, 0.0, q0, v0, 0.1, 50)
    assert np.array_equal(q0, [1.0, 0.5]) and np.array_equal(v0, [0.0, 1.0])
    for i in range(2):
        qi, vi = step_rk4(lambda t, q, v: -(w[i] ** 2) * q, 0.0, q0[i], v0[i], 0.1, 50)
        assert q[i] == pytest.approx(qi, rel=1e-14) and v[i] == pytest.approx(vi, rel=1e-14)


@pytest.mark.parametrize("step", [step_rk4, step_semi_implicit_euler])
@pytest.mark.parametrize("dt, substeps", [(0.0, 1), (-1e-3, 1), (math.nan, 1), (math.inf, 1), (1e-3, 0), (1e-3, 1.5)])
def test_bad_period_or_substeps_are_refused(step, dt, substeps):
    with pytest.raises(ValueError):
        step(oscillator, 0.0, 1.0, 0.0, dt, substeps)
