"""ros/params.py on a real rclpy node (no graph): gain descriptors, refusals, structural values, the spec file."""

import json

import pytest
import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from sync_control.core.laws import build_law
from sync_control.core.topology import Topology
from sync_control.ros.params import declare_config, declare_gains, declare_spec, parameter_file_text, read_spec, section


@pytest.fixture
def make_node(domain_id):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    nodes = []

    def make(overrides=()):
        node = rclpy.create_node(f"params_probe_{len(nodes)}", context=context, parameter_overrides=list(overrides))
        nodes.append(node)
        return node

    yield make
    for node in nodes:
        node.destroy_node()
    rclpy.shutdown(context=context)


def test_gains_are_declared_with_ranges_and_refused_changes_leave_the_law_alone(make_node):
    node = make_node()
    law = build_law("synchronous_tracking", 1, Topology.ring(3), 1, {"alpha": 0.5})
    declare_gains(node, law.gains)
    descriptor = node.describe_parameter("alpha")
    assert descriptor.type == ParameterType.PARAMETER_DOUBLE and not descriptor.read_only
    assert (descriptor.floating_point_range[0].from_value, descriptor.floating_point_range[0].to_value) == (0.0, 10.0)
    assert node.get_parameter("k_p").value == 2069.0
    refused = node.set_parameters([Parameter("alpha", value=11.0)])[0]
    assert not refused.successful and "out of range" in refused.reason  # the descriptor's range, checked by rclpy
    refused = node.set_parameters([Parameter("alpha", value=float("nan"))])[0]
    assert not refused.successful
    assert law.gains.alpha.tolist() == [0.5]
    # All or nothing: one bad value in a batch changes none of them.
    results = node.set_parameters_atomically([Parameter("alpha", value=0.2), Parameter("k_p", value=-1.0)])
    assert not results.successful and law.gains.alpha.tolist() == [0.5]
    assert node.set_parameters([Parameter("alpha", value=0.2)])[0].successful
    assert law.gains.alpha.tolist() == [0.2]


def test_per_dof_gains_take_one_value_or_one_per_dof(make_node):
    node = make_node([Parameter("k_r", value=[80.0, 80.0, 100.0])])
    law = build_law("model_based_synchronization", 1, Topology.ring(2), 3, {}, dt=1e-3, model=_axis_model(3))
    declare_gains(node, law.gains)
    assert law.gains.k_r.tolist() == [80.0, 80.0, 100.0]  # the override at start was applied
    assert node.describe_parameter("k_r").type == ParameterType.PARAMETER_DOUBLE_ARRAY
    assert node.set_parameters([Parameter("k_r", value=50.0)])[0].successful
    assert law.gains.k_r.tolist() == [50.0, 50.0, 50.0]
    refused = node.set_parameters([Parameter("k_r", value=[1.0, 2.0])])[0]
    assert not refused.successful and "3 values (one per DOF) or one" in refused.reason
    refused = node.set_parameters([Parameter("k_r", value=[1.0, float("nan"), 2.0])])[0]
    assert not refused.successful and "expected a finite number, got nan" in refused.reason  # ours: no array range
    assert law.gains.k_r.tolist() == [50.0, 50.0, 50.0]


def _axis_model(n):
    from sync_control.core.laws.manipulator import build_model

    return build_model({"regressor": "axis", "theta": [1.0, 0.0] * n}, None, n)


def test_structural_parameters_are_read_only_and_checked(make_node):
    node = make_node([Parameter("index", value=0), Parameter("n", value=4)])
    with pytest.raises(ValueError, match=r"parameter index: outside the allowed range \[1, 1000\]"):
        declare_config(node, "index", 1, "ring index", 1, 1000)
    with pytest.raises(ValueError, match="parameter n = 4: the run spec sets 3; drop the override"):
        declare_spec(node, "n", 3, "number of agents")
    declare_spec(node, "law", "pd", "control law")
    assert not node.set_parameters([Parameter("law", value="pd")])[0].successful  # read-only


def test_the_spec_file_is_read_by_section(make_node, tmp_path):
    path = tmp_path / "run_spec.json"
    path.write_text(json.dumps({"sim": {"steps": 3}}))
    spec = read_spec(make_node([Parameter("spec_file", value=str(path))]))
    assert section(spec, "sim") == {"steps": 3}
    with pytest.raises(ValueError, match="no section 'planner'"):
        section(spec, "planner")
    with pytest.raises(ValueError, match="No such file"):
        read_spec(make_node([Parameter("spec_file", value=str(tmp_path / "none.json"))]))
    with pytest.raises(ValueError, match="spec_file: not set"):
        read_spec(make_node())


def test_a_gain_change_the_ring_check_refuses_changes_nothing(make_node):
    node = make_node()
    law = build_law("synchronous_tracking", 1, Topology.ring(3), 1, {"alpha": 0.5})
    seen = []
    declare_gains(
        node,
        law.gains,
        validate=lambda changes: "too much" if changes.get("k_d", [0])[0] > 2 else None,
        accepted=seen.append,
    )
    refused = node.set_parameters([Parameter("k_d", value=3.0)])[0]
    assert not refused.successful and refused.reason == "outside the run's guarantees: too much"
    assert law.gains.k_d.tolist() == [1.114] and seen == []
    assert node.set_parameters([Parameter("k_d", value=1.5)])[0].successful
    assert law.gains.k_d.tolist() == [1.5] and seen == [{"k_d": [1.5]}]


def test_integers_for_double_gains_are_taken_as_doubles(make_node):
    # What `ros2 param set /agent_1/controller alpha 1` sends: an INTEGER; rclpy alone would refuse it.
    node = make_node()
    law = build_law("synchronous_tracking", 1, Topology.ring(3), 1, {"alpha": 0.5})
    seen = []
    declare_gains(node, law.gains, accepted=seen.append)
    node.declare_parameter("other", 3)  # not a gain: passed on untouched
    assert node.set_parameters([Parameter("alpha", Parameter.Type.INTEGER, 1)])[0].successful
    got = node.get_parameter("alpha")
    assert got.type_ == Parameter.Type.DOUBLE and got.value == 1.0 and isinstance(got.value, float)
    assert law.gains.alpha.tolist() == [1.0] and seen == [{"alpha": [1.0]}]
    assert node.set_parameters_atomically(
        [Parameter("k_p", Parameter.Type.INTEGER, 2000), Parameter("other", Parameter.Type.INTEGER, 4)]
    ).successful
    assert node.get_parameter("k_p").type_ == Parameter.Type.DOUBLE and law.gains.k_p.tolist() == [2000.0]
    assert node.get_parameter("other").type_ == Parameter.Type.INTEGER and node.get_parameter("other").value == 4
    # Out of range as an integer: the descriptor's range refuses the converted value.
    refused = node.set_parameters([Parameter("alpha", Parameter.Type.INTEGER, 11)])[0]
    assert not refused.successful and "out of range" in refused.reason
    # Not numbers: refused by rclpy's type check, as before.
    for wrong in (
        Parameter("alpha", Parameter.Type.STRING, "1"),
        Parameter("alpha", Parameter.Type.BOOL, True),
        Parameter("alpha", Parameter.Type.INTEGER_ARRAY, [1]),
    ):
        refused = node.set_parameters([wrong])[0]
        assert not refused.successful and "Wrong parameter type, expected 'Type.DOUBLE'" in refused.reason, wrong.type_
    assert law.gains.alpha.tolist() == [1.0] and node.get_parameter("alpha").value == 1.0


def test_integers_for_per_dof_gains_are_taken_as_doubles(make_node):
    node = make_node()
    law = build_law("model_based_synchronization", 1, Topology.ring(2), 3, {}, dt=1e-3, model=_axis_model(3))
    declare_gains(node, law.gains)
    assert node.set_parameters([Parameter("k_r", Parameter.Type.INTEGER_ARRAY, [80, 80, 100])])[0].successful
    got = node.get_parameter("k_r")
    assert got.type_ == Parameter.Type.DOUBLE_ARRAY and list(got.value) == [80.0, 80.0, 100.0]
    assert law.gains.k_r.tolist() == [80.0, 80.0, 100.0]
    assert node.set_parameters([Parameter("k_r", Parameter.Type.INTEGER, 50)])[0].successful  # one for all DOFs
    got = node.get_parameter("k_r")
    assert got.type_ == Parameter.Type.DOUBLE and got.value == 50.0 and law.gains.k_r.tolist() == [50.0] * 3
    refused = node.set_parameters([Parameter("k_r", Parameter.Type.INTEGER_ARRAY, [1, 2])])[0]
    assert not refused.successful and "3 values (one per DOF) or one" in refused.reason
    high = law.gains.specs["k_r"].high
    refused = node.set_parameters([Parameter("k_r", Parameter.Type.INTEGER_ARRAY, [1, int(high) + 1, 2])])[0]
    assert not refused.successful and "outside the allowed range" in refused.reason
    # A string passes rclpy (dynamic typing) and is refused by the gain's own check.
    refused = node.set_parameters([Parameter("k_r", Parameter.Type.STRING, "50")])[0]
    assert not refused.successful and refused.reason.startswith("k_r: expected ")
    refused = node.set_parameters([Parameter("k_r", Parameter.Type.BOOL_ARRAY, [True, False, True])])[0]
    assert not refused.successful and "expected numbers" in refused.reason
    assert law.gains.k_r.tolist() == [50.0] * 3 and node.get_parameter("k_r").value == 50.0


@pytest.mark.parametrize("text", ["6850161722e0", "123456789012", "1e5", "true", "nan", ".inf", "0x1f", ""])
def test_the_launchers_parameter_file_gives_strings_that_look_like_numbers_as_strings(tmp_path, domain_id, text):
    """A run_id is 12 random hex digits; one like `6850161722e0` once came out of rcl's parser as a
    DOUBLE and crashed a node (clean-clone CI). The file goes through rcl's own parser here."""
    params = tmp_path / "params.yaml"
    params.write_text(parameter_file_text({"/probe": {"ros__parameters": {"run_id": text, "index": 2}}}))
    context = rclpy.Context()
    rclpy.init(args=["--ros-args", "--params-file", str(params)], context=context, domain_id=domain_id)
    try:
        node = rclpy.create_node("probe", context=context)
        assert node.declare_parameter("run_id", "").value == text
        assert node.declare_parameter("index", 0).value == 2
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
