"""The planner node `/planner`: desired motion and coupling for every agent, and the ring.

It owns the task geometry (the run spec's plan): for each agent i and step k it publishes a
DesiredState (x^d, x^d', x^d'', c, c', c'') on /agent_<i>/desired, staying `lookahead_steps`
ahead of the sim's /clock so agents never wait for it. It latches /ring.
"""
from __future__ import annotations

import numpy as np
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_parameter_events
from rosgraph_msgs.msg import Clock
from sync_msgs.msg import DesiredState, NodeStatus, RingStatus

from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plan import build_plan
from sync_control.core.specs import PlannerSpec, from_data, thaw
from sync_control.core.timebase import step_time
from sync_control.ros import convert
from sync_control.ros.names import CLOCK_TOPIC, RING_TOPIC, controller_node, desired_topic
from sync_control.ros.params import declare_spec, spec_section
from sync_control.ros.qos import DATA, LATCHED
from sync_control.ros.runtime import GraphNode, run


class PlannerNode(GraphNode):
    def __init__(self):
        super().__init__("planner")
        spec = self.spec = from_data(PlannerSpec, spec_section(self, "planner"))
        declare_spec(self, "n", spec.n, "number of agents")
        declare_spec(self, "dt_ns", spec.dt_ns, "control period (ns)")
        declare_spec(self, "steps", spec.steps, "number of control steps of the run")
        declare_spec(self, "lookahead_steps", spec.lookahead_steps, "steps published ahead of /clock")
        self.n, self.dt_ns, self.steps, self.lookahead = spec.n, spec.dt_ns, spec.steps, spec.lookahead_steps
        self.plan = build_plan(thaw(spec.plan), list(spec.start))
        self.pubs = [self.create_publisher(DesiredState, desired_topic(i), DATA) for i in range(1, self.n + 1)]
        ring = self.create_publisher(RingStatus, RING_TOPIC, LATCHED)
        ring.publish(RingStatus(n=self.n, closed=spec.ring().closed))
        self.create_subscription(Clock, CLOCK_TOPIC, self.on_clock, DATA)
        self.watch_ring_uniform_gains()
        self.follow_sim()
        self.published = 0
        self.ready_timer = self.steady_timer(0.02, self.check_ready)

    def watch_ring_uniform_gains(self) -> None:
        """Follow every agent's ring-uniform gains (beta, Lambda, K_eps of Ch.4-5) on /parameter_events.

        The proofs (Theorems 4.1, 5.1) need them equal on all agents. A live change on some agents
        only is not refused (each agent keeps the value it accepted, so a change can be rolled out
        agent by agent): the planner logs an error and reports DEGRADED with the differing values
        until they agree again.
        """
        if not self.spec.ring_uniform[0]:
            return
        self.uniform = {i: {name: np.atleast_1d(np.asarray(value, dtype=float)) for name, value in gains.items()}
                        for i, gains in enumerate(self.spec.ring_uniform, start=1)}
        self.controllers = {controller_node(i): i for i in self.uniform}
        self.mismatch: str | None = None
        self.create_subscription(ParameterEvent, "/parameter_events", self.on_parameter_event, qos_profile_parameter_events)

    def on_parameter_event(self, msg: ParameterEvent) -> None:
        i = self.controllers.get(msg.node)
        if i is None:
            return
        changed = {p.name: p.value for p in msg.changed_parameters if p.name in self.uniform[i]}
        if not changed:
            return
        for name, value in changed.items():
            self.uniform[i][name] = np.atleast_1d(np.asarray(parameter_value_to_python(value), dtype=float))
        found = ring_uniform_mismatch(self.uniform)
        mismatch = None
        if found is not None:
            name = found[0]
            listing = ", ".join(f"agent {j}: {gains[name].tolist()}" for j, gains in sorted(self.uniform.items()))
            mismatch = f"{name} differs ({listing})"
        if mismatch and mismatch != self.mismatch:
            self.get_logger().error(f"ring-uniform gain {mismatch}: the stability proof needs it equal on every "
                                    "agent; each agent keeps its own value (synctl param set --all-agents sets all)")
            self.set_status(NodeStatus.DEGRADED, mismatch)
        elif not mismatch and self.mismatch:
            self.get_logger().info("ring-uniform gains agree again on every agent")
            self.set_status(NodeStatus.READY, "ring-uniform gains agree")
        self.mismatch = mismatch

    def publish_until(self, k_end: int) -> None:
        """Publish every agent's desired state for steps published..k_end-1."""
        for k in range(self.published, min(k_end, self.steps)):
            t = step_time(k, self.dt_ns)
            for i, pub in enumerate(self.pubs, start=1):
                pub.publish(convert.desired_to_msg(i, k * self.dt_ns, self.plan.desired(i, t)))
            self.published = k + 1

    def check_ready(self) -> None:
        if self.matched([(p, self.readers(controller_node(i))) for i, p in enumerate(self.pubs, start=1)], []):
            self.ready_timer.cancel()
            self.publish_until(self.lookahead)
            self.set_status(NodeStatus.READY)

    def on_clock(self, msg: Clock) -> None:
        if self.state != NodeStatus.STARTING:
            self.publish_until(convert.stamp_ns(msg.clock) // self.dt_ns + self.lookahead)


def main(argv=None) -> int:
    raise SystemExit(run(PlannerNode, argv))


if __name__ == "__main__":
    main()
