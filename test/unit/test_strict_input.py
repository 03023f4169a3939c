"""Strict input: every level of a scenario refuses unknown fields, numbers are YAML 1.2's, every error
is one line naming the field; the format documents itself from the same declarations."""

import dataclasses

import pytest

from support import SCENARIOS
from sync_control.core.fields import check_fields
from sync_control.core.laws import LAWS
from sync_control.core.plans import PLANS
from sync_control.core.plans.shapes import SHAPES
from sync_control.core.tasks import TASKS
from sync_sim.plants import DISTURBANCE_FIELDS, PLANT_KINDS, AxisParameters
from sync_sim.plants.axis import AxisKind
from sync_tools.scenario import ScenarioError, apply_override, load, parse_yaml
from sync_tools.schema import describe

TRACKING = SCENARIOS / "ch3_tracking_sync.yaml"


@pytest.mark.parametrize(
    "assignment, message",
    [
        (
            "plan.profile.vmax=120",
            "plan.profile.vmax: unknown field for profile rest_to_rest; allowed: kind, v_max, a_max, j_max",
        ),
        ("agents.0.initail={q: [0]}", "agents.0.initail: unknown field; allowed: kind, plant, initial, gains, model"),
        ("sim.substep=2", "sim.substep: unknown field; allowed: integrator, substeps"),
        ("faults.stale_after=3", "faults.stale_after: unknown field; allowed: stale_after_steps, policy"),
        ("topology.close=true", "topology.close: unknown field; allowed: closed"),
        ("law.nmae=pd", "law.nmae: unknown field; allowed: name, gains, model, normalize_alpha"),
        (
            "disturbances=[{agent: 3, start: 0.09, end: 0.13, amplitud: 1.0}]",
            "disturbances.0.amplitud: unknown field; allowed: agent, start, end, amplitude, force, frame, efficiency",
        ),
        ("law.gains.k_x=1", "law.gains.k_x: unknown field for law synchronous_tracking; allowed: k_p, k_d"),
        ("agents.2.plant={rotor_inertia_kgm2: 1}", "agents.2.plant.load_mass_kg: missing"),
        (
            "agents.2.plant={colour: red}",
            "agents.2.plant.colour: unknown field for kind axis; allowed: rotor_inertia_kgm2",
        ),
    ],
)
def test_a_misspelt_field_is_named_with_the_allowed_ones(assignment, message):
    with pytest.raises(ScenarioError) as refused:
        load(TRACKING, [assignment])
    assert str(refused.value).startswith(f"{TRACKING}: {message}")


@pytest.mark.parametrize(
    "text, value",
    [
        ("1e9", 1e9),
        ("1E-3", 1e-3),
        ("-2e5", -2e5),
        ("1.5e3", 1500.0),
        ("+.5e1", 5.0),
        ("1_000", 1000),
        ("0x1f", 31),
        ("e9", "e9"),
        ("1e", "1e"),
    ],
)
def test_numbers_are_read_as_yaml_1_2_has_them(text, value):
    parsed = parse_yaml(text, "--set x")
    assert parsed == value and type(parsed) is type(value)


def test_a_set_value_and_a_file_read_exponents_as_numbers(tmp_path):
    assert load(TRACKING, ["duration=2e-1"]).steps == 800
    path = tmp_path / "s.yaml"
    path.write_text(TRACKING.read_text().replace("duration: 0.4", "duration: 4e-1"))
    assert load(path).steps == 1600
    with pytest.raises(ScenarioError, match=r"duration: 1000000000.0 outside the allowed range"):
        load(TRACKING, ["duration=1e9"])


@pytest.mark.parametrize(
    "assignment, message",
    [
        ("law.gains.k_p=abc", "law.gains.k_p: expected a number, got 'abc'"),
        ('law.gains.alpha="abc"', "law.gains.alpha: expected a number, got 'abc'"),
        ("law.gains.k_p=true", "law.gains.k_p: expected a number, got True"),
        ("agents.1.gains={k_d: [x]}", "agents.1.gains.k_d: expected numbers, got ['x']"),
        ("agents.0.initial.q=[true]", "agents.0.initial.q: expected a finite number, got True"),
        ("agents.0.initial.q=['1']", "agents.0.initial.q: expected a finite number, got '1'"),
        ("plan.displacement=[6.28, abc, 1]", "plan.displacement.1: expected a finite number, got 'abc'"),
        ("sim.substeps=2.5", "sim.substeps: 2.5 is not an integer"),
        ("dt=" + "1" * 400, "dt: an integer beyond the range of a double"),
        ("plan.profile=&a {kind: setpoint, x: *a}", "plan.profile.x: a YAML alias that contains itself"),
    ],
)
def test_a_value_of_the_wrong_type_is_refused_by_its_path(assignment, message):
    with pytest.raises(ScenarioError) as refused:
        load(TRACKING, [assignment])
    assert str(refused.value).startswith(f"{TRACKING}: {message}")


def test_invalid_yaml_is_one_line_with_line_and_column(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nagents: [1, 2\ndt: 0.1\n")
    with pytest.raises(ScenarioError) as refused:
        load(path)
    assert str(refused.value) == (
        f"{path}:3:3: not valid YAML: while parsing a flow sequence: expected ',' or ']', but got ':'"
    )
    path.write_text('name: "\x07"\n')
    with pytest.raises(ScenarioError, match=r"bad.yaml:1:8: not valid YAML: special characters are not allowed"):
        load(path)
    with pytest.raises(ScenarioError, match=r"--set plan value '\[1':1:3: not valid YAML: while parsing"):
        load(TRACKING, ["plan=[1"])
    with pytest.raises(ScenarioError, match=r"--set dt value '2024-13-01': not valid YAML: month must be in 1..12"):
        load(TRACKING, ["dt=2024-13-01"])


@pytest.mark.parametrize(
    "urdf, message",
    [
        (
            '<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
            '</joint><link name="b"/></robot>',
            r"not a valid URDF \(Joint \[j\] is of type REVOLUTE but it does not specify limits\)",
        ),
        ('<robot name="x"><link', r"not well-formed XML \(unclosed token: line 1, column 16\)"),
        ('<robt name="x"/>', r"the root element is <robt>; a URDF's is <robot>"),
    ],
)
def test_a_bad_urdf_is_one_line_and_nothing_on_stderr(tmp_path, capfd, urdf, message):
    path = tmp_path / "arm.urdf"
    path.write_text(urdf)
    with pytest.raises(ScenarioError, match=r"^.*: agents\.0\.plant\.urdf: " + message + "$"):
        load(SCENARIOS / "ch5_crs_sync.yaml", [f"agents.0.plant.urdf={path}"])
    assert capfd.readouterr().err == ""


def test_a_set_key_must_be_printable_and_without_empty_names():
    scenario = {"name": "x"}
    with pytest.raises(ScenarioError, match=r"--set 'a\\nb': the key has a character that is not printable"):
        apply_override(scenario, "a\nb=1")
    with pytest.raises(ScenarioError, match=r"--set a\.\.b: an empty name between dots"):
        apply_override(scenario, "a..b=1")


def test_one_helper_checks_every_mapping():
    fields = {"a": "one", "b": "two"}
    assert check_fields({"a": 1}, fields, "x.y") == {"a": 1}
    with pytest.raises(ValueError, match=r"^x\.y\.c: unknown field for kind z; allowed: a, b$"):
        check_fields({"a": 1, "c": 2}, fields, "x.y", "kind z")
    with pytest.raises(ValueError, match=r"^x\.3: unknown field; allowed: a, b$"):
        check_fields({3: 4, None: 5}, fields, "x")
    with pytest.raises(ValueError, match=r"^'a\\nb': unknown field; allowed: a, b$"):
        check_fields({"a\nb": 1}, fields, "")
    with pytest.raises(ValueError, match=r"^x: expected a mapping of a, b, got list \[1\]$"):
        check_fields([1], fields, "x")


def test_the_axis_kind_declares_exactly_the_axis_parameters():
    assert list(AxisKind.fields) == [f.name for f in dataclasses.fields(AxisParameters)]


def test_the_format_lists_every_registered_kind_and_field():
    text = describe()
    for name, kind in PLANT_KINDS.items():
        assert f"agents[i].plant, kind {name}" in text and all(f"  {field} " in text for field in kind.fields)
    for kind, plan in PLANS.items():
        assert f"plan, kind {kind}" in text and all(f"  {field} " in text for field in plan.fields)
    for kind, shape in SHAPES.items():
        assert f"with shape {kind}" in text and all(f"  {field} " in text for field in shape.fields)
    for task in TASKS.values():
        assert all(f"  {field} " in text for field in task.fields)
    for name, law in LAWS.items():
        assert f"law.gains, law {name}" in text and all(f"  {spec.name} " in text for spec in law.parameters)
    for fields in DISTURBANCE_FIELDS.values():
        assert all(f"  {field} " in text for field in fields)
    assert "  v_max  velocity limit (state units/s, [1e-9, 1e9])" in text
