"""The planner's supervision policy (core.supervision) and the Ch.8 scenario checks, without ROS."""

import numpy as np
import pytest

from support import SCENARIOS
from sync_control.core.supervision import SupervisionSpec, Supervisor
from sync_tools.scenario import ScenarioError, load

DT = 0.005


def test_the_error_rule_abandons_after_the_bound_held_longer_than_the_time():
    sup = Supervisor(SupervisionSpec(error_bound=0.5, error_time_s=0.02), n=4, dt=DT)
    big, small = np.array([0.6, 0.0]), np.array([0.1, 0.0])
    decided = []
    for k in range(10):
        errors = {i: small for i in sup.live()}
        errors[3] = big if k != 2 else small  # one step back under the bound restarts the streak
        decided += sup.judge(k, errors, from_step=k + 4)
    # the streak restarts at k = 3; (k - 3 + 1) * 5 ms > 20 ms first at k = 7
    assert [(a.agent, a.from_step) for a in decided] == [(3, 11)]
    assert sup.abandoned_at(10) == frozenset() and sup.abandoned_at(11) == {3}
    assert "error rule" in decided[0].reason and sup.live() == [1, 2, 4]


def test_refusals_unknown_agent_already_abandoned_and_the_last_live_ones():
    sup = Supervisor(SupervisionSpec(min_live=2), n=3, dt=DT)
    assert "not on the ring (1..3)" in sup.refusal(4)
    sup.abandon(1, 5, "requested")
    assert "already abandoned (from step 5)" in sup.refusal(1)
    assert "last 2 live agents" in sup.refusal(2)


def test_the_silence_rule():
    sup = Supervisor(SupervisionSpec(silence_s=0.5), n=3, dt=DT)
    assert sup.silent({1: 0.1, 2: 0.6, 3: 0.0}, from_step=40)[0].agent == 2
    assert sup.silent({1: 0.9, 3: 0.9}, from_step=41) == []  # the last two stay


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
