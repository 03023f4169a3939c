"""The ring's guarantees in a running node: the start check's data, and every agent's live gains.

The launcher's start check (`sync_tools.check`) leaves its data in the run spec (section `check`).
An agent checks a change of its own gains against it before accepting it; the planner answers
`/planner/check` with the whole report. Both follow the other agents' accepted changes on
/parameter_events, so a check always sees the gains the ring runs with.
"""
from __future__ import annotations

from rcl_interfaces.msg import ParameterEvent
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_parameter_events

from sync_control.core.guarantees import CheckSpec, RingCheck
from sync_control.core.specs import AgentSpec, from_data

from .names import controller_node


def ring_check(node) -> RingCheck | None:
    """The RingCheck of the node's run spec (`node.run_spec`), or None if it carries no check."""
    data = node.run_spec
    if data.get("check") is None:
        return None
    agents = tuple(from_data(AgentSpec, a) for a in data["agents"])
    return RingCheck(agents, from_data(CheckSpec, data["check"]), agents[0].ring())


def follow_ring_gains(node: Node, check: RingCheck, exclude: int | None = None, on_change=None) -> None:
    """Keep `check` up to date with every agent's (but `exclude`'s) accepted gain changes;
    `on_change(index, changes)` is called after each."""
    controllers = {controller_node(i): i for i in range(1, len(check.agents) + 1) if i != exclude}

    def on_event(msg: ParameterEvent) -> None:
        i = controllers.get(msg.node)
        if i is None:
            return
        changes = {p.name: parameter_value_to_python(p.value) for p in msg.changed_parameters
                   if p.name in check.gains[i - 1]}
        if changes:
            check.accept(i, changes)
            if on_change is not None:
                on_change(i, changes)
    node.create_subscription(ParameterEvent, "/parameter_events", on_event, qos_profile_parameter_events)
