"""Life cycle shared by the graph's nodes: status, readiness, steady timers, the spin loop.

Every node publishes a latched sync_msgs/NodeStatus on `<node>/status`, stamped with the sim time
of the change. It reports READY once its publishers have matched every subscriber the run needs
(reliable volatile writers deliver only to readers they have matched, so this is what makes the
first lockstep step safe), and it exits when the sim reports DONE or FAILED. RUNNING and DEGRADED
go through `core.hysteresis` (no flapping). Its final status, with what it dropped, also goes to
the file named by the parameter `status_file` (the launcher's, to name the cause of a failed run).
Timers run on the steady clock: with use_sim_time a ROS timer would not fire before the first /clock.

Every message it takes in is checked for the run's identity (`ros.identity`, parameter `run_id`)
before anything else; another graph's or a stray publisher's is dropped and counted.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
import yaml
from rclpy.clock import Clock, ClockType
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from sync_control.core.hysteresis import StatusHysteresis
from sync_msgs.msg import NodeStatus

from .convert import time_msg
from .memory import lock_memory
from .names import RECORDER_NODE, SIM_NODE, status_topic
from .qos import LATCHED

CLEANUP_TIMEOUT_S = 3.0
CLEANUP_BACKSTOP_S = 2.0
STATE_NAMES = {getattr(NodeStatus, n): n for n in ("STARTING", "READY", "RUNNING", "DEGRADED", "DONE", "FAILED")}


class GraphNode(Node):
    """A node of the synchronization graph with a status topic, the run's identity and an exit code."""

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        self.declare_parameter("expect_recorder", False)
        self.expect_recorder = bool(self.get_parameter("expect_recorder").value)
        self.status_file = str(self.declare_parameter("status_file", "").value)
        self.run_id = str(self.declare_parameter("run_id", "").value)
        if not self.run_id:
            raise ValueError("parameter run_id: not set (start the graph with launch.sh)")
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.exit_code: int | None = None
        self.finished_at = float("inf")  # time.monotonic() when it finished
        self.cpu_running: float | None = None  # the process's CPU seconds when this node began to run
        self.state, self.detail = None, ""
        self.dropped: dict[str, int] = {}
        self.outside: list[dict] = []  # when and how the run left its guarantees (`note_outside`)
        self._hysteresis = StatusHysteresis(NodeStatus.RUNNING, NodeStatus.DEGRADED)
        self._status_pub = self.create_publisher(NodeStatus, status_topic(self.get_fully_qualified_name()), LATCHED)
        self.set_status(NodeStatus.STARTING)

    def now_ns(self) -> int:
        """The sim time of the node's present (its ROS clock: sim time for use_sim_time nodes)."""
        return self.get_clock().now().nanoseconds

    def set_status(self, state: int, detail: str = "") -> None:
        """Publish the node's status now if it changed (state or detail): for events."""
        if (state, detail) == (self.state, self.detail):
            return
        self._hysteresis.shown = None
        self.report_status(state, detail)

    def report_status(self, state: int, detail: str = "") -> None:
        """Publish the status as a step finds it, through the hysteresis, so that it does not flap.

        For what is judged every step: a stale neighbour, late commands. A DEGRADED status needs a
        detail (ValueError).
        """
        if state == NodeStatus.DEGRADED and not detail:
            raise ValueError("a DEGRADED status needs its reason")
        shown = self._hysteresis.offer(state, detail, time.monotonic())  # the steady clock, cheaply
        if shown is None:
            return
        self.state, self.detail = shown
        if state == NodeStatus.RUNNING and self.cpu_running is None:
            self.cpu_running = time.process_time()
        msg = NodeStatus(node=self.get_fully_qualified_name(), state=state, detail=detail)
        msg.header.stamp = time_msg(self.now_ns())
        msg.header.frame_id = self.run_id
        self._status_pub.publish(msg)

    def note_outside(self, reason: str) -> None:
        """Note that the run has left its guarantees (a live change).

        The final status lists it, and the launcher ends such a run `degraded`. A reason already
        noted is not noted again.
        """
        if all(o["reason"] != reason for o in self.outside):
            self.outside.append({"reason": reason, "t_s": self.now_ns() * 1e-9})

    def ours(self, msg, topic: str) -> bool:
        """True for a message of this run; another's is dropped, counted and logged once a second."""
        if msg.header.frame_id == self.run_id:
            return True
        self.drop(
            "foreign",
            f"{topic}: a message of another graph or publisher "
            f"(frame_id {msg.header.frame_id[:40]!r}, this run is {self.run_id!r})",
        )
        return False

    def drop(self, kind: str, what: str) -> None:
        """Count a message not used (kind: foreign, malformed, unsigned, ...) and log it once a second."""
        count = self.dropped[kind] = self.dropped.get(kind, 0) + 1
        self.get_logger().warning(f"dropped {what} ({count} {kind} so far)", throttle_duration_sec=1.0)

    def steady_timer(self, period_s: float, callback: Callable[[], None]):
        return self.create_timer(period_s, callback, clock=self.steady)

    def finish(self, code: int, state: int, detail: str = "", caused_by_other: bool = False) -> None:
        """End the node's run: publish the final status; the spin loop then exits with `code`.

        Only a node that fails for its own reason logs an error; one that ends because another
        failed, or that a signal stopped, says so at a lower level, so the log names the first.
        """
        if self.exit_code is None:
            if detail:
                log = self.get_logger()
                (
                    log.info
                    if not code or detail.startswith("stopped by")
                    else log.warning
                    if caused_by_other
                    else log.error
                )(detail)
            self.set_status(state, detail)
            self.exit_code = code
            self.finished_at = time.monotonic()
            if self.status_file:
                # pid and CPU seconds: nodes sharing a process (grouped, composed) report the same process
                Path(self.status_file).write_text(
                    yaml.safe_dump(
                        {
                            "node": self.get_fully_qualified_name(),
                            "state": STATE_NAMES.get(state, str(state)),
                            "detail": detail,
                            "exit_code": code,
                            "dropped": dict(self.dropped),
                            "outside_guarantees": list(self.outside),
                            "pid": os.getpid(),
                            "cpu_s": time.process_time(),
                            "cpu_s_running": self.cpu_running,
                            **self.final_report(),
                        }
                    )
                )

    def final_report(self) -> dict:
        """What the node adds to its final status file (the sim: its timing and deadlines)."""
        return {}

    def follow_sim(self) -> None:
        """Exit when the sim reports DONE (code 0) or FAILED (code 1)."""

        def on_status(msg: NodeStatus) -> None:
            if not self.ours(msg, status_topic(SIM_NODE)):
                return
            if msg.state == NodeStatus.DONE:
                self.finish(0, NodeStatus.DONE)
            elif msg.state == NodeStatus.FAILED:
                self.finish(1, NodeStatus.FAILED, f"sim failed: {msg.detail}", caused_by_other=True)

        self.create_subscription(NodeStatus, status_topic(SIM_NODE), on_status, LATCHED)

    def readers(self, *nodes: str) -> set[str]:
        """The subscriber nodes a publisher of this node must have matched: `nodes`, and the recorder."""
        return set(nodes) | ({RECORDER_NODE} if self.expect_recorder else set())

    def matched(self, publishers: list[tuple[object, set[str]]], subscriptions: list[object]) -> bool:
        """True when every publisher has matched its needed reader nodes and every subscription a publisher.

        A count of matched readers is not enough: an outside reader (record.sh, ros2 topic echo) could
        stand in for an agent whose reader has not matched yet, and the agent would miss step 0. So
        the needed nodes must be among the topic's discovered readers, and every discovered reader
        must be matched.
        """
        for publisher, needed in publishers:
            infos = self.get_subscriptions_info_by_topic(publisher.topic_name)
            found = {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos}
            if not needed <= found or publisher.get_subscription_count() < len(infos):
                return False
        return all(s.get_publisher_count() >= 1 for s in subscriptions)


def run(make_node: Callable[[], GraphNode], argv: list[str] | None = None) -> int:
    """One node in its own process (the default layout): `run_nodes` with one node."""
    return run_nodes([make_node], argv)


def run_nodes(makers: list[Callable[[], GraphNode]], argv: list[str] | None = None) -> int:
    """Create the nodes, spin them in one executor until all have finished, flush their publishers.

    It returns the first non-zero exit code in the order the nodes finished, 0 if none. Several
    nodes in one process, the grouped and composed layouts of `sync_tools.container`, stay
    separate rclpy nodes, each with its own name, parameters, topics and status; one DDS
    participant carries them. A node that finishes early, like an abandoned agent, stops stepping
    and waits for the others. A node that cannot be configured prints one error line and the
    process returns 2. SIGINT and SIGTERM end every node cleanly: exit code 130 or 143, unless it
    had finished.
    """
    try:
        lock_memory()
    except OSError as err:
        print(f"error: scheduling.lock_memory: {err}", file=sys.stderr)
        return 2
    rclpy.init(args=argv if argv is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[GraphNode] = []
    try:
        try:
            for make_node in makers:
                nodes.append(make_node())
        except ValueError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2

        def on_signal(signum, _frame):
            for node in nodes:
                node.finish(128 + signum, NodeStatus.FAILED, f"stopped by {signal.Signals(signum).name}")

        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, on_signal)
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        # The EventsExecutor's timeout-less spin hangs in this wheel: spin in slices.
        while any(node.exit_code is None for node in nodes):
            executor.spin_once(timeout_sec=0.1)
        code = next((node.exit_code for node in sorted(nodes, key=lambda n: n.finished_at) if node.exit_code), 0)
        # rclpy rarely hangs in its shutdown (destroy_node, executor shutdown) where no Python signal
        # handler runs: past CLEANUP_TIMEOUT_S the process ends with the run's exit code anyway.
        sys.stdout.flush()
        sys.stderr.flush()
        watchdog = threading.Timer(CLEANUP_TIMEOUT_S, os._exit, args=(code,))
        watchdog.daemon = True
        watchdog.start()
        # Some of those hangs spin in C++ holding the GIL, where no Python thread runs either:
        # faulthandler's own thread needs no GIL and ends the process (exit 1, the stacks on stderr;
        # the launcher counts a process whose nodes had all finished as done).
        faulthandler.dump_traceback_later(CLEANUP_TIMEOUT_S + CLEANUP_BACKSTOP_S, exit=True)
        for node in nodes:
            for publisher in node.publishers:
                publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=1.0))
        executor.shutdown(timeout_sec=1.0)
        return code
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
