"""synctl: inspect and tune a running graph without the ros2 CLI, which PyPI does not ship.

    synctl [--timeout S] node list
    synctl topic list [-t]
    synctl topic echo TOPIC [--once | -n N] [--field F]
    synctl topic hz TOPIC [--window N] [--duration S]
    synctl param list [NODE]
    synctl param get NODE NAME
    synctl param set NODE NAME VALUE  |  synctl param set --all-agents NAME VALUE
    synctl param describe NODE NAME
    synctl ring
    synctl watch [--period S] [--duration S] [-n N]
    synctl check
    synctl abandon AGENT [--reason TEXT]

It uses only the standard ROS 2 graph API and parameter services (rcl_interfaces
List/Get/Set/DescribeParameters) and the planner's `/planner/check` and `/planner/abandon`, and
prints what ros2cli prints, so `ros2 node/topic/param` behave the same against the graph where ROS
is installed.

Discovery is polled until the graph is complete, that is the agents /ring announces, /sim and
/planner, with nothing new for SETTLE_S, or until `--timeout` passes. Every wait, for discovery, a
service or its answer, gives up after `--timeout` with one error line naming the node. A listing
(node, topic, param list) prints what it found, then names the nodes /ring announces that did not
appear, or /ring itself, and exits 1. A command on every agent (ring, watch, param set
--all-agents) refuses to act on some of them only.

Values parse as YAML like `ros2 param set` does: 0.5 a double, [1.0, 2.0] a double array, true a
bool. An integer given for a double parameter is sent as a double, so `k_p 2000` works. Bad input
prints one error line and exits 1; usage errors exit 2. synctl's own node is hidden, its name
starting with "_", as ros2cli's is.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time
from collections import OrderedDict

import numpy as np
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import get_parameter_value
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from sync_control.core.fields import Field
from sync_control.core.topology import AGENT_INDEX, Topology
from sync_control.ros.convert import ring_abandoned, ring_records, stamp_ns, topology_from_ring
from sync_control.ros.names import (
    ABANDON_SERVICE,
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    PLANNER_NODE,
    RING_TOPIC,
    SIM_NODE,
    controller_node,
    status_topic,
    sync_error_topic,
)
from sync_control.ros.qos import DATA, LATCHED
from sync_msgs.msg import NodeStatus, RingStatus, SyncError
from sync_msgs.srv import Abandon

from .bag.qos import discovered, weakest_qos
from .bag.reader import message_class as bag_message_class
from .options import add_option
from .scenario import ScenarioLoader

DEFAULT_TIMEOUT_S = 5.0
# The graph counts as discovered once nothing new appeared for this long (and every agent /ring
# announces is there): DDS discovery delivers participants and endpoints in bursts.
SETTLE_S = 0.3
POLL_S = 0.02
HZ_WINDOW = 10000
# watch: how many newer steps may overtake a step before it is evaluated with the agents it has.
DEFER_STEPS = 10
# The options that take a number.
TIMEOUT = Field(
    "how long to wait for discovery, a service and each answer",
    "number",
    "s",
    0,
    open_low=True,
    default=DEFAULT_TIMEOUT_S,
)
DURATION = Field("how long to run, if not until Ctrl-C", "number", "s", 0, open_low=True)
ECHO_TIMES = Field("print this many messages and exit", "integer", "", 1)
WINDOW = Field("the intervals the rate is averaged over", "integer", "", 1, default=HZ_WINDOW)
PERIOD = Field("the time each line covers", "number", "s", 0, open_low=True, default=1.0)
LINES = Field("how many lines to print, if not until Ctrl-C or --duration", "integer", "", 1)
AGENT_NODE = re.compile(r"^/agent_(\d+)/controller$")
STATE_NAMES = {getattr(NodeStatus, s): s for s in ("STARTING", "READY", "RUNNING", "DEGRADED", "DONE", "FAILED")}
TYPE_STRINGS = {
    ParameterType.PARAMETER_BOOL: "boolean",
    ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
    ParameterType.PARAMETER_BOOL_ARRAY: "boolean array",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
    ParameterType.PARAMETER_STRING_ARRAY: "string array",
    ParameterType.PARAMETER_NOT_SET: "not set",
}
# ros2 param get's labels and the ParameterValue field each type lives in.
VALUE_FIELDS = {
    ParameterType.PARAMETER_BOOL: ("Boolean value is:", "bool_value"),
    ParameterType.PARAMETER_INTEGER: ("Integer value is:", "integer_value"),
    ParameterType.PARAMETER_DOUBLE: ("Double value is:", "double_value"),
    ParameterType.PARAMETER_STRING: ("String value is:", "string_value"),
    ParameterType.PARAMETER_BYTE_ARRAY: ("Byte values are:", "byte_array_value"),
    ParameterType.PARAMETER_BOOL_ARRAY: ("Boolean values are:", "bool_array_value"),
    ParameterType.PARAMETER_INTEGER_ARRAY: ("Integer values are:", "integer_array_value"),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ("Double values are:", "double_array_value"),
    ParameterType.PARAMETER_STRING_ARRAY: ("String values are:", "string_array_value"),
}


class SynctlError(Exception):
    """Bad input or an unanswered request: one line for the user, exit code 1."""


def parse_value(text: str, declared_type: int) -> ParameterValue:
    """A command-line value read as YAML, as ros2 param set reads it, fitted to the declared type.

    Integers and YAML 1.2 floats such as 1e-3, which ros2's YAML 1.1 reads as a string, and lists of
    them become doubles for a double or double-array parameter. Any other mismatch is sent as typed,
    and the node refuses it with its reason.
    """
    try:
        raw = yaml.load(text, Loader=ScenarioLoader)
    except yaml.YAMLError:
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text)
    value = get_parameter_value(string_value=text)
    if declared_type == ParameterType.PARAMETER_DOUBLE and isinstance(raw, (int, float)) and not isinstance(raw, bool):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(raw))
    if (
        declared_type == ParameterType.PARAMETER_DOUBLE_ARRAY
        and isinstance(raw, list)
        and raw
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in raw)
    ):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[float(v) for v in raw])
    return value


def _plain(value):
    """A message field as plain Python data in field order, as ros2 topic echo dumps it."""
    if hasattr(value, "get_fields_and_field_types"):
        return OrderedDict((name, _plain(getattr(value, name))) for name in value.get_fields_and_field_types())
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        items = value.tolist() if hasattr(value, "tolist") else value
        return [_plain(v) for v in items] if isinstance(items, list) else items
    return value


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(OrderedDict, lambda dumper, data: dumper.represent_dict(data.items()))


def message_to_yaml(value) -> str:
    """YAML of a message or field, block style, fields in message order, as ros2 topic echo prints it."""
    return yaml.dump(
        _plain(value), Dumper=_Dumper, default_flow_style=False, allow_unicode=True, width=sys.maxsize, sort_keys=False
    )


def message_class(type_name: str):
    """The Python class of a type name as the graph reports it, e.g. sync_msgs/msg/SyncError."""
    try:
        return bag_message_class(type_name)
    except (ImportError, AttributeError, ValueError):
        raise SynctlError(f"message type {type_name}: not importable in this environment") from None


def hz_stats(stamps_ns: list[int]) -> tuple[float, float, float, float, int]:
    """(rate Hz, min, max, std dev of the intervals in s, window) from receive times, as ros2 topic hz."""
    intervals = np.diff(np.asarray(stamps_ns, dtype=np.int64)) * 1e-9
    mean = intervals.mean()
    return (1.0 / mean if mean > 0 else 0.0, intervals.min(), intervals.max(), intervals.std(), intervals.size)


TOPOLOGY_NAMES = {"ring": "closed ring", "chain": "open chain", "leader_follower": "leader and followers"}


def ring_eps(w: dict[int, np.ndarray], topology: Topology, abandoned=frozenset()) -> dict[int, np.ndarray]:
    """eps_i = w_i - w_{i+1} (2.9) of every live i whose w_i and successor's w are both known.

    As the ring computes it (`Topology.eps`): eps_n := 0 on a chain, a follower's successor is the
    leader, and an abandoned agent is a virtual robot, w = 0.
    """
    eps = {}
    for i in range(1, topology.n + 1):
        j = topology.successor(i)
        if i in abandoned or i not in w:
            continue
        own = np.asarray(w[i], dtype=float)
        if j is None:
            eps[i] = Topology.eps(own, None)
        elif j in abandoned:
            eps[i] = Topology.eps(own, np.zeros_like(own))
        elif j in w:
            eps[i] = Topology.eps(own, np.asarray(w[j], dtype=float))
    return eps


class Graph:
    """A hidden probe node on the graph: discovery polling and service calls with timeouts."""

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            f"_synctl_{os.getpid()}", context=self.context, enable_rosout=False, start_parameter_services=False
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.ring: RingStatus | None = None

    def close(self) -> None:
        """Leave the graph: the probe's node and its DDS participant, so the graph drops them at once."""
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def now_ns(self) -> int:
        return self.steady.now().nanoseconds

    def poll(self, done, timeout: float | None = None) -> bool:
        """Spin until done() is true or the timeout, by default --timeout, passes; returns done()."""
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while not done():
            if time.monotonic() >= deadline:
                return False
            self.executor.spin_once(timeout_sec=POLL_S)
        return True

    def nodes(self) -> list[str]:
        """Fully qualified names of the visible nodes; hidden ones, like ours, start with '_'."""
        names = {
            f"{ns.rstrip('/')}/{name}"
            for name, ns in self.node.get_node_names_and_namespaces()
            if not name.startswith("_")
        }
        return sorted(names)

    def topics(self) -> dict[str, list[str]]:
        return {
            name: types
            for name, types in self.node.get_topic_names_and_types()
            if not any(part.startswith("_") for part in name.split("/"))
        }

    def watch_ring(self) -> None:
        """Subscribe to the planner's latched /ring: it tells how many agents the graph has."""

        def on_ring(msg: RingStatus) -> None:
            self.ring = msg

        self.node.create_subscription(RingStatus, RING_TOPIC, on_ring, LATCHED)

    def expected_nodes(self) -> set[str]:
        """The nodes /ring implies, none while it is unknown.

        That is /sim, /planner and every agent it has not abandoned; an abandoned agent's process may
        have exited.
        """
        if self.ring is None:
            return set()
        abandoned = ring_abandoned(self.ring)
        return {controller_node(i) for i in range(1, self.ring.n + 1) if i not in abandoned} | {SIM_NODE, PLANNER_NODE}

    def discover(self) -> str:
        """Poll until the nodes /ring implies are visible and nothing changed for SETTLE_S, or until --timeout.

        Returns why the graph is still incomplete then (`incomplete`), "" if it is not.
        """
        self.watch_ring()
        state = {"snapshot": None, "since": time.monotonic()}

        def settled() -> bool:
            snapshot = (tuple(self.nodes()), tuple(sorted(self.topics())))
            now = time.monotonic()
            if snapshot != state["snapshot"]:
                state["snapshot"], state["since"] = snapshot, now
                return False
            ring_known = RING_TOPIC not in snapshot[1] or self.ring is not None
            return (
                bool(snapshot[0])
                and ring_known
                and self.expected_nodes() <= set(snapshot[0])
                and now - state["since"] >= SETTLE_S
            )

        self.poll(settled)
        return self.incomplete()

    def incomplete(self) -> str:
        """What discovery lacks: /ring, which names the ring's nodes, or nodes it names; "" if neither.

        A stopped, exited or unreachable process never appears to a new participant.
        """
        if RING_TOPIC in self.topics() and self.ring is None:
            return f"{RING_TOPIC} (from {PLANNER_NODE}, naming the ring's nodes) not received within {self.timeout:g} s"
        missing = sorted(self.expected_nodes() - set(self.nodes()))
        if missing:
            return (
                f"{', '.join(missing)} not on the graph within {self.timeout:g} s, though {RING_TOPIC} announces "
                f"{'them' if len(missing) > 1 else 'it'} (a stopped, exited or unreachable process)"
            )
        return ""

    def require_node(self, name: str) -> str:
        name = name if name.startswith("/") else f"/{name}"
        if not self.poll(lambda: name in self.nodes()):
            raise SynctlError(
                f"node {name} not found on the graph within {self.timeout:g} s "
                f"(ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}); nodes: "
                f"{', '.join(self.nodes()) or 'none'}"
            )
        return name

    def require_topic(self, topic: str) -> str:
        topic = topic if topic.startswith("/") else f"/{topic}"
        if not self.poll(lambda: topic in self.topics() and self.node.get_publishers_info_by_topic(topic)):
            raise SynctlError(
                f"topic {topic}: no publisher on the graph within {self.timeout:g} s; topics: "
                f"{', '.join(sorted(self.topics())) or 'none'}"
            )
        types = self.topics()[topic]
        if len(types) != 1:
            raise SynctlError(f"topic {topic} has more than one type: {', '.join(types)}")
        return types[0]

    def agents(self) -> list[str]:
        """Every /agent_<i>/controller on the graph, by i; all that /ring announces when it is published."""
        incomplete = self.discover()
        found = sorted((n for n in self.nodes() if AGENT_NODE.match(n)), key=lambda n: int(AGENT_NODE.match(n)[1]))
        if not found:
            raise SynctlError(
                f"no /agent_<i>/controller node on the graph within {self.timeout:g} s "
                f"(ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')})"
            )
        # A command on every agent must not silently act on some of them.
        if incomplete:
            raise SynctlError(incomplete)
        return found

    def qos_for(self, topic: str, depth: int) -> QoSProfile:
        """A QoS that meets every publisher of the topic, as ros2 topic echo chooses."""
        return weakest_qos(discovered(self.node.get_publishers_info_by_topic(topic)), depth)

    def call_all(self, calls: list[tuple[str, type, str, object]]) -> list:
        """Call several services at once: (node, service type, service suffix, request) -> responses."""
        clients = [
            (node, suffix, self.node.create_client(srv, f"{node}/{suffix}"), req) for node, srv, suffix, req in calls
        ]
        if not self.poll(lambda: all(c.service_is_ready() for _, _, c, _ in clients)):
            silent = [f"{node} ({suffix})" for node, suffix, c, _ in clients if not c.service_is_ready()]
            raise SynctlError(f"service not available within {self.timeout:g} s: {', '.join(silent)}")
        futures = [c.call_async(req) for _, _, c, req in clients]
        if not self.poll(lambda: all(f.done() for f in futures)):
            silent = [f"{node} ({suffix})" for (node, suffix, _, _), f in zip(clients, futures) if not f.done()]
            raise SynctlError(f"no answer within {self.timeout:g} s from {', '.join(silent)}: stopped or busy")
        for _, _, c, _ in clients:
            self.node.destroy_client(c)
        return [f.result() for f in futures]

    def call(self, node: str, srv: type, suffix: str, request):
        return self.call_all([(node, srv, suffix, request)])[0]

    def parameter_names(self, node: str) -> list[str]:
        return sorted(self.call(node, ListParameters, "list_parameters", ListParameters.Request()).result.names)

    def descriptors(self, nodes: list[str], name: str) -> list:
        """Each node's descriptor of `name`; SynctlError naming the node if it has no such parameter."""
        responses = self.call_all(
            [(n, DescribeParameters, "describe_parameters", DescribeParameters.Request(names=[name])) for n in nodes]
        )
        for node, response in zip(nodes, responses):
            if not response.descriptors:
                raise SynctlError(
                    f"{node} has no parameter {name!r}; parameters: {', '.join(self.parameter_names(node))}"
                )
        return [r.descriptors[0] for r in responses]


# --- commands ---------------------------------------------------------------------------------


def cmd_node_list(g: Graph, args) -> int:
    incomplete = g.discover()
    for name in g.nodes():
        print(name)
    if incomplete:
        raise SynctlError(incomplete)
    return 0


def cmd_topic_list(g: Graph, args) -> int:
    incomplete = g.discover()
    for name, types in sorted(g.topics().items()):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    if incomplete:
        raise SynctlError(incomplete)
    return 0


def _resolve_field(msg, path: str):
    value = msg
    for part in path.split("."):
        if not hasattr(value, "get_fields_and_field_types") or part not in value.get_fields_and_field_types():
            fields = (
                ", ".join(value.get_fields_and_field_types())
                if hasattr(value, "get_fields_and_field_types")
                else "none"
            )
            raise SynctlError(f"--field {path}: {part!r} is not a field of {type(value).__name__}; fields: {fields}")
        value = getattr(value, part)
    return value


def cmd_topic_echo(g: Graph, args) -> int:
    topic = args.topic if args.topic.startswith("/") else f"/{args.topic}"
    cls = message_class(g.require_topic(topic))
    if args.field:
        _resolve_field(cls(), args.field)
    wanted = 1 if args.once else args.times
    received = []

    def on_msg(msg) -> None:
        if wanted is None or len(received) < wanted:
            received.append(msg)
            value = _resolve_field(msg, args.field) if args.field else msg
            print(message_to_yaml(value), end="---\n", flush=True)

    g.node.create_subscription(cls, topic, on_msg, g.qos_for(topic, 10))
    if wanted is None:
        g.poll(lambda: False, timeout=math.inf)
    if not g.poll(lambda: len(received) >= wanted):
        raise SynctlError(f"topic {topic}: {len(received)} of {wanted} messages within {g.timeout:g} s")
    return 0


def cmd_topic_hz(g: Graph, args) -> int:
    topic = args.topic if args.topic.startswith("/") else f"/{args.topic}"
    cls = message_class(g.require_topic(topic))
    stamps: list[int] = []

    def on_msg(_raw) -> None:
        stamps.append(g.now_ns())
        if len(stamps) > args.window + 1:
            del stamps[0]

    # raw: the rate needs no deserialization, which keeps up with kHz topics.
    g.node.create_subscription(cls, topic, on_msg, g.qos_for(topic, 1000), raw=True)
    if not g.poll(lambda: len(stamps) >= 2):
        raise SynctlError(f"topic {topic}: fewer than 2 messages within {g.timeout:g} s")
    end = time.monotonic() + (args.duration if args.duration is not None else math.inf)
    while time.monotonic() < end:
        g.poll(lambda: False, timeout=min(1.0, end - time.monotonic()))
        rate, low, high, std, window = hz_stats(stamps)
        print(
            f"average rate: {rate:.3f}\n\tmin: {low:.3f}s max: {high:.3f}s std dev: {std:.5f}s window: {window}",
            flush=True,
        )
    return 0


def cmd_param_list(g: Graph, args) -> int:
    incomplete = ""
    if args.node:
        nodes = [g.require_node(args.node)]
    else:
        incomplete = g.discover()
        services = {name for name, _ in g.node.get_service_names_and_types()}
        nodes = [n for n in g.nodes() if f"{n}/list_parameters" in services]
    responses = g.call_all([(n, ListParameters, "list_parameters", ListParameters.Request()) for n in nodes])
    for node, response in zip(nodes, responses):
        if not args.node:
            print(f"{node}:")
        for name in sorted(response.result.names):
            print(f"  {name}")
    if incomplete:
        raise SynctlError(incomplete)
    return 0


def cmd_param_get(g: Graph, args) -> int:
    node = g.require_node(args.node)
    response = g.call(node, GetParameters, "get_parameters", GetParameters.Request(names=[args.name]))
    if not response.values or response.values[0].type == ParameterType.PARAMETER_NOT_SET:
        raise SynctlError(f"{node} has no parameter {args.name!r}; parameters: {', '.join(g.parameter_names(node))}")
    value = response.values[0]
    label, field = VALUE_FIELDS[value.type]
    print(label, getattr(value, field))
    return 0


def cmd_param_set(g: Graph, args) -> int:
    if args.all_agents:
        if len(args.targets) != 2:
            args.parser.error("param set --all-agents takes NAME VALUE")
        nodes, (name, text) = g.agents(), args.targets
    else:
        if len(args.targets) != 3:
            args.parser.error("param set takes NODE NAME VALUE (or --all-agents NAME VALUE)")
        nodes, name, text = [g.require_node(args.targets[0])], args.targets[1], args.targets[2]
    descriptors = g.descriptors(nodes, name)
    requests = [
        (
            n,
            SetParameters,
            "set_parameters",
            SetParameters.Request(parameters=[Parameter(name=name, value=parse_value(text, d.type))]),
        )
        for n, d in zip(nodes, descriptors)
    ]
    failed = 0
    # One agent after the other: each checks its change against the ring's guarantees with the
    # changes before it already applied (it follows the others' accepted gains).
    for node, request in zip(nodes, requests):
        result = g.call_all([request])[0].results[0]
        prefix = f"{node}: " if args.all_agents else ""
        if result.successful:
            print(prefix + "Set parameter successful" + (f": {result.reason}" if result.reason else ""))
        else:
            failed += 1
            print(
                prefix + "Setting parameter failed" + (f": {result.reason}" if result.reason else ""), file=sys.stderr
            )
    return 1 if failed else 0


def cmd_param_describe(g: Graph, args) -> int:
    node = g.require_node(args.node)
    d = g.descriptors([node], args.name)[0]
    print("Parameter name:", d.name)
    print("  Type:", TYPE_STRINGS.get(d.type, str(d.type)))
    if d.description:
        print("  Description:", d.description)
    print("  Constraints:")
    if d.read_only:
        print("    Read only: true")
    ranges = list(d.floating_point_range) + list(d.integer_range)
    if ranges:
        print("    Min value:", ranges[0].from_value)
        print("    Max value:", ranges[0].to_value)
        if ranges[0].step:
            print("    Step:", ranges[0].step)
    if d.additional_constraints:
        print("    Additional constraints:", d.additional_constraints)
    return 0


def _follow_agents(g: Graph, agents: list[int]) -> dict:
    """Subscribe to /clock and every agent's status and sync_error; the dict fills as messages come."""
    seen = {"clock_ns": None, "status": {}, "newest": {}, "w": {}}

    def on_clock(msg: ClockMsg) -> None:
        seen["clock_ns"] = stamp_ns(msg.clock)

    def on_status(i: int, msg: NodeStatus) -> None:
        seen["status"][i] = msg

    def on_error(msg: SyncError) -> None:
        seen["newest"][msg.agent] = msg
        seen["w"].setdefault(msg.step, {})[msg.agent] = (msg.header.stamp, np.asarray(msg.w, dtype=float))

    g.node.create_subscription(ClockMsg, CLOCK_TOPIC, on_clock, DATA)
    for i in agents:
        g.node.create_subscription(
            NodeStatus, status_topic(controller_node(i)), lambda msg, i=i: on_status(i, msg), LATCHED
        )
        g.node.create_subscription(SyncError, sync_error_topic(i), on_error, DATA)
    return seen


def cmd_check(g: Graph, args) -> int:
    """`synctl check`: the run's conditions and sampled-loop margin with the agents' gains of now.

    The planner's `/planner/check` answers; exit 1 if the run is outside its guarantees.
    """
    response = g.call(g.require_node(PLANNER_NODE), Trigger, "check", Trigger.Request())
    print(response.message)
    return 0 if response.success else 1


def cmd_abandon(g: Graph, args) -> int:
    """`synctl abandon`: ask the planner to abandon an agent (`/planner/abandon`, Remark 8.3).

    Exit 1 if it refuses: an unknown agent, one already abandoned, one of the last live agents.
    """
    response = g.call(
        g.require_node(PLANNER_NODE), Abandon, ABANDON_SERVICE, Abandon.Request(agent=args.agent, reason=args.reason)
    )
    if not response.accepted:
        print(f"abandon refused: {response.message}", file=sys.stderr)
        return 1
    print(response.message)
    return 0


def _sim_deadlines(g: Graph) -> dict:
    """The sim's newest deadline accounting by agent node name, {node: {key: value}}.

    Realtime only: the sim publishes it on /diagnostics once a second, and the dict fills as it
    arrives.
    """
    found: dict[str, dict[str, str]] = {}

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.startswith(f"{SIM_NODE}: commands of "):
                found[status.hardware_id] = {kv.key: kv.value for kv in status.values}

    g.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, DATA)
    return found


def cmd_ring(g: Graph, args) -> int:
    names = g.agents()
    agents = [int(AGENT_NODE.match(n)[1]) for n in names]
    seen = _follow_agents(g, agents)
    realtime = any(i.node_name == "sim" for i in g.node.get_publishers_info_by_topic(DIAGNOSTICS_TOPIC))
    deadlines = _sim_deadlines(g) if realtime else {}
    clocked = bool(g.node.get_publishers_info_by_topic(CLOCK_TOPIC))
    g.poll(
        lambda: (
            len(seen["status"]) == len(agents)
            and len(seen["newest"]) == len(agents)
            and (seen["clock_ns"] is not None or not clocked)
            and (not realtime or set(names) <= set(deadlines))
        )
    )
    # The graph's time is at least the newest stamp any agent published: /clock may reach us later.
    stamps = [stamp_ns(m.header.stamp) for m in seen["newest"].values()]
    clock_ns = max([seen["clock_ns"], *stamps]) if seen["clock_ns"] is not None else None
    ring = g.ring
    header = f"ring: {len(agents)} agents" + (
        f", {TOPOLOGY_NAMES[topology_from_ring(ring).kind]} (/ring)" if ring else ""
    )
    if ring and ring.abandoned:
        header += ", abandoned: " + "; ".join(
            f"{a} from step {k}" + (f" to {back}, readmitted" if back is not None else "") + f" ({why})"
            for a, k, back, why in ring_records(ring)
        )
    print(header + (f"; /clock {clock_ns * 1e-9:.3f} s" if clock_ns is not None else "; no /clock"))
    print(
        f"{'agent':<6} {'node':<22} {'sync_error from':<16} {'state':<9} {'newest sync_error':<26}"
        + (" commands (sim): late, missed of steps; age p50/p99 ms" if realtime else "")
    )
    for i, name in zip(agents, names):
        subs = [t for t, _ in g.node.get_subscriber_names_and_types_by_node("controller", f"/agent_{i}")]
        sources = sorted(int(m[1]) for m in (re.match(r"^/agent_(\d+)/sync_error$", t) for t in subs) if m)
        status = seen["status"].get(i)
        state = STATE_NAMES.get(status.state, str(status.state)) if status else "unknown"
        msg = seen["newest"].get(i)
        if msg is None:
            newest = f"none within {g.timeout:g} s"
        else:
            age = f", age {(clock_ns - stamp_ns(msg.header.stamp)) * 1e-9:.3f} s" if clock_ns is not None else ""
            newest = f"step {msg.step}{age}"
        line = f"{i:<6} {name:<22} {', '.join(map(str, sources)) or '-':<16} {state:<9} {newest:<26}"
        if realtime:
            d = deadlines.get(name)
            line += (
                f" {d['late']}, {d['missed']} of {d['steps']}; {float(d['age_p50_ms']):.1f}/"
                f"{float(d['age_p99_ms']):.1f}"
                if d
                else f" none within {g.timeout:g} s"
            )
        print(line.rstrip())
    return 0


def cmd_watch(g: Graph, args) -> int:
    names = g.agents()
    agents = [int(AGENT_NODE.match(n)[1]) for n in names]
    n = len(agents)
    topology = topology_from_ring(g.ring) if g.ring else Topology.ring(n)
    abandoned = ring_abandoned(g.ring) if g.ring else frozenset()
    seen = _follow_agents(g, agents)
    print(
        f"peak |eps_i| over each {args.period:g} s, eps_i = w_i - w_(i+1) (state units); "
        f"agents {agents[0]}..{agents[-1]}",
        flush=True,
    )
    end = time.monotonic() + (args.duration if args.duration is not None else math.inf)
    lines = 0
    while time.monotonic() < end and (args.lines is None or lines < args.lines):
        g.poll(lambda: False, timeout=min(args.period, end - time.monotonic()))
        # A step some agent has not reported yet waits for the next line, unless newer ones overtook it.
        last = max(seen["w"], default=0)
        by_step = {s: ws for s, ws in seen["w"].items() if len(ws) == n or s < last - DEFER_STEPS}
        seen["w"] = {s: ws for s, ws in seen["w"].items() if s not in by_step}
        peaks = np.zeros(n)
        complete = 0
        newest = None
        for _step, ws in sorted(by_step.items()):
            eps = ring_eps({a: w for a, (_, w) in ws.items()}, topology, abandoned)
            if len(eps) == n - len(abandoned):
                complete += 1
            for i, e in eps.items():
                peaks[i - 1] = max(peaks[i - 1], float(np.max(np.abs(e))))
            newest = next(iter(ws.values()))[0]
        t = f"t {stamp_ns(newest) * 1e-9:9.3f} s" if newest is not None else "t       --- s"
        print(f"{t}  steps {complete:5d}  " + "  ".join(f"eps_{i} {p:.3e}" for i, p in zip(agents, peaks)), flush=True)
        lines += 1
    return 0


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    add_option(common, TIMEOUT, "--timeout", default=argparse.SUPPRESS, metavar="S")
    parser = argparse.ArgumentParser(prog="synctl", description="Inspect and tune a running synchronization graph.")
    add_option(parser, TIMEOUT, "--timeout", metavar="S")
    groups = parser.add_subparsers(dest="group", required=True)

    node = groups.add_parser("node", help="nodes").add_subparsers(dest="verb", required=True)
    node.add_parser("list", parents=[common], help="visible nodes").set_defaults(run=cmd_node_list)

    topic = groups.add_parser("topic", help="topics").add_subparsers(dest="verb", required=True)
    p = topic.add_parser("list", parents=[common], help="topics of the graph")
    p.add_argument("-t", "--show-types", action="store_true", help="also show each topic's type")
    p.set_defaults(run=cmd_topic_list)
    p = topic.add_parser("echo", parents=[common], help="print messages as YAML, --- after each")
    p.add_argument("topic", help="the topic's name, e.g. /agent_1/sync_error")
    count = p.add_mutually_exclusive_group()
    count.add_argument("--once", action="store_true", help="print one message and exit")
    add_option(count, ECHO_TIMES, "-n", "--times", metavar="N")
    p.add_argument("--field", metavar="F", help="print only this (dotted) field, e.g. header.stamp")
    p.set_defaults(run=cmd_topic_echo)
    p = topic.add_parser("hz", parents=[common], help="receive rate, printed every second")
    p.add_argument("topic", help="the topic's name, e.g. /agent_1/state")
    add_option(p, WINDOW, "-w", "--window", metavar="N")
    add_option(p, DURATION, "--duration", metavar="S")
    p.set_defaults(run=cmd_topic_hz)

    param = groups.add_parser("param", help="parameters").add_subparsers(dest="verb", required=True)
    p = param.add_parser("list", parents=[common], help="parameter names of NODE (or of every node)")
    p.add_argument("node", nargs="?", help="the node's full name, e.g. /agent_1/controller (default: every node)")
    p.set_defaults(run=cmd_param_list)
    for verb, run, help_ in (
        ("get", cmd_param_get, "a parameter's value"),
        ("describe", cmd_param_describe, "a parameter's descriptor"),
    ):
        p = param.add_parser(verb, parents=[common], help=help_)
        p.add_argument("node", help="the node's full name, e.g. /agent_1/controller")
        p.add_argument("name", help="the parameter's name, e.g. alpha")
        p.set_defaults(run=run)
    p = param.add_parser("set", parents=[common], help="NODE NAME VALUE, or --all-agents NAME VALUE")
    p.add_argument("--all-agents", action="store_true", help="set NAME on every /agent_<i>/controller")
    p.add_argument("targets", nargs="+", metavar="ARG", help="NODE NAME VALUE (NAME VALUE with --all-agents)")
    p.set_defaults(run=cmd_param_set, parser=p)

    p = groups.add_parser("check", parents=[common], help="the running ring's conditions and sampled-loop margin")
    p.set_defaults(run=cmd_check)
    p = groups.add_parser("abandon", parents=[common], help="AGENT [--reason TEXT]: the planner abandons an agent")
    add_option(p, AGENT_INDEX, "agent")
    p.add_argument("--reason", default="", help="why (logged and recorded in /ring)")
    p.set_defaults(run=cmd_abandon)
    p = groups.add_parser("ring", parents=[common], help="per agent: neighbour subscriptions, state, newest error")
    p.set_defaults(run=cmd_ring)
    p = groups.add_parser("watch", parents=[common], help="per-agent peak |eps| once per period")
    add_option(p, PERIOD, "--period", metavar="S")
    add_option(p, DURATION, "--duration", metavar="S")
    add_option(p, LINES, "-n", "--lines", metavar="N")
    p.set_defaults(run=cmd_watch)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    graph = Graph(args.timeout)
    try:
        return args.run(graph, args)
    except SynctlError as err:
        print(f"synctl: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    finally:
        graph.close()


if __name__ == "__main__":
    # The command's output and exit code, without the interpreter's finalization: rclpy's objects
    # destroyed there rarely hang it, long after the answer was printed and the graph left.
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
