"""Scenario resolution: one RunSpec with every node's spec, defaults explicit, frozen, exact in JSON."""

import dataclasses
import json

import numpy as np
import pytest
import yaml

from support import SCENARIOS
from sync_control.core.specs import from_data, thaw, to_data
from sync_sim.plants import AXIS_PRESETS
from sync_tools.reference import run_reference
from sync_tools.scenario import RunSpec, ScenarioError, apply_override, load, validate


def raw(name):
    return yaml.safe_load((SCENARIOS / name).read_text())


def test_a_ch3_scenario_resolves_into_node_specs():
    spec = load(SCENARIOS / "ch3_tracking_sync.yaml", ["agents.1.gains={k_p: 1000}"])
    assert (spec.n, spec.steps, spec.dt_ns, spec.unit, spec.mode) == (3, 1600, 250_000, "rad", "lockstep")
    agent = spec.agents[1]
    # Every gain of the law is explicit; agent 2 overrides k_p, the rest comes from law.gains.
    assert set(agent.gains) == {"k_p", "k_d", "alpha", "k_e", "k_h", "k_c", "delta_h", "delta_c", "robust_width"}
    assert agent.gains["k_p"] == 1000.0 and spec.agents[0].gains["k_p"] == 2069.0
    assert isinstance(agent.gains["k_p"], float)
    assert agent.effort_names == ("agent_2_joint_1",) and agent.robot_description is None and agent.model is None
    # Presets are expanded into their physical data.
    assert dict(spec.sim.plants[1].config) == dataclasses.asdict(AXIS_PRESETS["pcb_drill_y"])
    assert spec.planner.start == (0.0, 0.0, 0.0) and spec.planner.ring_uniform == ({}, {}, {})


def test_an_arm_scenario_resolves_base_auto_and_theta_into_numbers():
    spec = load(SCENARIOS / "ch5_four_arms_sync.yaml")
    model = spec.agents[0].model
    assert isinstance(model["base"], tuple) and len(model["base"]) == 3
    assert model["theta"] == (0.042667, 0.010667, 0.016) and spec.unit == "m"
    assert spec.agents[0].robot_description.startswith("<?xml") or "<robot" in spec.agents[0].robot_description
    crs = load(SCENARIOS / "ch5_crs_sync.yaml")
    assert len(crs.agents[0].model["theta"]) == 12  # theta_hat(0) given in the file
    assert crs.sim.plants[0].config["payload"]["mass"] == 0.5


def test_the_spec_is_frozen():
    spec = load(SCENARIOS / "ch3_tracking_sync.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.agents[0].law = "pd"
    with pytest.raises(TypeError):
        spec.agents[0].gains["k_p"] = 1.0
    with pytest.raises(TypeError):
        spec.planner.plan["displacement"][0] = 1.0


@pytest.mark.parametrize("name", ["ch3_disturbed_sync.yaml", "ch5_four_arms_disturbed_sync.yaml"])
def test_the_json_form_reads_back_exactly_and_runs_the_same(tmp_path, name):
    spec = load(SCENARIOS / name, ["duration=0.2"])
    path = tmp_path / "run_spec.json"
    spec.write(path)
    again = RunSpec.read(path)
    assert to_data(again) == to_data(spec)
    assert json.loads(path.read_text())["agents"][0]["index"] == 1
    a, b = run_reference(spec), run_reference(again)
    assert np.array_equal(a.tau, b.tau) and np.array_equal(a.q, b.q)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda r: r.update(colour="red"), "colour: unknown field"),
        (lambda r: r.update(dt=0.0), "dt: 0.0 outside the allowed range"),
        (lambda r: r.update(agents=r["agents"][:1]), "agents: need a list of at least 2 agents"),
        (lambda r: r["law"].update(model={"regressor": "axis"}), "law.model: law synchronous_tracking takes no model"),
        (lambda r: r["law"].update(name="fuzzy"), "law.name: 'fuzzy' is not one of"),
        (lambda r: r["law"]["gains"].update(alpha=-1.0), "law.gains.alpha: -1.0 outside the allowed range"),
        (lambda r: r["plan"].update(displacement=[1.0]), "plan.displacement: need 3 numbers"),
        (lambda r: r.update(faults={"policy": "panic"}), "faults.policy: 'panic' is not one of 'hold', 'virtual'"),
        (lambda r: r.update(sim={"integrator": "euler"}), "sim.integrator: 'euler' is not one of"),
        (
            lambda r: r.update(disturbances=[{"agent": 4, "start": 0, "end": 1, "amplitude": 1}]),
            "disturbances.0.agent: 4 outside the allowed range \\[1, n = 3\\]",
        ),
        (lambda r: r.update(allow_unproven="yes"), "allow_unproven: expected true, false or a list"),
        (lambda r: r.update(allow_unproven=["Lemma 2"]), "allow_unproven: expected true, false or a list"),
        (lambda r: r.update(check={"points": 0}), "check.points: 0 outside the allowed range \\[1, 500\\]"),
        (
            lambda r: r.update(check={"command_delay_steps": 1}),
            "check.command_delay_steps: lockstep runs have no delay",
        ),
        (lambda r: r.update(check={"every": 3}), "check.every: unknown field"),
        (lambda r: r.update(monitor={"max_limit_reversals": 500}), "monitor.max_limit_reversals: 500 outside"),
        (lambda r: r["law"].update(normalize_alpha="yes"), "law.normalize_alpha: expected true or false"),
        (lambda r: r["law"].update(extra=1), "law.extra: unknown field"),
        (
            lambda r: (r["law"].update(normalize_alpha=True), r["agents"][1].update(gains={"alpha": 0.2})),
            "agents.1.gains.alpha: law.normalize_alpha sets each agent's alpha",
        ),
    ],
)
def test_bad_fields_are_named(edit, message):
    scenario = raw("ch3_tracking_sync.yaml")
    edit(scenario)
    with pytest.raises(ScenarioError, match=message):
        validate(scenario)


def test_allow_unproven_and_normalize_alpha_resolve():
    spec = load(
        SCENARIOS / "ch3_tracking_sync.yaml",
        ["plan.displacement=[6.28, 3.14, 4.71]", "law.normalize_alpha=true", "allow_unproven=true"],
    )
    assert [a.gains["alpha"] for a in spec.agents] == [(0.5,), (0.25,), (0.375,)]
    assert spec.allow_unproven == ("",)
    assert load(SCENARIOS / "ch3_tracking_sync.yaml").allow_unproven == ("Theorem 3.2",)
    realtime = load(SCENARIOS / "ch3_live_tuning.yaml").check_settings
    assert (realtime.neighbour_delay_steps, realtime.command_delay_steps) == (1, 0)
    assert load(SCENARIOS / "ch3_tracking_pd.yaml").agents[0].monitor.effort_limit == (15.0,)


def test_ring_uniform_gains_must_agree():
    scenario = raw("ch4_cnc_sync.yaml")
    scenario["agents"][1]["gains"] = {"beta": 100.0}
    with pytest.raises(ScenarioError, match=r"agents.1.gains.beta: \[100.0\] differs from agent 1's \[170.0\]"):
        validate(scenario)


def test_overrides_and_their_errors():
    scenario = raw("ch3_tracking_sync.yaml")
    apply_override(scenario, "agents.2.initial.q=[0.1]")
    apply_override(scenario, "law.gains.alpha=0.3")
    assert scenario["agents"][2]["initial"] == {"q": [0.1]} and scenario["law"]["gains"]["alpha"] == 0.3
    with pytest.raises(ScenarioError, match="agents.5 is not an index of a list of 3"):
        apply_override(scenario, "agents.5.initial.q=[0.1]")
    with pytest.raises(ScenarioError, match="expected dotted.key=value"):
        apply_override(scenario, "alpha")
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load(SCENARIOS / "missing.yaml")


def test_from_data_refills_nested_specs():
    spec = load(SCENARIOS / "ch3_setpoint_sync.yaml")
    again = from_data(RunSpec, json.loads(json.dumps(to_data(spec))))
    assert again.sim.plants[2].q0 == spec.sim.plants[2].q0 and thaw(again.planner.plan) == thaw(spec.planner.plan)
    assert again.topology.closed and again.agents[2].build_topology().successor(3) == 1
