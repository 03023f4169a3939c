"""Parameters of the graph's nodes: the run spec they start from, structural values, live gains.

A node reads its part of the run spec (`section`) from the resolved JSON the launcher wrote
(read-only parameter `spec_file`). Structural values are read-only parameters, declared with the
spec's values so that `ros2 param get` shows what the node runs with (`declare_spec`).

A law's gains are live parameters: DOUBLE for a scalar gain or a one-DOF agent, DOUBLE_ARRAY for
a per-DOF gain of a multi-DOF agent. Integers are taken for them, as `ros2 param set ... k_p 2000`
sends an INTEGER (`_as_doubles`). A change is checked by the law's own `ParameterSpec`: type,
length, finite, range. A refused change returns the reason through the standard parameter
service and leaves the law as it was; an accepted one is used from the next control step on.
"""

from __future__ import annotations

import functools

import yaml
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from sync_control.core.params import Gains
from sync_control.core.specs import read_json


def declare_gains(node: Node, gains: Gains, validate=None, accepted=None) -> None:
    """Declare every gain with its descriptor and the law's value (a `--ros-args -p` override wins).

    An INTEGER (a per-DOF gain's INTEGER_ARRAY) is taken as the DOUBLE (DOUBLE_ARRAY) it names, as
    the ros2 CLI sends `k_p 2000`. A change must pass the gains' own checks and then
    `validate({name: value})`, which returns the reason to refuse it or None (the ring's
    guarantees); `accepted(changes)` learns what was applied.
    Raises ValueError naming the gain if an override is refused.
    """
    n_dof = gains.n_dof
    per_dof = set()
    for name, spec in gains.specs.items():
        scalar = n_dof == 1 or not spec.per_dof
        if not scalar:
            per_dof.add(name)
        uniform = " Must be equal on every agent (the stability proof needs it)." if spec.ring_uniform else ""
        descriptor = ParameterDescriptor(
            name=name,
            type=ParameterType.PARAMETER_DOUBLE if scalar else ParameterType.PARAMETER_DOUBLE_ARRAY,
            description=f"{spec.description} [{spec.unit}]{uniform}",
            additional_constraints=f"finite, in [{spec.low}, {spec.high}]"
            + ("" if scalar else f", one or {n_dof} values"),
            floating_point_range=[FloatingPointRange(from_value=spec.low, to_value=spec.high)] if scalar else [],
            # A per-DOF gain takes one value for all DOFs or one per DOF (`k_r 100` or `k_r [80, 80, 100]`).
            dynamic_typing=not scalar,
        )
        value = getattr(gains, name)
        given = node.declare_parameter(name, float(value[0]) if scalar else value.tolist(), descriptor).value
        gains.set(name, given)
    # Before rclpy's own type check (which knows only the declared DOUBLE), so that integers pass it.
    node.add_pre_set_parameters_callback(lambda params: _as_doubles(gains, per_dof, params))
    node.add_on_set_parameters_callback(lambda params: _apply(node, gains, params, validate, accepted))


def _as_doubles(gains: Gains, per_dof: set[str], params: list[Parameter]) -> list[Parameter]:
    """The parameters to set, a gain's INTEGER as a DOUBLE and a per-DOF gain's INTEGER_ARRAY as a DOUBLE_ARRAY.

    Everything else is left as given, so strings, booleans and a scalar gain's array are refused
    with the usual reason; the range checks see the converted value.
    """
    converted = []
    for p in params:
        if p.name in gains.specs and p.type_ == Parameter.Type.INTEGER:
            p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
        elif p.name in per_dof and p.type_ == Parameter.Type.INTEGER_ARRAY:
            p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in p.value])
        converted.append(p)
    return converted


def _apply(node: Node, gains: Gains, params: list[Parameter], validate, accepted) -> SetParametersResult:
    """All-or-nothing: validate every changed gain first, then apply them together."""
    checked = []
    for p in params:
        if p.name not in gains.specs:
            continue
        try:
            checked.append((p.name, gains.specs[p.name].check(p.value, gains.n_dof)))
        except ValueError as err:
            node.get_logger().warning(f"refused {p.name} = {p.value!r}: {err}")
            return SetParametersResult(successful=False, reason=str(err))
    changes = {name: value.tolist() for name, value in checked}
    reason = validate(changes) if validate is not None and changes else None
    if reason:
        reason = f"outside the run's guarantees: {reason}"
        node.get_logger().warning(f"refused {', '.join(changes)}: {reason}")
        return SetParametersResult(successful=False, reason=reason)
    for name, value in checked:
        gains.set(name, value)
        node.get_logger().info(f"{name} = {value.tolist()} from the next step on")
    if accepted is not None and changes:
        accepted(changes)
    return SetParametersResult(successful=True)


def declare_config(node: Node, name: str, default, description: str, low=None, high=None):
    """Declare a read-only parameter the launcher sets (index, spec_file) and return its value.

    Numeric ones carry their range; the value from the parameter file is checked against it here,
    since ROS applies descriptor ranges only to later changes.
    """
    descriptor = ParameterDescriptor(name=name, description=description, read_only=True)
    if isinstance(default, int) and not isinstance(default, bool):
        descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    elif isinstance(default, float):
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high))]
    try:
        value = node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterValueException, InvalidParameterTypeException):
        raise ValueError(
            f"parameter {name}: outside the allowed range [{low}, {high}] or of the wrong type "
            f"(expected {type(default).__name__})"
        ) from None
    if low is not None and not low <= value <= high:
        raise ValueError(f"parameter {name} = {value} outside the allowed range [{low}, {high}]")
    return value


def declare_spec(node: Node, name: str, value, description: str) -> None:
    """A read-only parameter showing a value of the node's spec; an override must agree with it."""
    given = node.declare_parameter(
        name,
        value,
        ParameterDescriptor(name=name, description=f"{description} (from the run spec; read-only)", read_only=True),
    ).value
    if given != value:
        raise ValueError(f"parameter {name} = {given!r}: the run spec sets {value!r}; drop the override")


def read_spec(node: Node) -> dict:
    """The run spec named by the read-only parameter `spec_file` (its JSON form, by section)."""
    path = declare_config(node, "spec_file", "", "the run spec (JSON) the launcher resolved from the scenario")
    if not path:
        raise ValueError("parameter spec_file: not set (start the graph with launch.sh)")
    return read_spec_file(path)


@functools.lru_cache(maxsize=4)
def read_spec_file(path: str) -> dict:
    """The run spec file's JSON, parsed once per process; the nodes of a process share it, read-only."""
    return read_json(path)


def section(spec: dict, key: str):
    """Section `key` of a run spec read by `read_spec`; ValueError if it has none."""
    if key not in spec:
        raise ValueError(f"the run spec has no section {key!r}")
    return spec[key]


class _QuotedStrings(yaml.SafeDumper):
    """A YAML dumper that double-quotes every string, so that rcl's parameter-file parser reads it as STRING.

    rcl types an unquoted scalar by what it reads as: `6850161722e0` is a DOUBLE to it, a plain
    string to PyYAML's YAML 1.1 resolver.
    """


_QuotedStrings.add_representer(
    str, lambda dumper, text: dumper.represent_scalar("tag:yaml.org,2002:str", text, style='"')
)


def parameter_file_text(params: dict) -> str:
    """A ROS 2 parameter file (`{node: {ros__parameters: {...}}}`) whose strings rcl reads as STRING."""
    return yaml.dump(params, Dumper=_QuotedStrings)
