"""The ring's guarantees in a running node: the start check's data, and every agent's live gains.

The launcher's start check (`sync_tools.check`) leaves its data in the run spec (section `check`).
An agent checks a change of its own gains against it before accepting it; the planner answers
`/planner/check` with the whole report. Both follow the other agents' accepted changes on
/parameter_events, so a check always sees the gains the ring runs with.
"""

from __future__ import annotations

import functools

from rcl_interfaces.msg import ParameterEvent
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_parameter_events

from sync_control.core.guarantees import CheckSpec, LiveCheck
from sync_control.core.specs import AgentSpec, from_data

from .names import controller_node
from .params import read_spec_file


def live_check(node) -> LiveCheck | None:
    """A LiveCheck of the node's run spec, or None if the spec carries no check.

    Each node gets its own LiveCheck, since it follows the live gains; the frozen specs it is
    built from are converted once per process from `spec_file` and shared by its nodes.
    """
    if node.run_spec.get("check") is None:
        return None
    agents, check = _check_specs(node.get_parameter("spec_file").value)
    return LiveCheck(agents, check, agents[0].build_topology())


@functools.lru_cache(maxsize=4)
def _check_specs(spec_file: str) -> tuple[tuple[AgentSpec, ...], CheckSpec]:
    data = read_spec_file(spec_file)
    return tuple(from_data(AgentSpec, a) for a in data["agents"]), from_data(CheckSpec, data["check"])


def follow_gains(node: Node, check: LiveCheck, exclude: int | None = None, on_change=None) -> None:
    """Keep `check` up to date with every agent's accepted gain changes, but those of `exclude`.

    `on_change(index, changes)` is called after each.
    """
    controllers = {controller_node(i): i for i in range(1, len(check.agents) + 1) if i != exclude}

    def on_event(msg: ParameterEvent) -> None:
        i = controllers.get(msg.node)
        if i is None:
            return
        changes = {
            p.name: parameter_value_to_python(p.value) for p in msg.changed_parameters if p.name in check.gains[i - 1]
        }
        if changes:
            check.accept(i, changes)
            if on_change is not None:
                on_change(i, changes)

    node.create_subscription(ParameterEvent, "/parameter_events", on_event, qos_profile_parameter_events)
