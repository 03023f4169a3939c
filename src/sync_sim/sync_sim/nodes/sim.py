"""The sim node `/sim`: integrates every agent's plant and publishes /clock and the states.

The sim is the time source and does not itself use sim time; /clock goes out every
`core.timebase.clock_stride` steps, every step up to 1 kHz. Lockstep: publish /clock and every
/agent_<i>/state of step k, wait for every agent's command of k, integrate to k+1; a command
missing for `lockstep_timeout` seconds fails the run, naming the agents. Realtime: a steady-clock
timer integrates one period at a time with each agent's newest command.

Also published: each arm's URDF, latched on /agent_<i>/robot_description (std_msgs/String); a
mobile robot's nav_msgs/Odometry on /agent_<i>/odom; for an agent with a sensor
(`plants.sensors`), the measured state on /agent_<i>/state and the true one on
/agent_<i>/true_state. An agent the planner abandoned gets no effort from the step /ring names on
(up to the step it is readmitted from, if it is), so its drives are off, and is not waited for. A
plant state that stops being finite fails the run.

Realtime deadlines (`core.deadlines`): every tick accounts each agent's command age, late if the
step ran on an older command, missed if older than the delay the start check found stable. These
and the tick jitter go out once a second and at the end on /diagnostics. The sim is DEGRADED while
more than `SimSpec.delay_fraction` of the last `SimSpec.delay_window_steps` steps ran on commands
older than that delay. It holds every plant where it is and fails the run when an agent's newest
command is older than `faults.hold_after_s`, or more than half of the commands have been too old
for that long.

Only commands signed with the run's key (`ros.identity`, parameter `secret_file`) are applied;
others are rejected, counted, logged once a second and reported, DEGRADED while they come and in
the final status. A second publisher of /clock, another graph or a replay on the domain, fails the
run at once.
"""

from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from sync_control.core.deadlines import AgeStats, Histogram, Jitter
from sync_control.core.specs import from_data
from sync_control.core.timebase import clock_stride, step_time
from sync_control.ros import convert
from sync_control.ros.diagnostics import deadline_array
from sync_control.ros.identity import command_is_authentic, read_secret
from sync_control.ros.names import (
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    PLANNER_NODE,
    RING_TOPIC,
    SIM_NODE,
    command_topic,
    controller_node,
    odom_topic,
    robot_description_topic,
    state_topic,
    status_topic,
    true_state_topic,
)
from sync_control.ros.params import declare_config, declare_spec, read_spec, section
from sync_control.ros.qos import DATA, LATCHED, inbound
from sync_control.ros.runtime import GraphNode, run
from sync_msgs.msg import NodeStatus, RingStatus
from sync_sim.plants import PlantSet, SimSpec

STARTUP_TIMEOUT_S = 60.0
UNSIGNED_HOLD_S = 1.0  # DEGRADED for a second after each rejected command
PROGRESS_PERIOD_S = 10.0
# The loop runs mostly outside its checked delay (the safe reaction's second rule): more than this
# share of the steps of the delay window, for faults.hold_after_s on end.
HOLD_FRACTION = 0.5


class SimNode(GraphNode):
    """The `/sim` node (module docstring)."""

    k, dt_ns = 0, 0  # the step being integrated, the period (set from the spec; 0 while starting)

    def __init__(self, **node_options):
        """`node_options` go to rclpy's Node; the container passes its namespace and arguments."""
        super().__init__("sim", **node_options)
        self.run_spec = read_spec(self)
        spec = from_data(SimSpec, section(self.run_spec, "sim"))
        declare_spec(self, "dt_ns", spec.dt_ns, "control period (ns)")
        declare_spec(self, "steps", spec.steps, "number of control steps of the run")
        declare_spec(self, "mode", spec.mode, "lockstep or realtime")
        declare_spec(self, "lockstep_timeout", spec.lockstep_timeout, "seconds to wait for a step's commands")
        self.dt_ns, self.steps, self.timeout_s = spec.dt_ns, spec.steps, spec.lockstep_timeout
        self.key = read_secret(declare_config(self, "secret_file", "", "the run's command key (owner-only file)"))
        self.lockstep = spec.mode == "lockstep"
        self.data_in = inbound(self.lockstep)
        self.plants = PlantSet.from_spec(spec)
        self.n = len(self.plants.plants)
        self.dt = step_time(1, self.dt_ns)
        self.clock_stride = clock_stride(self.dt_ns)
        self.names = [p.joint_names(i) for i, p in enumerate(self.plants.plants, start=1)]
        self.description_pubs = []
        for i, plant in enumerate(self.plants.plants, start=1):
            if plant.robot_description is not None:
                pub = self.create_publisher(String, robot_description_topic(i), LATCHED)
                pub.publish(String(data=plant.robot_description))
                self.description_pubs.append(pub)
        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, DATA)
        self.state_pubs = [self.create_publisher(JointState, state_topic(i), DATA) for i in range(1, self.n + 1)]
        self.clock_msg, self.state_msgs = Clock(), [JointState() for _ in range(self.n)]  # filled every step
        # Agents measured through a sensor: (0-based agent, publisher, message) of their true state.
        self.true_states = [
            (i - 1, self.create_publisher(JointState, true_state_topic(i), DATA), JointState())
            for i, encoder in enumerate(self.plants.encoders, start=1)
            if encoder is not None
        ]
        for msg in self.state_msgs + [msg for _, _, msg in self.true_states]:
            msg.header.frame_id = self.run_id
        self.odom_pubs = {
            i: self.create_publisher(Odometry, odom_topic(i), DATA)
            for i, plant in enumerate(self.plants.plants, start=1)
            if plant.spec.kind == "mobile"
        }
        self.abandoned_from: dict[int, list[tuple[int, int]]] = {}  # agent -> [from, until) step spans
        self.create_subscription(RingStatus, RING_TOPIC, self.on_ring, LATCHED)
        self.command_subs = [
            self.create_subscription(
                JointState, command_topic(i), lambda msg, i=i: self.on_command(i, msg), self.data_in
            )
            for i in range(1, self.n + 1)
        ]
        self.ready_nodes: set[str] = set()
        self.waiting_for = {controller_node(i) for i in range(1, self.n + 1)} | {PLANNER_NODE}
        for name in self.waiting_for:
            self.create_subscription(NodeStatus, status_topic(name), self.on_status, LATCHED)
        self.commands = [np.zeros(p.model.n_effort) for p in self.plants.plants]
        self.command_steps = [0] * self.n
        self.delay_limit, self.delay_fraction = spec.command_delay_limit, spec.delay_fraction
        self.late = np.zeros(spec.delay_window_steps, dtype=bool)
        self.late_since = None  # since when (time.monotonic, s) the delay watch has found too many late
        self.hold_after_s = spec.hold_after_s
        window = max(10, round(1.0 / self.dt))
        self.deadlines = AgeStats([controller_node(i) for i in range(1, self.n + 1)], window, self.delay_limit)
        self.jitter = Jitter(self.dt, window)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DATA)
        self.answered, self.unanswered = [False] * self.n, self.n  # lockstep: who answered step k
        # The run's timing, for its final status: when step 0 went out and the last step ended
        # (time.monotonic, s), each lockstep step's wall time, the plants' share.
        self.first_step_at = self.last_step_at = None
        self.step_times = Histogram(1e-5, 100_000)
        self.step_started = 0.0
        self.plant_s = 0.0
        self.last_unsigned = None
        # Wall times are time.monotonic() seconds (the steady clock; cheaper per step than a ROS Clock).
        self.started = time.monotonic()
        self.last_progress = self.started
        self.start_timer = self.steady_timer(0.02, self.try_start)
        self.steady_timer(0.25, self.watchdog)

    def now_ns(self) -> int:
        """The time of the current step (ns): the sim's own timebase."""
        return self.k * self.dt_ns

    def on_status(self, msg: NodeStatus) -> None:
        """Follow another node's status: fail with a failed node, note a ready one."""
        if not self.ours(msg, status_topic(msg.node)):
            return
        if msg.state == NodeStatus.FAILED and self.exit_code is None:
            self.finish(
                1,
                NodeStatus.FAILED,
                f"{msg.node} failed: {msg.detail}",
                caused_by_other=msg.detail.startswith("stopped by"),
            )
        elif msg.state != NodeStatus.STARTING:
            self.ready_nodes.add(msg.node)

    def try_start(self) -> None:
        """Start step 0 once every node is ready and every link has matched."""
        # The planner follows /clock (use_sim_time); agents take their time from their data.
        agents = [controller_node(i) for i in range(1, self.n + 1)]
        pubs = [(p, self.readers(agent)) for p, agent in zip(self.state_pubs, agents)]
        pubs.append((self.clock_pub, self.readers(PLANNER_NODE)))
        pubs += [(p, self.readers()) for p in self.odom_pubs.values()]
        pubs += [(p, self.readers()) for _, p, _ in self.true_states]
        if self.waiting_for <= self.ready_nodes and self.matched(pubs, self.command_subs):
            self.start_timer.cancel()
            self.set_status(NodeStatus.RUNNING)
            self.last_progress = self.run_started = self.progress_logged = time.monotonic()
            self.get_logger().info(
                f"running: {self.n} agents and the planner ready "
                f"{self.run_started - self.started:.2f} s after the sim started"
            )
            self.first_step_at = time.monotonic()
            self.publish_step()
            if not self.lockstep:
                self.steady_timer(self.dt, self.realtime_tick)
                self.steady_timer(1.0, self.publish_deadlines)

    def watchdog(self) -> None:
        """Fail on a second /clock, a start-up or a lockstep step that takes too long; log progress."""
        if self.exit_code is not None:
            return
        now = time.monotonic()
        clocks = self.get_publishers_info_by_topic(CLOCK_TOPIC)
        if len(clocks) > 1:
            others = sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in clocks})
            return self.finish(
                1,
                NodeStatus.FAILED,
                f"another publisher of {CLOCK_TOPIC} on this ROS domain "
                f"({', '.join(others)}): another graph or a replay is live here",
            )
        if self.state == NodeStatus.STARTING:
            if now - self.started > STARTUP_TIMEOUT_S:
                missing = sorted(self.waiting_for - self.ready_nodes)
                self.finish(
                    1, NodeStatus.FAILED, f"not ready after {STARTUP_TIMEOUT_S:.0f} s: {', '.join(missing) or 'links'}"
                )
        elif self.lockstep and now - self.last_progress > self.timeout_s:
            missing = [
                f"/agent_{i}" for i, ok in enumerate(self.answered, start=1) if not ok and not self.is_abandoned(i)
            ]
            self.finish(
                1,
                NodeStatus.FAILED,
                f"no command for step {self.k} within {self.timeout_s} s from {', '.join(missing)}",
            )
        elif now - self.progress_logged >= PROGRESS_PERIOD_S:
            self.progress_logged = now
            seconds = now - self.run_started
            rate = self.k / seconds
            self.get_logger().info(
                f"step {self.k}/{self.steps} ({self.k / self.steps:.0%}), {rate:.0f} steps/s, "
                f"about {(self.steps - self.k) / max(rate, 1e-9):.0f} s to go"
            )

    def publish_step(self) -> None:
        """Publish /clock, on its stride, and every agent's state, true state and odometry of step k."""
        self.step_started = time.perf_counter()
        t_ns = self.k * self.dt_ns
        if self.k % self.clock_stride == 0:
            self.clock_msg.clock.sec, self.clock_msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
            self.clock_pub.publish(self.clock_msg)
        for i, pub in enumerate(self.state_pubs):
            q, v = self.plants.measured(i)
            pub.publish(convert.state_to_msg(t_ns, self.names[i], q, v, self.plants.applied[i], self.state_msgs[i]))
        for i, pub, msg in self.true_states:
            pub.publish(
                convert.state_to_msg(
                    t_ns, self.names[i], self.plants.q[i], self.plants.v[i], self.plants.applied[i], msg
                )
            )
        for i, pub in self.odom_pubs.items():
            pub.publish(
                convert.odom_to_msg(
                    t_ns, convert.FORMATION_FRAME, f"agent_{i}/base_link", self.plants.q[i - 1], self.plants.v[i - 1]
                )
            )

    def on_ring(self, msg: RingStatus) -> None:
        """Take the abandoned agents and their steps from /ring."""
        if not self.ours(msg, RING_TOPIC):
            return
        spans: dict[int, list[tuple[int, int]]] = {}
        for agent, first, back, _ in convert.ring_records(msg):
            spans.setdefault(agent, []).append((first, self.steps + 1 if back is None else back))
        self.abandoned_from = spans
        if self.lockstep and self.state == NodeStatus.RUNNING:
            self.try_advance()

    def is_abandoned(self, i: int) -> bool:
        """Whether agent i, 1-based, is abandoned as of the current step."""
        return any(first <= self.k < last for first, last in self.abandoned_from.get(i, ()))

    def on_command(self, i: int, msg: JointState) -> None:
        """Take agent i's command if it is signed, well formed and of the step it is for."""
        try:
            effort = convert.effort_from_msg(msg, self.plants.plants[i - 1].model.n_effort)
        except ValueError as err:
            return self.drop("malformed", f"command of agent {i}: {err}")
        stamp = convert.stamp_ns(msg.header.stamp)
        if not command_is_authentic(msg.header.frame_id, self.run_id, self.key, i, stamp, effort):
            self.last_unsigned = (time.monotonic(), command_topic(i))
            return self.drop(
                "unsigned",
                f"a command on {command_topic(i)} that its controller did not sign "
                "(an outside publisher on this ROS domain?)",
            )
        step = stamp // self.dt_ns
        if self.lockstep and step != self.k or not self.lockstep and step < self.command_steps[i - 1]:
            return
        self.commands[i - 1] = effort
        self.command_steps[i - 1] = step
        self.answer(i)
        if self.lockstep:
            self.try_advance()

    def answer(self, i: int) -> None:
        """Note that agent i answered the current step."""
        if not self.answered[i - 1]:
            self.answered[i - 1] = True
            self.unanswered -= 1

    def try_advance(self) -> None:
        """Lockstep: step once every agent not abandoned has answered; abandoned ones get no effort.

        Answers are counted, not scanned: with n agents a scan on each command is n^2 per step.
        """
        for i in self.abandoned_from:
            if self.is_abandoned(i):
                self.commands[i - 1][:] = 0.0
                self.answer(i)
        if self.unanswered == 0:
            self.answered, self.unanswered = [False] * self.n, self.n
            self.advance()

    def advance(self) -> None:
        """Integrate one period with the commands in, then publish the next step or finish."""
        if not self.lockstep:
            for i in self.abandoned_from:
                if self.is_abandoned(i):
                    self.commands[i - 1][:] = 0.0
            reason = self.watch_deadlines()
            if reason:
                return self.finish(1, NodeStatus.FAILED, reason)
        started = time.perf_counter()
        if self.lockstep:
            self.step_times.add(started - self.step_started)
        self.plants.step(step_time(self.k, self.dt_ns), self.dt, self.commands)
        self.plant_s += time.perf_counter() - started
        reason = self.plants.diverged(self.k)
        if reason:
            return self.finish(1, NodeStatus.FAILED, reason)
        self.k += 1
        self.last_step_at = time.monotonic()
        self.last_progress = time.monotonic()
        self.report_status(*self.health())
        if self.k >= self.steps:
            seconds = time.monotonic() - self.run_started
            self.finish(
                0, NodeStatus.DONE, f"done: {self.steps} steps in {seconds:.2f} s ({self.steps / seconds:.0f} steps/s)"
            )
        else:
            self.publish_step()

    def health(self) -> tuple[int, str]:
        """RUNNING, or DEGRADED with every reason that holds now.

        The reasons: in realtime, commands older than the checked delay; unsigned commands within
        the last second.
        """
        reasons = []
        if self.delay_limit is not None and not self.lockstep:
            age = self.k - 1 - min(self.command_steps)
            self.late[self.k % self.late.size] = age > self.delay_limit
            fraction = float(self.late[: min(self.k, self.late.size)].mean())
            if fraction > self.delay_fraction:
                reasons.append(
                    f"commands older than the {self.delay_limit} step(s) the loop is checked stable for, "
                    f"on more than {self.delay_fraction:.0%} of the last {self.late.size} steps "
                    "(outside its guarantees)"
                )
            if fraction > HOLD_FRACTION:
                self.late_since = self.late_since or self.last_progress
            else:
                self.late_since = None
        if self.last_unsigned is not None and self.last_progress - self.last_unsigned[0] < UNSIGNED_HOLD_S:
            reasons.append(
                f"rejecting unsigned commands on {self.last_unsigned[1]} ({self.dropped['unsigned']} so far)"
            )
        return (NodeStatus.DEGRADED, "; ".join(reasons)) if reasons else (NodeStatus.RUNNING, "")

    def watch_deadlines(self) -> str:
        """Realtime, before integrating step k: account the command ages; why to hold and fail, or "".

        The hold rule is the module docstring's.
        """
        ages = [0 if self.is_abandoned(i) else self.k - self.command_steps[i - 1] for i in range(1, self.n + 1)]
        self.deadlines.observe(ages)
        held = (
            f"plants held at step {self.k} (t = {self.k * self.dt:.3f} s; faults.hold_after_s = {self.hold_after_s:g})"
        )
        oldest = max(range(self.n), key=lambda j: ages[j])
        if ages[oldest] * self.dt > self.hold_after_s:
            return (
                f"no new command from {controller_node(oldest + 1)} for {ages[oldest] * self.dt:.2f} s "
                f"({ages[oldest]} steps): {held}"
            )
        if self.late_since is not None and time.monotonic() - self.late_since > self.hold_after_s:
            return (
                f"commands older than the {self.delay_limit} step(s) the loop is checked stable for, on more "
                f"than {HOLD_FRACTION:.0%} of the steps for {self.hold_after_s:g} s: {held}"
            )
        return ""

    def publish_deadlines(self) -> None:
        """Publish the deadline accounting on /diagnostics (`ros.diagnostics`), with the tick jitter."""
        p50, p99 = self.jitter.percentiles()
        behind = time.monotonic() - self.run_started - self.k * self.dt
        self.diagnostics_pub.publish(
            deadline_array(
                SIM_NODE,
                "commands",
                self.deadlines,
                self.dt,
                self.now_ns(),
                self.run_id,
                {
                    "tick_jitter_p50_ms": p50 * 1e3,
                    "tick_jitter_p99_ms": p99 * 1e3,
                    "tick_jitter_worst_ms": self.jitter.worst * 1e3,
                    "tick_overruns": self.jitter.overruns,
                    "ticks": self.jitter.count,
                    "behind_wall_clock_s": behind,
                },
            )
        )

    def final_report(self) -> dict:
        """The run's timing (`timing`) and, in realtime, its deadline accounting (`deadlines`)."""
        if self.first_step_at is None or self.last_step_at is None:
            return {}
        timing = {
            "first_step_monotonic_s": self.first_step_at,
            "run_s": self.last_step_at - self.first_step_at,
            "steps": self.k,
            "plant_s": self.plant_s,
        }
        if self.lockstep:
            timing.update(
                step_ms_p50=self.step_times.percentile(50) * 1e3, step_ms_p99=self.step_times.percentile(99) * 1e3
            )
            return {"timing": timing}
        deadlines = self.deadlines.run_summary()
        deadlines.update(
            jitter_p50_ms=self.jitter.run.percentile(50) * 1e3,
            jitter_p99_ms=self.jitter.run.percentile(99) * 1e3,
            overruns=self.jitter.overruns,
            ticks=self.jitter.count,
        )
        return {"timing": timing, "deadlines": deadlines}

    def finish(self, code: int, state: int, detail: str = "", caused_by_other: bool = False) -> None:
        """As `GraphNode.finish`, publishing the realtime deadline accounting a last time first."""
        if self.exit_code is None and not self.lockstep and self.deadlines.steps:
            self.publish_deadlines()
        super().finish(code, state, detail, caused_by_other)

    def realtime_tick(self) -> None:
        """Realtime: one period's tick, its jitter noted."""
        if self.exit_code is None:
            self.jitter.tick(time.monotonic())
            self.advance()


def main(argv=None) -> int:
    """The `/sim` node's process."""
    raise SystemExit(run(SimNode, argv))


if __name__ == "__main__":
    main()
