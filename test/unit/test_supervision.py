"""The planner's supervision policy (core.supervision) and the Ch.8 scenario checks, without ROS."""

import numpy as np
import pytest

from support import SCENARIOS
from sync_control.core.supervision import ErrorSample, SupervisionSpec, Supervisor
from sync_control.core.topology import Topology
from sync_tools.scenario import ScenarioError, load

DT = 0.005


def sample(e, c=1.0):
    e = np.asarray(e, dtype=float)
    return ErrorSample(e=e, w=c * e, c=np.full_like(e, c))


def test_the_error_rule_abandons_after_the_bound_held_longer_than_the_time():
    sup = Supervisor(SupervisionSpec(error_bound=0.5, error_time_s=0.02), Topology.ring(4), dt=DT)
    big, small = sample([0.6, 0.0]), sample([0.1, 0.0])
    decided = []
    for k in range(10):
        errors = {i: small for i in sup.live()}
        errors[3] = big if k != 2 else small  # one step back under the bound restarts the streak
        decided += sup.judge(k, errors, from_step=k + 4)
    # the streak restarts at k = 3; (k - 3 + 1) * 5 ms > 20 ms first at k = 7
    assert [(a.agent, a.from_step) for a in decided] == [(3, 11)]
    assert sup.abandoned_at(10) == frozenset() and sup.abandoned_at(11) == {3}
    assert "error rule" in decided[0].reason and sup.live() == [1, 2, 4]


def test_the_coupled_error_subtracts_what_the_coupling_asks_for():
    """E_i = c_i e_i + beta Int(eps_i - eps_{i-1}) (8.8) from the published w, integrated as the laws
    do: on a 3-ring with w = (3, 1, 1) held, eps_1 - eps_0 = 2 w_1 - w_2 - w_3 = 4 and agent 2's,
    agent 3's = -2; after k steps c^-1 E = c^-1 (w + beta k dt L w)."""
    beta, c = 10.0, 2.0
    sup = Supervisor(SupervisionSpec(error_bound=1e9, coupling_beta=(beta,)), Topology.ring(3), dt=DT)
    samples = {1: sample([1.5], c), 2: sample([0.5], c), 3: sample([0.5], c)}
    for k in range(3):
        shares = sup.own_errors(k, samples)
    laplacian = {1: 4.0, 2: -2.0, 3: -2.0}
    for i, share in shares.items():
        assert share[0] == pytest.approx((c * samples[i].e[0] + beta * 2 * DT * laplacian[i]) / c)
    # an abandoned neighbour counts as w = 0 (a virtual robot), as in the agents' laws
    sup = Supervisor(SupervisionSpec(error_bound=1e9, coupling_beta=(beta,)), Topology.ring(3), dt=DT)
    sup.abandon(3, 0, "requested")
    sup.own_errors(0, {1: samples[1], 2: samples[2]})
    share = sup.own_errors(1, {1: samples[1], 2: samples[2]})[1][0]
    assert share == pytest.approx((3.0 + beta * DT * (2 * 3.0 - 1.0 - 0.0)) / c)


def test_without_a_coupled_error_the_rule_judges_e():
    sup = Supervisor(SupervisionSpec(error_bound=0.5), Topology.chain(3), dt=DT)
    assert sup.own_errors(0, {1: sample([0.7], 3.0)})[1].tolist() == [0.7]


def test_refusals_unknown_agent_already_abandoned_and_the_last_live_ones():
    sup = Supervisor(SupervisionSpec(min_live=2), Topology.ring(3), dt=DT)
    assert "not on the ring (1..3)" in sup.refusal(4)
    sup.abandon(1, 5, "requested")
    assert "already abandoned (from step 5)" in sup.refusal(1)
    assert "last 2 live agents" in sup.refusal(2)


def test_the_silence_rule_counts_sim_steps():
    sup = Supervisor(SupervisionSpec(silence_s=0.5), Topology.ring(3), dt=DT)
    limit = round(0.5 / DT)
    assert sup.silent({1: 1, 2: limit, 3: 0}, from_step=40) == []  # exactly silence_s is not more
    (found,) = sup.silent({1: 1, 2: limit + 1, 3: 0}, from_step=40)
    assert (found.agent, found.from_step) == (2, 40)
    assert f"({limit + 1} steps)" in found.reason and "sim time" in found.reason
    assert sup.silent({1: 10 * limit, 3: 10 * limit}, from_step=41) == []  # the last two stay
    # 6 x 0.05 s is 0.30000000000000004 s in floating point, and still not more than 0.3 s
    coarse = Supervisor(SupervisionSpec(silence_s=0.3), Topology.ring(3), dt=0.05)
    assert coarse.silent({1: 6}, from_step=0) == [] and coarse.silent({1: 7}, from_step=0)[0].agent == 1


@pytest.mark.parametrize(
    "override, message",
    [
        ("plan.shape=heart", "plan.shape: 'heart' is not one of"),
        ("plan.phi_deg=[9.0, 27.0]", "plan.phi_deg: need 20 numbers (one per n)"),
        ("plan.phi_deg.4=90.0", "robot 5 is on the shape's y axis at t = 0.000 s"),
        ("agents.3.plant.mass_kg=-1", "agents.3.plant.mass_kg: -1"),
        ("supervision.error_bound=-1", "supervision.error_bound: -1 outside the allowed range"),
        ("supervision.nope=1", "supervision.nope: unknown field"),
        ("law.model.mass=-2", "law.model.mass: -2 outside the allowed range [0, inf) kg"),
    ],
)
def test_bad_formation_input_gets_one_error_naming_the_field(override, message):
    with pytest.raises(ScenarioError) as err:
        load(SCENARIOS / "ch8_failure.yaml", [override])
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_an_agent_silenced_then_heard_again_for_readmit_after_s_is_taken_back():
    """dt 0.05 s, silence 0.3 s (6 steps), readmission after 1 s (20 steps) of messages."""
    spec = SupervisionSpec(silence_s=0.3, readmit_after_s=1.0)
    sup = Supervisor(spec, Topology.ring(4), dt=0.05)
    (found,) = sup.silent({2: 7}, from_step=50)
    assert found.rule == "silence" and sup.abandoned_at(50) == {2}
    # messages again from progress 60 on, one a step; a gap of 7 steps at 70 starts the count anew
    heard = [p for p in list(range(60, 65)) + list(range(72, 100)) if sup.heard(2, p, from_step=p + 3)]
    assert heard == [92]  # 20 steps after 72
    (record,) = sup.records
    assert (record.from_step, record.until_step) == (50, 95) and 2 in sup.live()
    assert sup.abandoned_at(94) == {2} and sup.abandoned_at(95) == frozenset()
    # abandoned again later: a second record, the first stays closed
    sup.silent({2: 7}, from_step=120)
    assert [(r.from_step, r.until_step) for r in sup.records] == [(50, 95), (120, None)]


def test_error_and_requested_abandonments_are_never_readmitted():
    sup = Supervisor(SupervisionSpec(silence_s=0.3, readmit_after_s=0.1), Topology.ring(4), dt=0.05)
    sup.abandon(1, 10, "requested")
    assert not any(sup.heard(1, p, from_step=p) for p in range(100))
    off = Supervisor(SupervisionSpec(silence_s=0.3), Topology.ring(4), dt=0.05)
    off.silent({3: 7}, from_step=0)
    assert not any(off.heard(3, p, from_step=p) for p in range(100)) and 3 not in off.live()
