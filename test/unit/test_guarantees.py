"""The checks of core.guarantees: delays in the sampled loop, conserved ring modes, the theorems'
conditions and what a live change may do."""

import dataclasses

import numpy as np
import pytest

from support import SCENARIOS
from sync_control.core import guarantees as G
from sync_control.core.guarantees import LiveCheck
from sync_tools import check
from sync_tools.scenario import load


def test_delays_enter_the_loop_as_the_scalar_theory_says():
    """x' = a x + b tau, tau = -k x: no delay a - b k; commands one step late z^2 - a z + b k = 0."""
    a, b, k = 1.0, 0.5, 1.2
    args = dict(
        S=np.zeros((0, 1)),
        Tx=np.array([[-k]]),
        Tn=np.zeros((1, 0)),
        Ux=np.zeros((1, 1)),
        Un=np.zeros((1, 0)),
        plant=np.array([[a]]),
        gamma=np.array([[b]]),
    )
    assert G._assemble(**args, neighbour_delay=0, command_delay=0)[0, 0] == pytest.approx(a - b * k)
    late = np.linalg.eigvals(G._assemble(**args, neighbour_delay=0, command_delay=1))
    assert sorted(np.abs(late)) == pytest.approx(sorted(np.abs(np.roots([1.0, -a, b * k]))))


@pytest.fixture(scope="module")
def pd_check():
    spec = load(SCENARIOS / "ch3_tracking_pd.yaml", ["duration=0.1"])
    return spec, check.prepare(spec)


def test_the_uncoupled_loop_is_each_plant_closed_by_its_pd(pd_check):
    """PD: tau_i = K_P e_i + K_D e_i' + feedforward, so per agent A_i = Phi_i - Gamma_i [K_P, K_D]."""
    spec, prepared = pd_check
    point = prepared.check.points[5]
    A = G.closed_loop(check.laws_of(spec), spec.topology, point)
    for i, agent in enumerate(point.agents):
        phi, gamma = np.array(agent.phi), np.array(agent.gamma)
        expected = phi - gamma @ np.array([[2069.0, 1.114]])
        assert A[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] == pytest.approx(expected, rel=1e-7, abs=1e-9)
    assert np.count_nonzero(A - np.kron(np.eye(3), np.ones((2, 2))) * A) == 0  # no coupling at all


def test_the_rings_summed_integrals_are_taken_out_exactly():
    """(4.8)'s integrals sum to zero on a ring at every step: that mode has |lambda| = 1 in the full
    loop and is removed before the verdict, with no other eigenvalue touched."""
    spec = load(SCENARIOS / "ch4_cnc_sync.yaml", ["duration=0.3"])
    prepared = check.prepare(spec)
    laws, point = check.laws_of(spec), prepared.check.points[3]
    full = np.abs(np.linalg.eigvals(G.closed_loop(laws, spec.topology, point)))
    kept = G.point_spectrum(laws, spec.topology, point)
    assert full.size == kept.size + 1  # one DOF per agent: one summed integral
    assert np.sum(np.abs(full - 1.0) < 1e-9) == np.sum(np.abs(kept - 1.0) < 1e-9) + 1


def test_ch3_conditions_catch_unequal_alpha_and_the_books_delta_c():
    spec = load(SCENARIOS / "ch3_tracking_sync.yaml", ["duration=0.1"])
    prepared = check.prepare(spec)
    report = check.evaluate(spec, prepared.check)
    failed = {(c.theorem, c.agent, c.statement.split(":")[0]) for c in report.conditions if not c.holds}
    assert failed == {("Theorem 3.2", 1, "Delta_C >= |K_C - C_i|"), ("Theorem 3.2", 2, "Delta_C >= |K_C - C_i|")}
    mixed = check.evaluate(spec, prepared.check, {1: {"alpha": 6.0}, 2: {"alpha": 6.0}})
    positive = next(c for c in mixed.conditions if c.statement.startswith("(I + alpha T) positive"))
    assert not positive.holds and positive.lhs < 0  # alpha = diag(6, 6, 0.5): not positive definite
    assert check.evaluate(spec, prepared.check, {i: {"alpha": 6.0} for i in (1, 2, 3)}).conditions[0].holds


def test_theorem_4_1_needs_k_r_above_the_coupling_rate_term():
    spec = load(SCENARIOS / "ch4_cnc_sync.yaml", ["duration=0.3"])
    prepared = check.prepare(spec)
    bounds = tuple(dataclasses.replace(b, task_inertia_rate=150.0) for b in prepared.check.bounds)
    report = check.evaluate(spec, dataclasses.replace(prepared.check, bounds=bounds))
    k_r = [c for c in report.conditions if c.statement.startswith("lambda_min(K_r)")]
    assert [(c.agent, c.holds) for c in k_r] == [(1, False), (2, False)]  # k_r = 100 < 150
    uniform = [c for c in report.conditions if "equal on every agent" in c.statement]
    assert len(uniform) == 3 and all(c.uniform and c.holds for c in uniform)


def test_a_live_change_is_refused_only_for_what_it_breaks():
    spec = load(SCENARIOS / "ch4_cnc_sync.yaml", ["duration=0.3"])
    prepared = check.prepare(spec)
    ring = LiveCheck(spec.agents, prepared.check, spec.topology)
    assert ring.refusal(1, {"beta": 100.0}) is None  # ring-uniform: rolled out agent by agent
    assert "VIOLATED" in ring.report(ring.candidate(1, {"beta": 100.0})).violations()[0]
    assert "sampled loop" in ring.refusal(2, {"k_r": 5000.0})
    lenient = LiveCheck(
        spec.agents, dataclasses.replace(prepared.check, allow_unproven=("sampled loop",)), spec.topology
    )
    assert lenient.refusal(2, {"k_r": 5000.0}) is None
    ring.accept(2, {"k_r": 120.0})
    assert ring.laws[1].gains.k_r.tolist() == [120.0] and ring.report().proven
