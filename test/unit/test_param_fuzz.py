"""Parameter values fuzzed against a real rclpy node's gains (hypothesis, derandomized): every value,
of every parameter type the service can carry, is either applied within the gain's range or refused
with a reason; the law never holds a value it refused, a NaN, or one out of range."""

import math

import numpy as np
import pytest
import rclpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue

from sync_control.core.laws import build_law
from sync_control.core.laws.manipulator import build_model
from sync_control.core.topology import Topology
from sync_control.ros.params import declare_gains

EXAMPLES = 600
value = st.one_of(
    st.builds(lambda v: ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v), st.floats()),
    st.builds(
        lambda v: ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v),
        st.integers(-(2**63), 2**63 - 1),
    ),
    st.builds(lambda v: ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v), st.text(max_size=20)),
    st.builds(lambda v: ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v), st.booleans()),
    st.builds(
        lambda v: ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=v),
        st.lists(st.floats(), max_size=5),
    ),
    st.builds(
        lambda v: ParameterValue(type=ParameterType.PARAMETER_INTEGER_ARRAY, integer_array_value=v),
        st.lists(st.integers(-(2**63), 2**63 - 1), max_size=5),
    ),
)


@pytest.fixture(scope="module")
def nodes():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=232)  # no graph: the node talks to nobody
    axis = build_law("synchronous_tracking", 1, Topology.ring(3), 1, {"alpha": 0.5})
    arm = build_law(
        "model_based_synchronization",
        1,
        Topology.ring(2),
        3,
        {},
        dt=1e-3,
        model=build_model({"regressor": "axis", "theta": [1.0, 0.0] * 3}, None, 3),
    )
    made = []
    for i, law in enumerate((axis, arm)):
        node = rclpy.create_node(f"param_fuzz_{i}", context=context, start_parameter_services=False)
        declare_gains(node, law.gains)
        made.append((node, law))
    yield made
    for node, _ in made:
        node.destroy_node()
    rclpy.shutdown(context=context)


def _in_range(law, name) -> bool:
    spec = law.gains.specs[name]
    values = np.atleast_1d(getattr(law.gains, name))
    return bool(np.all(np.isfinite(values)) and np.all((values >= spec.low) & (values <= spec.high)))


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(which=st.integers(0, 1), index=st.integers(0, 100), raw=value)
def test_a_gain_takes_a_value_in_its_range_or_refuses_it_with_a_reason(nodes, which, index, raw):
    node, law = nodes[which]
    names = sorted(law.gains.specs)
    name = names[index % len(names)]
    before = np.array(getattr(law.gains, name), dtype=float, copy=True)
    try:
        result = node.set_parameters(
            [rclpy.parameter.Parameter.from_parameter_msg(ParameterMsg(name=name, value=raw))]
        )[0]
    except (
        rclpy.exceptions.InvalidParameterTypeException,
        rclpy.exceptions.InvalidParameterValueException,
        rclpy.exceptions.ParameterImmutableException,
    ) as refused:
        result = None
        assert str(refused)
    if result is None or not result.successful:
        assert result is None or result.reason
        assert np.array_equal(np.array(getattr(law.gains, name), dtype=float), before, equal_nan=True)
    assert _in_range(law, name), (name, getattr(law.gains, name))
    assert not math.isnan(float(np.atleast_1d(getattr(law.gains, name))[0]))
