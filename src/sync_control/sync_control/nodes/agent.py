"""The agent node `/agent_<i>/controller`: one decentralized synchronization law on the ring.

It reads its own state and desired motion, publishes its SyncError for the two ring neighbours,
and commands its plant. Neighbours' data come only from /agent_<i-1>/sync_error and
/agent_<i+1>/sync_error. In lockstep mode step k waits for both neighbours' step-k errors, so the
run equals the in-process reference; in realtime mode it uses the newest neighbour data, measures
their age, and past `stale_after_steps` applies the fault policy (hold the last data, or a virtual
neighbour with w = 0, book Ch.8 Remark 8.3).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import yaml
from sensor_msgs.msg import JointState
from sync_msgs.msg import DesiredState, NodeStatus, RingStatus, SyncError

from sync_control.core.laws import LAWS, build_law
from sync_control.core.manipulator_laws import build_model
from sync_control.core.ring import RingTopology
from sync_control.core.signals import SyncSignal
from sync_control.core.timebase import step_time
from sync_control.ros import convert
from sync_control.ros.names import (RING_TOPIC, SIM_NODE, command_topic, controller_node, desired_topic,
                                    state_topic, sync_error_topic)
from sync_control.ros.params import declare_config, declare_gains
from sync_control.ros.qos import DATA, LATCHED
from sync_control.ros.runtime import GraphNode, run


class ControllerNode(GraphNode):
    def __init__(self):
        super().__init__("controller")
        self.index = declare_config(self, "index", 1, "ring index i of this agent (1..n)", 1, 1000)
        n = declare_config(self, "n", 2, "number of agents on the ring", 2, 1000)
        closed = declare_config(self, "closed", True, "closed ring (true) or open chain, eps_n := 0 (false)")
        self.n_dof = declare_config(self, "n_dof", 1, "degrees of freedom of this agent", 1, 64)
        law_name = declare_config(self, "law", "pd", f"control law: {', '.join(sorted(LAWS))}")
        self.dt_ns = declare_config(self, "dt_ns", 250_000, "control period (ns)", 10_000, 100_000_000)
        self.lockstep = declare_config(self, "mode", "lockstep", "lockstep or realtime") == "lockstep"
        self.stale_after = declare_config(self, "stale_after_steps", 10,
                                          "realtime: a neighbour error older than this many steps is stale", 1, 1_000_000)
        self.virtual_policy = declare_config(self, "fault_policy", "hold",
                                             "realtime stale neighbour: hold its last data or virtual (w = 0)") == "virtual"
        self.timeout_s = declare_config(self, "lockstep_timeout", 10.0, "seconds without progress before failing",
                                        0.1, 600.0)
        robot_description = declare_config(self, "robot_description", "",
                                           "URDF XML of this agent's arm (manipulator laws; empty for an axis)")
        model_config = declare_config(self, "model", "", "the scenario's law.model for this agent, as YAML "
                                      "(manipulator laws: regressor, task, theta, ...; empty for Ch.3 laws)")
        if self.index > n:
            raise ValueError(f"parameter index = {self.index} outside 1..n = {n}")
        topology = RingTopology(n, closed)
        model = None
        if model_config:
            try:
                config = yaml.safe_load(model_config)
            except yaml.YAMLError as err:
                raise ValueError(f"parameter model: not valid YAML ({err})") from None
            model = build_model(config, robot_description or None, self.n_dof)
        self.law = build_law(law_name, self.index, topology, self.n_dof, {}, dt=step_time(1, self.dt_ns), model=model)
        declare_gains(self, self.law.gains)
        self.predecessor = topology.predecessor(self.index)
        self.successor = topology.successor(self.index)
        # The sim names an arm's joints after its URDF, an axis agent_<i>_joint_<j>; commands match.
        self.joint_names = (list(pin.buildModelFromXML(robot_description).names)[1:] if robot_description
                            else [f"agent_{self.index}_joint_{j + 1}" for j in range(self.n_dof)])

        self.sync_pub = self.create_publisher(SyncError, sync_error_topic(self.index), DATA)
        self.command_pub = self.create_publisher(JointState, command_topic(self.index), DATA)
        self.subs = [self.create_subscription(JointState, state_topic(self.index), self.on_state, DATA),
                     self.create_subscription(DesiredState, desired_topic(self.index), self.on_desired, DATA)]
        self.sync_readers = self.readers(*(controller_node(j) for j in topology.neighbours(self.index)))
        self.subs += [self.create_subscription(SyncError, sync_error_topic(j), self.on_neighbour, DATA)
                      for j in topology.neighbours(self.index)]
        self.create_subscription(RingStatus, RING_TOPIC, self.on_ring, LATCHED)
        self.follow_sim()

        self.states: dict[int, object] = {}
        self.desired: dict[int, object] = {}
        self.neighbours: dict[tuple[int, int], SyncSignal] = {}
        self.newest: dict[int, tuple[int, SyncSignal]] = {}
        self.abandoned: set[int] = set()
        self.k = 0
        self.own_signal: SyncSignal | None = None
        self.eps_prev = np.zeros(self.n_dof)
        self.dropped = 0
        self.last_progress = self.steady.now()
        self.ready_timer = self.steady_timer(0.02, self.check_ready)
        self.steady_timer(0.5, self.watchdog)

    def check_ready(self) -> None:
        if self.matched([(self.sync_pub, self.sync_readers), (self.command_pub, self.readers(SIM_NODE))], self.subs):
            self.ready_timer.cancel()
            self.set_status(NodeStatus.READY)

    def watchdog(self) -> None:
        idle = (self.steady.now() - self.last_progress).nanoseconds * 1e-9
        if self.state == NodeStatus.RUNNING and idle > 2 * self.timeout_s:
            self.finish(1, NodeStatus.FAILED, f"no progress for {idle:.1f} s at step {self.k}")

    def drop(self, what: str, err: ValueError) -> None:
        self.dropped += 1
        self.get_logger().warning(f"dropped {what} ({self.dropped} so far): {err}", throttle_duration_sec=1.0)

    def on_state(self, msg: JointState) -> None:
        try:
            state = convert.state_from_msg(msg, self.n_dof)
        except ValueError as err:
            return self.drop("state", err)
        k = convert.stamp_ns(msg.header.stamp) // self.dt_ns
        if self.lockstep:
            self.states[k] = state
        elif k >= self.k:
            self.states = {k: state}
            self.desired = {s: d for s, d in self.desired.items() if s >= k}
            self.k = k
        self.advance()

    def on_desired(self, msg: DesiredState) -> None:
        try:
            self.desired[convert.stamp_ns(msg.header.stamp) // self.dt_ns] = convert.desired_from_msg(msg, self.n_dof)
        except ValueError as err:
            return self.drop("desired", err)
        self.advance()

    def on_neighbour(self, msg: SyncError) -> None:
        try:
            signal = convert.signal_from_msg(msg, self.n_dof)
        except ValueError as err:
            return self.drop(f"sync_error of agent {msg.agent}", err)
        if self.lockstep:
            self.neighbours[(msg.agent, msg.step)] = signal
        else:
            self.newest[msg.agent] = (msg.step, signal)
        self.advance()

    def on_ring(self, msg: RingStatus) -> None:
        self.abandoned = set(msg.abandoned)
        self.advance()

    def neighbour(self, j: int | None, k: int) -> tuple[bool, SyncSignal | None, bool]:
        """(available, signal, stale) of neighbour j for step k; None signal where there is none."""
        if j is None:
            return True, None, False
        if j in self.abandoned:
            return True, SyncSignal.virtual(self.n_dof), False
        if self.lockstep:
            signal = self.neighbours.get((j, k))
            return signal is not None, signal, False
        step, signal = self.newest.get(j, (None, None))
        if signal is None or k - step > self.stale_after:
            return True, SyncSignal.virtual(self.n_dof) if self.virtual_policy or signal is None else signal, True
        return True, signal, False

    def advance(self) -> None:
        """Run every step whose inputs are all here (several may be, after a burst)."""
        while self.exit_code is None:
            k = self.k
            state, desired = self.states.get(k), self.desired.get(k)
            if state is None or desired is None:
                return
            t_ns = k * self.dt_ns
            if self.own_signal is None:
                self.own_signal = self.law.signal(state, desired)
                self.sync_pub.publish(convert.signal_to_msg(self.index, k, t_ns, self.own_signal, self.eps_prev,
                                                            self.status_code()))
                self.set_status(NodeStatus.RUNNING)
            ok_p, pred, stale_p = self.neighbour(self.predecessor, k)
            ok_s, succ, stale_s = self.neighbour(self.successor, k)
            if not (ok_p and ok_s):
                return
            tau = self.law.effort(state, desired, self.own_signal, pred, succ)
            self.command_pub.publish(convert.effort_to_msg(t_ns, self.joint_names, tau))
            self.eps_prev = self.own_signal.w - succ.w if succ is not None else np.zeros(self.n_dof)
            self.set_status(NodeStatus.DEGRADED if stale_p or stale_s else NodeStatus.RUNNING)
            self.states.pop(k, None)
            self.desired.pop(k, None)
            self.neighbours.pop((self.predecessor, k), None)
            self.neighbours.pop((self.successor, k), None)
            self.own_signal = None
            self.last_progress = self.steady.now()
            if not self.lockstep:
                return
            self.k = k + 1

    def status_code(self) -> int:
        if self.index in self.abandoned:
            return SyncError.STATUS_ABANDONED
        return SyncError.STATUS_NEIGHBOUR_STALE if self.state == NodeStatus.DEGRADED else SyncError.STATUS_OK


def main(argv=None) -> int:
    raise SystemExit(run(ControllerNode, argv))


if __name__ == "__main__":
    main()
