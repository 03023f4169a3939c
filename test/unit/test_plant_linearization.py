"""The plants' one-period Jacobians (the sampled-loop check's) against central differences of
PlantSet.step itself: axes, arms with gravity, friction and a payload, an end-effector push, both
integrators."""

import numpy as np
import pytest

from support import SCENARIOS
from sync_sim.plants import PlantSet
from sync_tools.scenario import load


def finite_differences(plants: PlantSet, i: int, t: float, dt: float, efforts, h=1e-6):
    n = plants.plants[i].n_dof
    q0, v0 = [np.array(q, dtype=float) for q in plants.q], [np.array(v, dtype=float) for v in plants.v]

    def step(x, u):
        plants.q, plants.v = [q.copy() for q in q0], [v.copy() for v in v0]
        plants.q[i], plants.v[i] = x[:n].copy(), x[n:].copy()
        taus = [np.array(e, dtype=float) for e in efforts]
        taus[i] = u
        plants.step(t, dt, taus)
        return np.concatenate([np.atleast_1d(plants.q[i]), np.atleast_1d(plants.v[i])])

    x0, u0 = np.concatenate([q0[i], v0[i]]), np.array(efforts[i], dtype=float)
    phi = np.column_stack([(step(x0 + h * e, u0) - step(x0 - h * e, u0)) / (2 * h) for e in np.eye(2 * n)])
    gamma = np.column_stack([(step(x0, u0 + h * e) - step(x0, u0 - h * e)) / (2 * h) for e in np.eye(n)])
    plants.q, plants.v = q0, v0
    return phi, gamma


@pytest.mark.parametrize(
    "name, overrides, t",
    [
        ("ch3_disturbed_sync.yaml", [], 0.1),
        ("ch4_cnc_sync.yaml", ["sim.integrator=semi_implicit_euler"], 0.0),
        ("ch5_crs_sync.yaml", [], 0.0),
        ("ch5_four_arms_disturbed_sync.yaml", [], 0.6),  # during the push on arm 1
    ],
)
def test_one_period_jacobians_equal_central_differences_of_the_step(name, overrides, t):
    spec = load(SCENARIOS / name, overrides)
    plants = PlantSet.from_spec(spec.sim)
    rng = np.random.default_rng(0)
    for i in range(spec.n):  # away from rest, so friction's slope is not at its peak
        plants.q[i] = plants.q[i] + 0.1 * rng.normal(size=np.shape(plants.q[i]))
        plants.v[i] = plants.v[i] + rng.normal(size=np.shape(plants.v[i]))
    efforts = [0.5 * rng.normal(size=p.n_dof) for p in plants.plants]
    for i, (phi, gamma) in enumerate(plants.linearize(t, spec.dt, efforts)):
        fd_phi, fd_gamma = finite_differences(plants, i, t, spec.dt, efforts)
        assert phi == pytest.approx(fd_phi, rel=1e-6, abs=1e-7 * np.abs(phi).max())
        assert gamma == pytest.approx(fd_gamma, rel=1e-6, abs=1e-7 * np.abs(gamma).max())


def test_without_disturbances_the_push_leaves_the_jacobian():
    spec = load(SCENARIOS / "ch5_four_arms_disturbed_sync.yaml")
    plants = PlantSet.from_spec(spec.sim)
    efforts = [np.zeros(2)] * 4
    pushed, quiet = plants.linearize(0.6, spec.dt, efforts)[0][0], plants.linearize(0.6, spec.dt, efforts, False)[0][0]
    assert not np.allclose(pushed, quiet) and np.allclose(quiet, plants.linearize(0.1, spec.dt, efforts)[0][0])


def test_divergence_of_a_plant_is_named():
    spec = load(SCENARIOS / "ch3_tracking_pd.yaml")
    plants = PlantSet.from_spec(spec.sim)
    assert plants.diverged(0) is None
    plants.v[1] = np.array([np.inf])
    assert plants.diverged(7) == "diverged at step 7: the state of agent 2 is not finite (its plant blew up)"
