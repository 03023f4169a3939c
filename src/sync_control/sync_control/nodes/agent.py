"""The agent node `/agent_<i>/controller`: one decentralized synchronization law on the ring.

A thin adapter around `core.stepper.AgentStepper`. It offers what arrives: its own state, its
desired motion with the agents abandoned as of that step, and its neighbours' SyncErrors from
/agent_<i-1>/sync_error and /agent_<i+1>/sync_error. It publishes its SyncError when the
stepper's phase 1 is done and its command when phase 2 is.

Everything it runs with comes from its resolved spec (`spec_file`). Its gains are ROS 2
parameters; a change is checked against the ring's guarantees first (`core.guarantees.LiveCheck`,
which follows the other agents' gains on /parameter_events). Its loop is watched (`core.monitor`):
a divergence fails the run with its reason, and delays beyond the checked ones make the agent
DEGRADED. In realtime it accounts how old its neighbours' data was at each step
(`core.deadlines`), on /diagnostics once a second. It takes only messages of its own run and
signs each command with the run's key (`ros.identity`, parameter `secret_file`), so the sim can
tell it from anyone else's.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState

from sync_control.core.deadlines import AgeStats
from sync_control.core.monitor import LoopMonitor
from sync_control.core.specs import AgentSpec, build_stepper, from_data
from sync_control.core.tasks import SingularConfiguration
from sync_control.core.topology import AGENT_INDEX
from sync_control.ros import convert
from sync_control.ros.diagnostics import deadline_array
from sync_control.ros.guard import follow_gains, live_check
from sync_control.ros.identity import command_frame, read_secret
from sync_control.ros.names import (
    DIAGNOSTICS_TOPIC,
    SIM_NODE,
    command_topic,
    controller_node,
    desired_topic,
    state_topic,
    sync_error_topic,
)
from sync_control.ros.params import declare_config, declare_gains, declare_spec, read_spec, section
from sync_control.ros.qos import DATA, inbound
from sync_control.ros.runtime import GraphNode, run
from sync_msgs.msg import DesiredState, NodeStatus, SyncError


class ControllerNode(GraphNode):
    stepper = None  # built in __init__; a status before it is stamped 0

    def __init__(self, **node_options):
        """`node_options` go to rclpy's Node (the container passes its namespace and arguments)."""
        super().__init__("controller", **node_options)
        self.run_spec = read_spec(self)
        index = declare_config(self, "index", 1, AGENT_INDEX.meaning, AGENT_INDEX.low, AGENT_INDEX.high)
        agents = section(self.run_spec, "agents")
        if index > len(agents):
            raise ValueError(f"parameter index = {index}: the run spec has agents 1..{len(agents)}")
        spec = self.spec = from_data(AgentSpec, agents[index - 1])
        declare_spec(self, "n", spec.n, "number of agents on the ring")
        declare_spec(self, "topology", spec.topology, "ring, chain (eps_n := 0) or leader_follower")
        declare_spec(self, "law", spec.law, "control law")
        declare_spec(self, "dt_ns", spec.dt_ns, "control period (ns)")
        declare_spec(self, "mode", spec.mode, "lockstep or realtime")
        declare_spec(
            self, "robot_description", spec.robot_description or "", "URDF XML of this agent's arm (empty for an axis)"
        )
        self.index, self.dt_ns, self.lockstep = index, spec.dt_ns, spec.mode == "lockstep"
        self.data_in = inbound(self.lockstep)
        self.key = read_secret(declare_config(self, "secret_file", "", "the run's command key (owner-only file)"))
        self.stepper = build_stepper(spec)
        self.monitor = LoopMonitor(spec.monitor)
        self.check = live_check(self)
        declare_gains(
            self,
            self.stepper.law.gains,
            validate=None if self.check is None else lambda changes: self.check.refusal(index, changes),
            accepted=None if self.check is None else lambda changes: self.check.accept(index, changes),
        )
        if self.check is not None:
            follow_gains(self, self.check, exclude=index)
        topology = spec.build_topology()

        self.sync_pub = self.create_publisher(SyncError, sync_error_topic(index), DATA)
        self.command_pub = self.create_publisher(JointState, command_topic(index), DATA)
        self.signal_msg, self.command_msg = SyncError(), JointState()  # filled and published every step
        self.signal_msg.header.frame_id = self.run_id
        self.subs = [
            self.create_subscription(JointState, state_topic(index), self.on_state, self.data_in),
            self.create_subscription(DesiredState, desired_topic(index), self.on_desired, self.data_in),
        ]
        self.sync_readers = self.readers(*(controller_node(j) for j in topology.readers(index)))
        self.subs += [
            self.create_subscription(
                SyncError, sync_error_topic(j), lambda msg, j=j: self.on_neighbour(j, msg), self.data_in
            )
            for j in topology.neighbours(index)
        ]
        self.follow_sim()

        self.last_progress = time.monotonic()  # the steady clock, cheaper per step than a ROS Clock
        self.ready_timer = self.steady_timer(0.02, self.check_ready)
        self.steady_timer(0.5, self.watchdog)
        if not self.lockstep:
            # realtime: how old the neighbours' data was at each step, on /diagnostics once a second
            sources = [controller_node(j) for j in (self.stepper.predecessor, self.stepper.successor) if j is not None]
            self.deadlines = AgeStats(sources, max(10, round(1e9 / self.dt_ns)), spec.monitor.delay_limit, nominal=1)
            self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DATA)
            self.steady_timer(1.0, self.publish_deadlines)

    def now_ns(self) -> int:
        """The sim time of the step the agent is at, from its data's stamps.

        The agent follows no /clock, which saves every agent one message per step.
        """
        return 0 if self.stepper is None else self.stepper.k * self.dt_ns

    def check_ready(self) -> None:
        if self.matched([(self.sync_pub, self.sync_readers), (self.command_pub, self.readers(SIM_NODE))], self.subs):
            self.ready_timer.cancel()
            self.last_progress = time.monotonic()  # no step is due before the run is ready
            self.set_status(NodeStatus.READY)

    def watchdog(self) -> None:
        idle = time.monotonic() - self.last_progress
        if self.state in (NodeStatus.RUNNING, NodeStatus.DEGRADED) and idle > 2 * self.spec.lockstep_timeout:
            self.finish(1, NodeStatus.FAILED, f"no progress for {idle:.1f} s at step {self.stepper.k}")

    def on_state(self, msg: JointState) -> None:
        if not self.ours(msg, "state"):
            return
        try:
            state = convert.state_from_msg(msg, self.spec.n_dof)
        except ValueError as err:
            return self.drop("malformed", f"state: {err}")
        self.stepper.offer_state(convert.stamp_ns(msg.header.stamp) // self.dt_ns, state)
        self.advance()

    def on_desired(self, msg: DesiredState) -> None:
        if not self.ours(msg, "desired"):
            return
        try:
            samples = convert.desired_from_msg(msg, self.spec.n_dof)
        except ValueError as err:
            return self.drop("malformed", f"desired: {err}")
        first, abandoned = convert.stamp_ns(msg.header.stamp) // self.dt_ns, frozenset(msg.abandoned)
        for j, desired in enumerate(samples):
            self.stepper.offer_desired(first + j, desired, abandoned)
        self.advance()

    def on_neighbour(self, j: int, msg: SyncError) -> None:
        """Agent j's signal, from its own topic (a message naming another agent is malformed)."""
        if not self.ours(msg, sync_error_topic(j)):
            return
        try:
            if msg.agent != j:
                raise ValueError(f"names agent {msg.agent}")
            signal = convert.signal_from_msg(msg, self.spec.n_dof)
        except ValueError as err:
            return self.drop("malformed", f"sync_error of agent {j}: {err}")
        self.stepper.offer_signal(j, msg.step, signal)
        self.advance()

    def advance(self) -> None:
        """Run every step whose inputs are all here (several may be, after a burst)."""
        stepper = self.stepper
        while self.exit_code is None:
            k = stepper.k
            try:
                signal = stepper.publish()
                k = stepper.k  # a realtime stepper may have moved on to a newer state
                if signal is not None:
                    self.sync_pub.publish(
                        convert.signal_to_msg(
                            self.index, k, k * self.dt_ns, signal, stepper.eps, self.status_code(), self.signal_msg
                        )
                    )
                    if self.state == NodeStatus.READY:
                        self.set_status(NodeStatus.RUNNING)
                result = stepper.complete()
            except SingularConfiguration as err:  # the arm was driven where its task map has no inverse
                return self.finish(1, NodeStatus.FAILED, f"stopped at step {k}: {err}")
            if result is None:
                return
            if not self.lockstep:
                self.deadlines.observe([a for _, a in result.ages])
            # an abandoned agent's drives are off and it coasts away: its error is no divergence of the loop
            watched = self.index not in stepper.abandoned
            age = max((a for _, a in result.ages), default=0)
            reason = self.monitor.observe(k, result.tau, result.e, age) if watched else None
            if reason:
                return self.finish(1, NodeStatus.FAILED, reason)
            command = convert.effort_to_msg(k * self.dt_ns, self.spec.effort_names, result.tau, self.command_msg)
            command.header.frame_id = command_frame(self.run_id, self.key, self.index, k * self.dt_ns, result.tau)
            self.command_pub.publish(command)
            if result.stale:
                self.report_status(NodeStatus.DEGRADED, f"neighbour(s) {', '.join(map(str, result.stale))} stale")
            elif result.desired_age:
                self.report_status(
                    NodeStatus.DEGRADED, f"desired motion late: step {k} ran on that of step {k - result.desired_age}"
                )
            elif self.monitor.late_detail:
                self.report_status(NodeStatus.DEGRADED, self.monitor.late_detail)
            else:
                self.report_status(NodeStatus.RUNNING)
            self.last_progress = time.monotonic()
            if not self.lockstep:
                return

    def final_report(self) -> dict:
        """Realtime: the run's accounting of its neighbours' data (`AgeStats.run_summary`)."""
        return {"deadlines": self.deadlines.run_summary()} if not self.lockstep and self.deadlines.steps else {}

    def publish_deadlines(self) -> None:
        if self.deadlines.steps:
            self.diagnostics_pub.publish(
                deadline_array(
                    self.get_fully_qualified_name(),
                    "signals",
                    self.deadlines,
                    self.dt_ns * 1e-9,
                    self.stepper.k * self.dt_ns,
                    self.run_id,
                )
            )

    def status_code(self) -> int:
        """ABANDONED, or NEIGHBOUR_STALE if the last step used a stale neighbour's data, else OK."""
        if self.index in self.stepper.abandoned:
            return SyncError.STATUS_ABANDONED
        return SyncError.STATUS_NEIGHBOUR_STALE if self.stepper.degraded else SyncError.STATUS_OK


def main(argv=None) -> int:
    raise SystemExit(run(ControllerNode, argv))


if __name__ == "__main__":
    main()
