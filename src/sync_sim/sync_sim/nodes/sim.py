"""The sim node `/sim`: integrates every agent's plant and publishes /clock and the states.

Lockstep mode: publish /clock and every /agent_<i>/state for step k, wait until every agent's
command for step k is in, integrate to k+1, repeat; a missing command fails the run after
`lockstep_timeout` seconds, naming the agents that did not answer. Realtime mode: a steady-clock
timer integrates one period at a time with the newest command of each agent (held otherwise).
The sim is the time source, so it does not itself use sim time. Each arm's URDF is latched once on
/agent_<i>/robot_description (std_msgs/String), so robot_state_publisher and RViz can show it.
A mobile robot's state also goes out as nav_msgs/Odometry on /agent_<i>/odom. An agent the
planner abandoned (/ring, from its step on) gets no effort and is not waited for, so the run goes
on without it (its drives are off: the robot coasts).
A plant state that stops being finite fails the run ("diverged at step k: ..."); in realtime, the
age of the commands it integrates is watched against the largest command delay the start check
found stable (DEGRADED while too many are older).
"""
from __future__ import annotations

import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from nav_msgs.msg import Odometry
from sync_msgs.msg import NodeStatus, RingStatus

from sync_control.core.specs import from_data
from sync_control.core.timebase import step_time
from sync_control.ros import convert
from sync_control.ros.names import (CLOCK_TOPIC, PLANNER_NODE, RING_TOPIC, command_topic, controller_node, odom_topic,
                                    robot_description_topic, state_topic, status_topic)
from sync_control.ros.params import declare_spec, read_spec, section
from sync_control.ros.qos import DATA, LATCHED
from sync_control.ros.runtime import GraphNode, run
from sync_sim.plants import PlantSet, SimSpec

STARTUP_TIMEOUT_S = 60.0


class SimNode(GraphNode):
    def __init__(self):
        super().__init__("sim")
        self.run_spec = read_spec(self)
        spec = from_data(SimSpec, section(self.run_spec, "sim"))
        declare_spec(self, "dt_ns", spec.dt_ns, "control period (ns)")
        declare_spec(self, "steps", spec.steps, "number of control steps of the run")
        declare_spec(self, "mode", spec.mode, "lockstep or realtime")
        declare_spec(self, "lockstep_timeout", spec.lockstep_timeout, "seconds to wait for a step's commands")
        self.dt_ns, self.steps, self.timeout_s = spec.dt_ns, spec.steps, spec.lockstep_timeout
        self.lockstep = spec.mode == "lockstep"
        self.plants = PlantSet.from_spec(spec)
        self.n = len(self.plants.plants)
        self.dt = step_time(1, self.dt_ns)
        self.names = [p.joint_names(i) for i, p in enumerate(self.plants.plants, start=1)]
        self.description_pubs = []
        for i, plant in enumerate(self.plants.plants, start=1):
            if plant.robot_description is not None:
                pub = self.create_publisher(String, robot_description_topic(i), LATCHED)
                pub.publish(String(data=plant.robot_description))
                self.description_pubs.append(pub)
        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, DATA)
        self.state_pubs = [self.create_publisher(JointState, state_topic(i), DATA) for i in range(1, self.n + 1)]
        self.odom_pubs = {i: self.create_publisher(Odometry, odom_topic(i), DATA)
                          for i, plant in enumerate(self.plants.plants, start=1) if plant.spec.kind == "mobile"}
        self.abandoned_from: dict[int, int] = {}
        self.create_subscription(RingStatus, RING_TOPIC, self.on_ring, LATCHED)
        self.command_subs = [self.create_subscription(JointState, command_topic(i),
                                                      lambda msg, i=i: self.on_command(i, msg), DATA)
                             for i in range(1, self.n + 1)]
        self.ready_nodes: set[str] = set()
        self.waiting_for = {controller_node(i) for i in range(1, self.n + 1)} | {PLANNER_NODE}
        for name in self.waiting_for:
            self.create_subscription(NodeStatus, status_topic(name), self.on_status, LATCHED)
        self.commands = [np.zeros(p.model.n_effort) for p in self.plants.plants]
        self.command_steps = [0] * self.n
        self.delay_limit, self.delay_fraction = spec.command_delay_limit, spec.delay_fraction
        self.late = np.zeros(spec.delay_window_steps, dtype=bool)
        self.answered = [False] * self.n
        self.k = 0
        self.started = self.steady.now()
        self.last_progress = self.started
        self.start_timer = self.steady_timer(0.02, self.try_start)
        self.steady_timer(0.25, self.watchdog)

    def on_status(self, msg: NodeStatus) -> None:
        if msg.state == NodeStatus.FAILED and self.exit_code is None:
            self.finish(1, NodeStatus.FAILED, f"{msg.node} failed: {msg.detail}")
        elif msg.state != NodeStatus.STARTING:
            self.ready_nodes.add(msg.node)

    def try_start(self) -> None:
        # Every use_sim_time node (agents and planner) subscribes to /clock.
        agents = [controller_node(i) for i in range(1, self.n + 1)]
        pubs = [(p, self.readers(agent)) for p, agent in zip(self.state_pubs, agents)]
        pubs.append((self.clock_pub, self.readers(PLANNER_NODE, *agents)))
        pubs += [(p, self.readers()) for p in self.odom_pubs.values()]
        if self.waiting_for <= self.ready_nodes and self.matched(pubs, self.command_subs):
            self.start_timer.cancel()
            self.set_status(NodeStatus.RUNNING)
            self.last_progress = self.run_started = self.steady.now()
            self.get_logger().info(f"running: {self.n} agents and the planner ready "
                                   f"{(self.run_started - self.started).nanoseconds * 1e-9:.2f} s after the sim started")
            self.publish_step()
            if not self.lockstep:
                self.steady_timer(self.dt, self.realtime_tick)

    def watchdog(self) -> None:
        now = self.steady.now()
        if self.state == NodeStatus.STARTING:
            if (now - self.started).nanoseconds * 1e-9 > STARTUP_TIMEOUT_S:
                missing = sorted(self.waiting_for - self.ready_nodes)
                self.finish(1, NodeStatus.FAILED, f"not ready after {STARTUP_TIMEOUT_S:.0f} s: {', '.join(missing) or 'links'}")
        elif self.lockstep and (now - self.last_progress).nanoseconds * 1e-9 > self.timeout_s:
            missing = [f"/agent_{i}" for i, ok in enumerate(self.answered, start=1) if not ok and not self.is_abandoned(i)]
            self.finish(1, NodeStatus.FAILED,
                        f"no command for step {self.k} within {self.timeout_s} s from {', '.join(missing)}")

    def publish_step(self) -> None:
        t_ns = self.k * self.dt_ns
        self.clock_pub.publish(Clock(clock=convert.time_msg(t_ns)))
        for i, pub in enumerate(self.state_pubs):
            pub.publish(convert.state_to_msg(t_ns, self.names[i], self.plants.q[i], self.plants.v[i],
                                             self.plants.applied[i]))
        for i, pub in self.odom_pubs.items():
            pub.publish(convert.odom_to_msg(t_ns, convert.FORMATION_FRAME, f"agent_{i}/base_link",
                                            self.plants.q[i - 1], self.plants.v[i - 1]))

    def on_ring(self, msg: RingStatus) -> None:
        self.abandoned_from = dict(zip(msg.abandoned, msg.abandoned_from_step))
        if self.lockstep and self.state == NodeStatus.RUNNING:
            self.try_advance()

    def is_abandoned(self, i: int) -> bool:
        """Agent i (1-based) is abandoned as of the current step."""
        return self.abandoned_from.get(i, self.steps + 1) <= self.k

    def on_command(self, i: int, msg: JointState) -> None:
        try:
            effort = convert.effort_from_msg(msg, self.plants.plants[i - 1].model.n_effort)
        except ValueError as err:
            self.get_logger().warning(f"dropped command of agent {i}: {err}", throttle_duration_sec=1.0)
            return
        if self.lockstep and convert.stamp_ns(msg.header.stamp) != self.k * self.dt_ns:
            return
        self.commands[i - 1] = effort
        self.command_steps[i - 1] = convert.stamp_ns(msg.header.stamp) // self.dt_ns
        self.answered[i - 1] = True
        if self.lockstep:
            self.try_advance()

    def try_advance(self) -> None:
        """Lockstep: step once every agent not abandoned has answered (abandoned ones get no effort)."""
        for i in range(1, self.n + 1):
            if self.is_abandoned(i):
                self.commands[i - 1][:] = 0.0
                self.answered[i - 1] = True
        if all(self.answered):
            self.answered = [False] * self.n
            self.advance()

    def advance(self) -> None:
        if self.delay_limit is not None and not self.lockstep:
            self.watch_delay()
        if not self.lockstep:
            for i in self.abandoned_from:
                if self.is_abandoned(i):
                    self.commands[i - 1][:] = 0.0
        self.plants.step(step_time(self.k, self.dt_ns), self.dt, self.commands)
        reason = self.plants.diverged(self.k)
        if reason:
            return self.finish(1, NodeStatus.FAILED, reason)
        self.k += 1
        self.last_progress = self.steady.now()
        if self.k >= self.steps:
            seconds = (self.steady.now() - self.run_started).nanoseconds * 1e-9
            self.finish(0, NodeStatus.DONE, f"done: {self.steps} steps in {seconds:.2f} s "
                                            f"({self.steps / seconds:.0f} steps/s)")
        else:
            self.publish_step()

    def watch_delay(self) -> None:
        """Realtime: how old the commands integrated now are, against the checked limit."""
        age = self.k - min(self.command_steps)
        self.late[self.k % self.late.size] = age > self.delay_limit
        fraction = float(self.late[:min(self.k + 1, self.late.size)].mean())
        if fraction > self.delay_fraction:
            self.set_status(NodeStatus.DEGRADED, f"commands older than the {self.delay_limit} step(s) the loop is "
                                                 f"checked stable for, on more than {self.delay_fraction:.0%} of the "
                                                 f"last {self.late.size} steps (outside its guarantees)")
        elif self.state == NodeStatus.DEGRADED:
            self.set_status(NodeStatus.RUNNING)

    def realtime_tick(self) -> None:
        if self.exit_code is None:
            self.advance()


def main(argv=None) -> int:
    raise SystemExit(run(SimNode, argv))


if __name__ == "__main__":
    main()
