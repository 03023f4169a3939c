"""The planner node `/planner`: desired motion and coupling for every agent, and the ring.

It latches the scenario as run, in YAML, on /scenario, so that a bag, and a bag recorded from its
replay, knows its units and settings. It owns the task geometry, the run spec's plan: for each
agent i and step k it publishes a DesiredState on /agent_<i>/desired, with x^d, x^d', x^d'',
c, c', c'' and the agents abandoned as of k. It stays `lookahead_steps` ahead of the sim's /clock
so agents never wait for it, and sends a block of steps per message, up to DESIRED_BLOCK_S of
sim time. A formation plan's shape goes on /formation (sync_msgs/FormationShape) and
/formation/markers (visualization_msgs/MarkerArray, for RViz and Foxglove), latched.

It is level 1 of the book's Fig 8.2 and supervises the ring (`core.supervision`). With a policy,
scenario section `supervision`, it watches every agent's sync_error and abandons an agent by it;
in lockstep it then publishes step k + lookahead only once it has judged step k, so that an
abandonment takes effect at the same step as in the in-process reference. The service
`/planner/abandon` (sync_msgs/srv/Abandon) abandons on request. Abandonments go on the latched
/ring (RingStatus) and into the file that the parameter `abandoned_file` names, which the
launcher reads before it ends a run for an agent that exited.

It is DEGRADED while ring-uniform gains differ or when the run was started outside its
guarantees. The service `/planner/check` (std_srvs/Trigger) reports the conditions and the
sampled loop with the gains the agents run with now.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plans import build_plan
from sync_control.core.plans.formation import FormationPlan
from sync_control.core.specs import PlannerSpec, from_data, thaw
from sync_control.core.supervision import ErrorSample, Supervisor, error_sample
from sync_control.core.timebase import clock_stride, step_time
from sync_control.ros import convert
from sync_control.ros.guard import follow_gains, live_check
from sync_control.ros.names import (
    ABANDON_SERVICE,
    CLOCK_TOPIC,
    FORMATION_MARKERS_TOPIC,
    FORMATION_TOPIC,
    RING_TOPIC,
    SCENARIO_TOPIC,
    controller_node,
    desired_topic,
    sync_error_topic,
)
from sync_control.ros.params import declare_spec, read_spec, section
from sync_control.ros.qos import DATA, LATCHED, inbound
from sync_control.ros.runtime import GraphNode, run
from sync_msgs.msg import DesiredState, FormationShape, NodeStatus, RingStatus, SyncError
from sync_msgs.srv import Abandon

DESIRED_BLOCK_S = 0.004  # sim time a DesiredState covers at most: 16 periods at 0.25 ms, 1 at 5 ms
MAX_DESIRED_BLOCK = 16
SHAPE_PERIOD_S = 0.1  # a morphing shape is republished every 0.1 s of sim time, as /clock passes it


class PlannerNode(GraphNode):
    def __init__(self, **node_options):
        """`node_options` go to rclpy's Node (the container passes its namespace and arguments)."""
        super().__init__("planner", **node_options)
        self.run_spec = read_spec(self)
        spec = self.spec = from_data(PlannerSpec, section(self.run_spec, "planner"))
        declare_spec(self, "n", spec.n, "number of agents")
        declare_spec(self, "dt_ns", spec.dt_ns, "control period (ns)")
        declare_spec(self, "steps", spec.steps, "number of control steps of the run")
        declare_spec(self, "lookahead_steps", spec.lookahead_steps, "steps published ahead of /clock")
        self.n, self.dt_ns, self.steps, self.lookahead = spec.n, spec.dt_ns, spec.steps, spec.lookahead_steps
        self.stride = clock_stride(self.dt_ns)  # steps between two /clock messages
        self.plan = build_plan(thaw(spec.plan), list(spec.start))
        self.pubs = [self.create_publisher(DesiredState, desired_topic(i), DATA) for i in range(1, self.n + 1)]
        self.desired_msg = DesiredState()  # filled and published for every agent and step
        self.desired_msg.header.frame_id = self.run_id
        self.ring_pub = self.create_publisher(RingStatus, RING_TOPIC, LATCHED)
        topology = spec.build_topology()
        ring = RingStatus(n=self.n, closed=topology.closed, topology=topology.kind)
        ring.header.frame_id = self.run_id
        self.ring_pub.publish(ring)
        self.scenario_pub = self.create_publisher(String, SCENARIO_TOPIC, LATCHED)
        self.scenario_pub.publish(String(data=yaml.safe_dump(self.run_spec["scenario"], sort_keys=False)))
        self.data_in = inbound(self.run_spec["mode"] == "lockstep")
        self.create_subscription(Clock, CLOCK_TOPIC, self.on_clock, self.data_in)
        self.published = 0
        self.shaped = -1  # the newest step whose shape went out
        self.shape_pubs = None
        if isinstance(self.plan, FormationPlan):
            self.shape_pubs = (
                self.create_publisher(FormationShape, FORMATION_TOPIC, LATCHED),
                self.create_publisher(MarkerArray, FORMATION_MARKERS_TOPIC, LATCHED),
            )
            # a multiple of the /clock stride, so that a /clock falls on every shape's step
            self.shape_every = self.stride * max(1, round(SHAPE_PERIOD_S * 1e9 / (self.dt_ns * self.stride)))
        self.watch_gains()
        self.supervise()
        # Desired states go out a block of steps per message (one per agent and block, not per step):
        # up to DESIRED_BLOCK_S of sim time. A lockstep supervisor judges step by step: blocks of one.
        self.block = 1 if self.gated else max(1, min(MAX_DESIRED_BLOCK, int(DESIRED_BLOCK_S * 1e9) // self.dt_ns))
        # How far ahead of a /clock's step it publishes: gated, exactly lookahead steps, as the
        # in-process reference has it (a decision at step k takes effect from k + lookahead); else
        # lookahead steps beyond the next /clock (stride steps on), topped up a whole block at a time.
        self.ahead = self.lookahead if self.gated else self.lookahead + self.stride + self.block - 1
        self.follow_sim()
        self.ready_timer = self.steady_timer(0.02, self.check_ready)

    def supervise(self) -> None:
        """The abandonment policy: the agents' errors, their silence, requests (module docstring)."""
        spec = self.spec
        self.supervisor = Supervisor(spec.supervision, spec.build_topology(), step_time(1, self.dt_ns))
        self.gated = spec.supervised and self.run_spec["mode"] == "lockstep"
        self.judged = -1
        self.errors: dict[int, dict[int, ErrorSample]] = {}
        # Silence is counted in the sim's progress as the planner sees it: stride steps per /clock
        # taken. A /clock that jumps after a stall counts once, so a stalled planner wakes to no
        # silence; a dropped /clock only delays an abandonment.
        self.progress = 0
        self.last_seen: dict[int, int] = {}  # agent -> self.progress at its newest sync_error
        record = str(self.declare_parameter("abandoned_file", "").value)
        self.record = Path(record) if record else None
        self.create_service(Abandon, f"~/{ABANDON_SERVICE}", self.on_abandon)
        if spec.supervised:
            for i in range(1, self.n + 1):
                self.create_subscription(
                    SyncError, sync_error_topic(i), lambda msg, i=i: self.on_error(i, msg), self.data_in
                )
        self.watch_silence = spec.supervised and spec.supervision.silence_s is not None and not self.gated

    def on_error(self, agent: int, msg: SyncError) -> None:
        if not self.ours(msg, sync_error_topic(agent)):
            return
        if msg.agent != agent:
            return self.drop("malformed", f"{sync_error_topic(agent)}: names agent {msg.agent}")
        if agent in self.supervisor.abandoned:
            back = self.watch_silence and self.supervisor.heard(agent, self.progress, self.published)
            if back:
                self.last_seen[agent] = self.progress
                self.announce([], back)
            return
        self.last_seen[agent] = self.progress
        if not self.gated or msg.step <= self.judged:
            return
        c = self.plan.desired(agent, step_time(msg.step, self.dt_ns)).c
        self.errors.setdefault(msg.step, {})[agent] = error_sample(msg, c, self.spec.supervision.error_dof)
        while True:
            k, live = self.judged + 1, self.supervisor.live()
            errors = self.errors.get(k, {})
            if not all(i in errors for i in live):
                return
            del self.errors[k]
            self.announce(self.supervisor.judge(k, {i: errors[i] for i in live}, self.published))
            self.judged = k
            self.publish_until(k + 1 + self.lookahead)

    def judge_silence(self) -> None:
        """The silence rule, at each /clock: every live agent's silence in sim steps seen since its newest message."""
        self.progress += self.stride
        if self.last_seen:
            since = {i: self.progress - self.last_seen.get(i, self.progress) for i in self.supervisor.live()}
            self.announce(self.supervisor.silent(since, self.published))

    def on_abandon(self, request, response):
        """`/planner/abandon`: abandon an agent from the first step not yet published."""
        refusal = self.supervisor.refusal(request.agent)
        if refusal:
            response.accepted, response.message = False, refusal
            self.get_logger().warning(f"abandon request refused: {refusal}")
            return response
        found = self.supervisor.abandon(
            request.agent, self.published, f"requested: {request.reason or 'no reason given'}"
        )
        self.announce([found])
        response.accepted, response.from_step = True, found.from_step
        response.message = f"agent {found.agent} abandoned from step {found.from_step}"
        return response

    def announce(self, abandonments, readmitted=None) -> None:
        """Log, latch on /ring and record new abandonments, or a readmission."""
        if not abandonments and readmitted is None:
            return
        every = self.supervisor.records
        for a in abandonments:
            self.get_logger().warning(
                f"abandoned agent {a.agent} from step {a.from_step} "
                f"(t = {step_time(a.from_step, self.dt_ns):.3f} s): {a.reason}"
            )
        if readmitted is not None:
            self.get_logger().info(
                f"readmitted agent {readmitted.agent} from step {readmitted.until_step} "
                f"(t = {step_time(readmitted.until_step, self.dt_ns):.3f} s): it published again for "
                f"{self.spec.supervision.readmit_after_s:g} s of sim time"
            )
        topology = self.spec.build_topology()
        msg = RingStatus(
            n=self.n,
            closed=topology.closed,
            topology=topology.kind,
            abandoned=[a.agent for a in every],
            abandoned_from_step=[a.from_step for a in every],
            reasons=[a.reason for a in every],
            readmitted_at_step=[a.until_step or 0 for a in every],
        )
        changed = readmitted.until_step if readmitted is not None else every[-1].from_step
        msg.header.stamp = convert.time_msg(changed * self.dt_ns)
        msg.header.frame_id = self.run_id
        self.ring_pub.publish(msg)
        if self.record is not None:
            self.record.write_text(
                yaml.safe_dump(
                    [
                        {"agent": a.agent, "from_step": a.from_step, "reason": a.reason, "readmitted_at": a.until_step}
                        for a in every
                    ]
                )
            )
        now = sorted(self.supervisor.abandoned)
        if now:
            self.set_status(NodeStatus.DEGRADED, "abandoned: " + ", ".join(f"agent {a}" for a in now))
        elif self.mismatch:
            self.set_status(NodeStatus.DEGRADED, self.mismatch)
        else:
            self.settle_status("every agent back on the ring", recheck=False)

    def watch_gains(self) -> None:
        """Follow every agent's accepted gains, for the check service and the ring-uniform gains.

        The gains come from /parameter_events. The proofs of Theorems 4.1 and 5.1 need the
        ring-uniform gains, beta, Lambda and K_eps of Ch.4-5, equal on all agents. A live change on
        some agents only is not refused, so that a change can be rolled out agent by agent; the
        planner logs an error and reports DEGRADED with the differing values until they agree.
        """
        self.mismatch: str | None = None
        self.live_outside: list[str] = []  # the violations the ring's last live check found
        self.check = live_check(self)
        if self.check is None:
            return
        self.create_service(Trigger, "~/check", self.on_check)
        follow_gains(self, self.check, on_change=lambda i, changes: self.on_gains())

    def on_check(self, request, response):
        """`synctl check`: the conditions and the sampled loop with the gains the ring runs with now."""
        report = self.check.report()
        response.success = report.proven
        response.message = "\n".join(report.lines())
        return response

    def on_gains(self) -> None:
        """After an agent's accepted change: check the ring-uniform gains, then the whole ring again.

        A change each agent accepted on its own can still take the ring outside its guarantees.
        """
        names = self.spec.ring_uniform[0].keys()
        if not names:
            return self.settle_status()
        uniform = {
            i: {name: np.atleast_1d(np.asarray(gains[name], dtype=float)) for name in names}
            for i, gains in enumerate(self.check.gains, start=1)
        }
        found = ring_uniform_mismatch(uniform)
        mismatch = None
        if found is not None:
            name = found[0]
            listing = ", ".join(f"agent {j}: {gains[name].tolist()}" for j, gains in sorted(uniform.items()))
            mismatch = f"{name} differs ({listing})"
        if mismatch and mismatch != self.mismatch:
            self.note_outside(f"after a live change: ring-uniform gain {mismatch}")
            self.get_logger().error(
                f"ring-uniform gain {mismatch}: the stability proof needs it equal on every "
                "agent; each agent keeps its own value (synctl param set --all-agents sets all)"
            )
            self.set_status(NodeStatus.DEGRADED, mismatch)
        elif not mismatch:
            if self.mismatch:
                self.get_logger().info("ring-uniform gains agree again on every agent")
            self.settle_status("ring-uniform gains agree" if self.mismatch else "")
        self.mismatch = mismatch

    def settle_status(self, note: str = "", recheck: bool = True) -> None:
        """Settle the status: READY, or DEGRADED for a run outside its guarantees.

        DEGRADED for a run started outside them (allow_unproven), or one that live changes took
        outside them; the latter is checked after each change, not at start, where the launcher
        checked. Without `recheck` the last check's verdict stands: the check takes seconds on a
        big ring.
        """
        if recheck and self.check is not None and self.state not in (NodeStatus.STARTING, None):
            self.live_outside = [v for v in self.check.report().violations() if not self.check.check.allowed(v)]
            if self.live_outside:
                self.note_outside(f"after a live change: {'; '.join(self.live_outside)}")
                self.get_logger().error(
                    f"outside the run's guarantees after a live change: {'; '.join(self.live_outside)}"
                )
        if self.live_outside:
            self.set_status(NodeStatus.DEGRADED, f"outside its guarantees: {'; '.join(self.live_outside)}")
        elif self.spec.unproven:
            detail = f"unproven: {'; '.join(self.spec.unproven)}" + (f" ({note})" if note else "")
            self.set_status(NodeStatus.DEGRADED, detail)
        else:
            self.set_status(NodeStatus.READY, note)

    def publish_until(self, k_end: int) -> None:
        """Publish every agent's desired states for steps published..k_end-1, at most up to the run's end.

        They go in blocks of at most `block` steps over which the abandoned agents are the same.
        """
        k_end = min(k_end, self.steps)
        while self.published < k_end:
            first = self.published
            abandoned = self.supervisor.abandoned_at(first)
            last = first + 1
            while last < min(k_end, first + self.block) and self.supervisor.abandoned_at(last) == abandoned:
                last += 1
            times = [step_time(k, self.dt_ns) for k in range(first, last)]
            for i, pub in enumerate(self.pubs, start=1):
                pub.publish(
                    convert.desired_to_msg(
                        i, first * self.dt_ns, [self.plan.desired(i, t) for t in times], abandoned, self.desired_msg
                    )
                )
            self.published = last

    def publish_shape(self, k: int) -> None:
        """The formation's shape at step k's sim time (and its markers), every SHAPE_PERIOD_S."""
        if self.shape_pubs is None or k % self.shape_every:
            return
        t, t_ns = step_time(k, self.dt_ns), k * self.dt_ns
        targets = [self.plan.desired(i, t).x for i in range(1, self.n + 1)]
        self.shape_pubs[0].publish(convert.shape_to_msg(t_ns, self.plan.shape(t)))
        self.shape_pubs[1].publish(
            convert.shape_markers(t_ns, self.plan.outline(t), targets, self.supervisor.abandoned_at(k))
        )
        self.shaped = k

    def finish(self, code: int, state: int, detail: str = "", caused_by_other: bool = False) -> None:
        """As `GraphNode.finish`; a run that ended done first gets its last shapes.

        Those of the steps whose /clock the sim's DONE overtook (they come on different topics),
        so that the bag has every one.
        """
        if state == NodeStatus.DONE and self.exit_code is None:
            for k in range(self.shaped + 1, self.steps):
                self.publish_shape(k)
        super().finish(code, state, detail, caused_by_other)

    def check_ready(self) -> None:
        pubs = [(p, self.readers(controller_node(i))) for i, p in enumerate(self.pubs, start=1)]
        # the shape's history is recorded from its first sample (a latched topic keeps only the last)
        pubs += [(p, self.readers()) for p in self.shape_pubs or ()]
        if self.matched(pubs, []):
            self.ready_timer.cancel()
            self.publish_until(self.ahead)
            self.settle_status()

    def on_clock(self, msg: Clock) -> None:
        if self.state == NodeStatus.STARTING:
            return
        k = convert.stamp_ns(msg.clock) // self.dt_ns
        self.publish_shape(k)
        if self.watch_silence:
            self.judge_silence()
        if not self.gated and self.published < k + self.stride + self.lookahead:
            self.publish_until(k + self.ahead)


def main(argv=None) -> int:
    raise SystemExit(run(PlannerNode, argv))


if __name__ == "__main__":
    main()
