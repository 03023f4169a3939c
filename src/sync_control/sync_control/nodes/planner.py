"""The planner node `/planner`: desired motion and coupling for every agent, and the ring.

It owns the task geometry (the run spec's plan): for each agent i and step k it publishes a
DesiredState (x^d, x^d', x^d'', c, c', c'') on /agent_<i>/desired, staying `lookahead_steps`
ahead of the sim's /clock so agents never wait for it. It latches /ring. It supervises the ring:
DEGRADED while ring-uniform gains differ or when the run was started outside its guarantees,
and the service `/planner/check` (std_srvs/Trigger) reports the conditions and the sampled loop
with the gains the agents run with now.
"""
from __future__ import annotations

import numpy as np
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from sync_msgs.msg import DesiredState, NodeStatus, RingStatus

from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plan import build_plan
from sync_control.core.specs import PlannerSpec, from_data, thaw
from sync_control.core.timebase import step_time
from sync_control.ros import convert
from sync_control.ros.guard import follow_ring_gains, ring_check
from sync_control.ros.names import CLOCK_TOPIC, RING_TOPIC, controller_node, desired_topic
from sync_control.ros.params import declare_spec, read_spec, section
from sync_control.ros.qos import DATA, LATCHED
from sync_control.ros.runtime import GraphNode, run


class PlannerNode(GraphNode):
    def __init__(self):
        super().__init__("planner")
        self.run_spec = read_spec(self)
        spec = self.spec = from_data(PlannerSpec, section(self.run_spec, "planner"))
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
        self.watch_gains()
        self.follow_sim()
        self.published = 0
        self.ready_timer = self.steady_timer(0.02, self.check_ready)

    def watch_gains(self) -> None:
        """Follow every agent's accepted gains (/parameter_events) for the check service and for the
        ring-uniform gains (beta, Lambda, K_eps of Ch.4-5).

        The proofs (Theorems 4.1, 5.1) need those equal on all agents. A live change on some agents
        only is not refused (each agent keeps the value it accepted, so a change can be rolled out
        agent by agent): the planner logs an error and reports DEGRADED with the differing values
        until they agree again.
        """
        self.mismatch: str | None = None
        self.check = ring_check(self)
        if self.check is None:
            return
        self.create_service(Trigger, "~/check", self.on_check)
        follow_ring_gains(self, self.check, on_change=lambda i, changes: self.on_gains())

    def on_check(self, request, response):
        """`synctl check`: the conditions and the sampled loop with the gains the ring runs with now."""
        report = self.check.report()
        response.success = report.proven
        response.message = "\n".join(report.lines())
        return response

    def on_gains(self) -> None:
        """After an agent's accepted change: the ring-uniform gains, then the whole check again (a
        change each agent accepted on its own can still take the ring outside its guarantees)."""
        names = self.spec.ring_uniform[0].keys()
        if not names:
            return self.settle_status()
        uniform = {i: {name: np.atleast_1d(np.asarray(gains[name], dtype=float)) for name in names}
                   for i, gains in enumerate(self.check.gains, start=1)}
        found = ring_uniform_mismatch(uniform)
        mismatch = None
        if found is not None:
            name = found[0]
            listing = ", ".join(f"agent {j}: {gains[name].tolist()}" for j, gains in sorted(uniform.items()))
            mismatch = f"{name} differs ({listing})"
        if mismatch and mismatch != self.mismatch:
            self.get_logger().error(f"ring-uniform gain {mismatch}: the stability proof needs it equal on every "
                                    "agent; each agent keeps its own value (synctl param set --all-agents sets all)")
            self.set_status(NodeStatus.DEGRADED, mismatch)
        elif not mismatch:
            if self.mismatch:
                self.get_logger().info("ring-uniform gains agree again on every agent")
            self.settle_status("ring-uniform gains agree" if self.mismatch else "")
        self.mismatch = mismatch

    def settle_status(self, note: str = "") -> None:
        """READY; DEGRADED for a run started outside its guarantees (allow_unproven), or one that live
        changes took outside them (checked after each change; not at start, the launcher did)."""
        live = []
        if self.check is not None and self.state not in (NodeStatus.STARTING, None):
            live = [v for v in self.check.report().violations() if not self.check.check.allowed(v)]
        if live:
            self.get_logger().error(f"outside the run's guarantees after a live change: {'; '.join(live)}")
            self.set_status(NodeStatus.DEGRADED, f"outside its guarantees: {'; '.join(live)}")
        elif self.spec.unproven:
            detail = f"unproven: {'; '.join(self.spec.unproven)}" + (f" ({note})" if note else "")
            self.set_status(NodeStatus.DEGRADED, detail)
        else:
            self.set_status(NodeStatus.READY, note)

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
            self.settle_status()

    def on_clock(self, msg: Clock) -> None:
        if self.state != NodeStatus.STARTING:
            self.publish_until(convert.stamp_ns(msg.clock) // self.dt_ns + self.lookahead)


def main(argv=None) -> int:
    raise SystemExit(run(PlannerNode, argv))


if __name__ == "__main__":
    main()
