"""The floor: how fast a lockstep ring of our graph's shape can step on this machine at all.

    python -m sync_bench.floor --n N --steps S --layout process|composed [--dt-ms 0.25] [--json]

A minimal rclpy ring with exactly the graph's three hops per step and nothing else: no law, plant,
planner, identity or status. The sim publishes every agent's JointState of step k on
/agent_<i>/state. Each agent publishes its SyncError on /agent_<i>/sync_error and, once it has both
ring neighbours' SyncError of k, its JointState command on /agent_<i>/command. With all n commands
of k in, the sim publishes step k+1. QoS and executor are the graph's: `sync_control.ros.qos` DATA
out and KEEP_ALL reliable in, an EventsExecutor spun in slices. So what the graph costs beyond this
is ours, and what this costs is rclpy's and DDS's.

`process` runs one OS process per node, n agents and the sim, as the launcher does; `composed`
runs every node in this one process on one EventsExecutor. Discovery is polled: each agent reports
on a latched topic once its publishers have matched their readers, and the sim starts step 0 when
every agent has and its own state publishers have matched. ROS_DOMAIN_ID must be set, 0..232; the
caller picks a free domain.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import rclpy
from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt32

from sync_control.core.fields import REQUIRED, Field
from sync_control.ros.names import command_topic, state_topic, sync_error_topic
from sync_control.ros.qos import DATA, LATCHED, inbound
from sync_msgs.msg import SyncError
from sync_tools.domain import DOMAIN, discovery_env
from sync_tools.options import add_option

LAYOUTS = ("process", "composed")
READY_TOPIC = "/floor/ready"
# The sim reads every agent's one latched readiness sample: keep all, so none overwrites another.
READY_IN = QoSProfile(
    depth=1000,
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
JOINT = ["j"]
POLL_S = 0.02  # discovery poll and stall watch
SPIN_SLICE_S = 0.1  # the EventsExecutor's timeout-less spin hangs in this wheel
STARTUP_TIMEOUT_S = 300.0  # 51 processes start and discover each other on 2 cores in about a minute
STALL_TIMEOUT_S = 30.0
ACK_TIMEOUT_S = 2.0
EXIT_GRACE_S = 5.0
# The options that take a number.
RING_SIZE = Field("agents in the ring", "integer", "", 2, default=REQUIRED)
STEPS = Field("lockstep steps to run", "integer", "", 1, default=REQUIRED)
DT_MS = Field(
    "the sample time the stamps carry (the default is the Ch.3 axes'; steps run as fast as they can)",
    "number",
    "ms",
    0,
    open_low=True,
    default=0.25,
)
STOP_GRACE_S = 3.0


class FloorError(RuntimeError):
    """A floor run that did not finish; the message says which node and why."""


def stamp(k: int, dt_ns: int) -> Time:
    """t_k = k dt as a message stamp, in integer nanoseconds as the graph's timebase."""
    ns = k * dt_ns
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def step_of(t: Time, dt_ns: int) -> int:
    """The step a stamp belongs to, the inverse of `stamp`."""
    return (t.sec * 1_000_000_000 + t.nanosec + dt_ns // 2) // dt_ns


def ring_neighbours(i: int, n: int) -> list[int]:
    """Agent i's two ring neighbours i-1 and i+1, 1-based modulo n; one agent when n = 2."""
    return sorted({(i - 2) % n + 1, i % n + 1})


def percentile(values: list[float], q: float) -> float:
    """The nearest-rank q-th percentile: a value that occurred, no interpolation between steps."""
    ordered = sorted(values)
    return ordered[max(0, math.ceil(q / 100 * len(ordered)) - 1)]


class CpuWindow:
    """CPU seconds of this process between start() and stop(): the cost of stepping.

    All its threads count, DDS's included; start-up and discovery do not.
    """

    def __init__(self):
        self.began: float | None = None
        self.seconds: float | None = None

    def start(self) -> None:
        """Open the window."""
        self.began = time.process_time()

    def stop(self) -> None:
        """Close the window; `seconds` is its CPU time."""
        self.seconds = time.process_time() - self.began


class FloorAgent(Node):
    """Agent i: state in, SyncError out, and with both neighbours' SyncError of a step its command out.

    Its only work is copying numbers, so the cost is the messaging's.
    """

    def __init__(self, i: int, n: int, steps: int, dt_ns: int):
        super().__init__("controller", namespace=f"/agent_{i}")
        self.i, self.steps, self.dt_ns = i, steps, dt_ns
        self.neighbours = ring_neighbours(i, n)
        self.error_pub = self.create_publisher(SyncError, sync_error_topic(i), DATA)
        self.command_pub = self.create_publisher(JointState, command_topic(i), DATA)
        self.ready_pub = self.create_publisher(UInt32, READY_TOPIC, LATCHED)
        self.state_sub = self.create_subscription(JointState, state_topic(i), self.on_state, inbound(True))
        self.neighbour_subs = [
            self.create_subscription(SyncError, sync_error_topic(j), self.on_neighbour, inbound(True))
            for j in self.neighbours
        ]
        self.own: dict[int, float] = {}  # step -> own w
        self.heard: dict[int, dict[int, float]] = {}  # step -> {neighbour: its w}
        self.cpu = CpuWindow()
        self.finished = False
        self.ready_timer = self.create_timer(POLL_S, self.check_ready)

    def check_ready(self) -> None:
        """Report ready once each publisher has matched its readers and each subscription its publisher.

        A reliable volatile writer delivers only to matched readers, so step 0 would be lost otherwise.
        """
        if (
            self.error_pub.get_subscription_count() >= len(self.neighbours)
            and self.command_pub.get_subscription_count() >= 1
            and self.state_sub.get_publisher_count() >= 1
            and all(s.get_publisher_count() >= 1 for s in self.neighbour_subs)
        ):
            self.ready_pub.publish(UInt32(data=self.i))
            self.ready_timer.cancel()

    def on_state(self, msg: JointState) -> None:
        k = step_of(msg.header.stamp, self.dt_ns)
        if k == 0:
            self.cpu.start()
        w = msg.position[0]
        error = SyncError(
            agent=self.i, step=k, e=[w], w=[w], w_dot=[msg.velocity[0]], eps=[0.0], z=[0.0], status=SyncError.STATUS_OK
        )
        error.header.stamp = msg.header.stamp
        self.error_pub.publish(error)
        self.own[k] = w
        self.try_command(k)

    def on_neighbour(self, msg: SyncError) -> None:
        self.heard.setdefault(msg.step, {})[msg.agent] = msg.w[0]
        self.try_command(msg.step)

    def try_command(self, k: int) -> None:
        """Publish step k's command once its state and both neighbours' SyncError of k are in."""
        near = self.heard.get(k, {})
        if k not in self.own or len(near) < len(self.neighbours):
            return
        w = self.own.pop(k)
        del self.heard[k]
        command = JointState(name=JOINT, effort=[sum(near.values()) - len(near) * w])
        command.header.stamp = stamp(k, self.dt_ns)
        self.command_pub.publish(command)
        if k == self.steps - 1:
            self.cpu.stop()
            self.finished = True

    def over(self) -> bool:
        """Its part is done once its last command is out; it never fails by itself."""
        return self.finished

    def result(self) -> dict:
        """What it writes to its result file: its CPU while stepping."""
        return {"cpu_s": self.cpu.seconds}


class FloorSim(Node):
    """The sim: publishes every agent's state of step k once all commands of k-1 are in.

    It records each step's wall time, from publication to the last command, and its CPU while
    stepping.
    """

    def __init__(self, n: int, steps: int, dt_ns: int):
        super().__init__("sim")
        self.n, self.steps, self.dt_ns = n, steps, dt_ns
        self.state_pubs = [self.create_publisher(JointState, state_topic(i), DATA) for i in range(1, n + 1)]
        self.command_subs = [
            self.create_subscription(JointState, command_topic(i), partial(self.on_command, i), inbound(True))
            for i in range(1, n + 1)
        ]
        self.ready: set[int] = set()
        self.create_subscription(UInt32, READY_TOPIC, lambda msg: self.ready.add(msg.data), READY_IN)
        self.created = time.monotonic()
        self.k: int | None = None
        self.got: set[int] = set()
        self.published_at = 0.0
        self.last_progress = 0.0
        self.t0: float | None = None
        self.t_end: float | None = None
        self.step_s: list[float] = []
        self.cpu = CpuWindow()
        self.error: str | None = None
        self.done = False
        self.create_timer(POLL_S, self.watch)

    def unready(self) -> list[str]:
        """What step 0 still waits for (empty when it can start)."""
        missing = [f"agent {i} not ready" for i in range(1, self.n + 1) if i not in self.ready]
        missing += [
            f"state of agent {i} unmatched"
            for i, p in enumerate(self.state_pubs, start=1)
            if p.get_subscription_count() < 1
        ]
        missing += [
            f"command of agent {i} has no publisher"
            for i, s in enumerate(self.command_subs, start=1)
            if s.get_publisher_count() < 1
        ]
        return missing

    def watch(self) -> None:
        """Start step 0 once discovery is complete; fail a start-up or a step that takes too long."""
        if self.done or self.error:
            return
        now = time.monotonic()
        if self.k is None:
            missing = self.unready()
            if not missing:
                self.t0 = now
                self.cpu.start()
                self.publish(0)
            elif now - self.created > STARTUP_TIMEOUT_S:
                self.error = f"not started after {STARTUP_TIMEOUT_S:.0f} s: " + ", ".join(missing[:5])
        elif now - self.last_progress > STALL_TIMEOUT_S:
            self.error = (
                f"step {self.k} stalled for {STALL_TIMEOUT_S:.0f} s: commands of agents "
                f"{sorted(set(range(1, self.n + 1)) - self.got)} missing"
            )

    def publish(self, k: int) -> None:
        """Every agent's state of step k: position t_k, a number to copy, nothing to integrate."""
        self.k, self.got = k, set()
        t = stamp(k, self.dt_ns)
        position = [k * self.dt_ns * 1e-9]
        for pub in self.state_pubs:
            msg = JointState(name=JOINT, position=position, velocity=[0.0], effort=[0.0])
            msg.header.stamp = t
            pub.publish(msg)
        self.published_at = self.last_progress = time.monotonic()

    def on_command(self, i: int, msg: JointState) -> None:
        k = step_of(msg.header.stamp, self.dt_ns)
        if k != self.k or i in self.got:
            self.error = f"agent {i} sent a command of step {k} during step {self.k}"
            return
        self.got.add(i)
        if len(self.got) < self.n:
            return
        now = time.monotonic()
        self.step_s.append(now - self.published_at)
        if k == self.steps - 1:
            self.t_end = now
            self.cpu.stop()
            self.done = True
        else:
            self.publish(k + 1)

    def over(self) -> bool:
        """The run is over: the last step done, or failed."""
        return self.done or self.error is not None

    def result(self) -> dict:
        """What it writes to its result file: error, step times and CPU."""
        return {
            "error": self.error,
            "t0": self.t0,
            "t_end": self.t_end,
            "step_s": self.step_s,
            "cpu_s": self.cpu.seconds,
        }


def spin_until(executor: EventsExecutor, over) -> None:
    """Spin in slices until `over()`: the only way this wheel's EventsExecutor ends a spin."""
    while not over():
        executor.spin_once(timeout_sec=SPIN_SLICE_S)


def summary(n: int, layout: str, steps: int, dt_ms: float, started: float, sim: dict, cpu_s: float) -> dict:
    """The run's figures from the sim's record.

    `started` is the floor's start on CLOCK_MONOTONIC, the same clock in every process of this
    machine.
    """
    run_s = sim["t_end"] - sim["t0"]
    step_ms = [s * 1e3 for s in sim["step_s"]]
    return {
        "n": n,
        "layout": layout,
        "steps": steps,
        "dt_ms": dt_ms,
        "run_s": run_s,
        "steps_per_s": steps / run_s,
        "step_ms_p50": percentile(step_ms, 50),
        "step_ms_p99": percentile(step_ms, 99),
        "cpu_s": cpu_s,
        "startup_s": sim["t0"] - started,
    }


def make_node(role: str, args: argparse.Namespace) -> FloorSim | FloorAgent:
    """The node of `role`, "sim" or an agent's index, the same in either layout."""
    dt_ns = round(args.dt_ms * 1e6)
    if role == "sim":
        return FloorSim(args.n, args.steps, dt_ns)
    return FloorAgent(int(role), args.n, args.steps, dt_ns)


def run_child(args: argparse.Namespace) -> int:
    """One node of the process layout: spin until its part is done, write its result file, flush.

    SIGTERM keeps its default action, so the parent ends it at once. SIGINT, which a Ctrl-C sends to
    the whole process group, is left to the parent, which then ends every child.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = make_node(args.node, args)
        executor = EventsExecutor()
        executor.add_node(node)
        spin_until(executor, node.over)
        result = node.result()
        Path(args.result).write_text(json.dumps(result))
        for publisher in node.publishers:
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        if result.get("error"):
            print(f"floor: sim: error: {result['error']}", file=sys.stderr)
            return 1
        return 0
    finally:
        rclpy.try_shutdown()


_PR_SET_PDEATHSIG = 1


def _end_with_parent() -> None:
    """In the child before exec: SIGKILL when the floor dies, even by SIGKILL, so none is orphaned."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


def start_child(role: str, args: argparse.Namespace, result: Path) -> subprocess.Popen:
    """Start the process of node `role`, writing its result to `result`."""
    command = [
        sys.executable,
        "-m",
        "sync_bench.floor",
        "--n",
        str(args.n),
        "--steps",
        str(args.steps),
        "--layout",
        "process",
        "--dt-ms",
        repr(args.dt_ms),
        "--node",
        role,
        "--result",
        str(result),
    ]
    return subprocess.Popen(command, preexec_fn=_end_with_parent)


def stop_children(procs: list[subprocess.Popen]) -> None:
    """End every child still running by its PID: SIGTERM, SIGKILL after a grace; reap them all."""
    for proc in procs:
        if proc.poll() is None:
            proc.terminate()
    deadline = time.monotonic() + STOP_GRACE_S
    for proc in procs:
        try:
            proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def wait_children(procs: dict[str, subprocess.Popen]) -> None:
    """Wait for the sim to finish and the agents to exit on their own, at most EXIT_GRACE_S after it.

    An agent still running then has written its result, as rclpy's teardown can hang under load,
    and is ended by its PID. FloorError on the first child that fails.
    """
    sim_done_at = None
    while any(p.poll() is None for p in procs.values()):
        for role, proc in procs.items():
            code = proc.poll()
            if code:
                who = "the sim" if role == "sim" else f"agent {role}"
                how = f"was killed by signal {-code}" if code < 0 else f"exited {code} (its message is above)"
                raise FloorError(f"{who} {how}")
        if sim_done_at is None and procs["sim"].poll() == 0:
            sim_done_at = time.monotonic()
        if sim_done_at is not None and time.monotonic() - sim_done_at > EXIT_GRACE_S:
            return
        time.sleep(0.05)


def read_results(results: dict[str, Path]) -> dict[str, dict]:
    """Every child's result file; FloorError naming a child that wrote none."""
    found = {}
    for role, path in results.items():
        try:
            found[role] = json.loads(path.read_text())
        except (OSError, ValueError):
            raise FloorError(f"{'the sim' if role == 'sim' else f'agent {role}'} wrote no result") from None
    return found


def run_process(args: argparse.Namespace, started: float) -> dict:
    """n + 1 processes, one per node; every child is ended by its PID before this returns."""
    roles = ["sim"] + [str(i) for i in range(1, args.n + 1)]
    with tempfile.TemporaryDirectory(prefix="floor-") as tmp:
        results = {role: Path(tmp) / f"{role}.json" for role in roles}
        procs: dict[str, subprocess.Popen] = {}
        try:
            for role in roles:
                procs[role] = start_child(role, args, results[role])
            wait_children(procs)
        finally:
            stop_children(list(procs.values()))
        found = read_results(results)
    cpu_s = sum(r["cpu_s"] for r in found.values())
    return summary(args.n, "process", args.steps, args.dt_ms, started, found["sim"], cpu_s)


def run_composed(args: argparse.Namespace, started: float) -> dict:
    """Every node in this process on one EventsExecutor; its CPU while stepping is the sim's window.

    SIGINT and SIGTERM are noted and end the spin loop, not raised inside a node's callback.
    """
    signals: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda s, _frame: signals.append(s))
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    try:
        sim = make_node("sim", args)
        nodes = [sim] + [make_node(str(i), args) for i in range(1, args.n + 1)]
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        spin_until(executor, lambda: sim.over() or bool(signals))
        if signals:
            raise SystemExit(128 + signals[0])
        if sim.error:
            raise FloorError(f"sim: {sim.error}")
        found = sim.result()
        executor.shutdown(timeout_sec=1.0)
        for node in nodes:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return summary(args.n, "composed", args.steps, args.dt_ms, started, found, found["cpu_s"])


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The options, checked before anything starts, ROS_DOMAIN_ID included: one error line, exit 2."""
    parser = argparse.ArgumentParser(
        prog="python -m sync_bench.floor",
        description=__doc__.split("\n\n")[0],
        epilog=f"Needs ROS_DOMAIN_ID (an integer in {DOMAIN.range()}) set to a domain no other graph uses.",
    )
    add_option(parser, RING_SIZE, "--n", metavar="N")
    add_option(parser, STEPS, "--steps", metavar="K")
    parser.add_argument(
        "--layout",
        choices=LAYOUTS,
        required=True,
        help="process: one OS process per node; composed: every node in one process",
    )
    add_option(parser, DT_MS, "--dt-ms", metavar="MS")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the summary line")
    parser.add_argument("--node", help=argparse.SUPPRESS)  # a child of the process layout: sim or an agent index
    parser.add_argument("--result", help=argparse.SUPPRESS)  # where that child writes its figures
    args = parser.parse_args(argv)
    domain = os.environ.get("ROS_DOMAIN_ID")
    if domain is None:
        parser.error(f"ROS_DOMAIN_ID is not set: the floor needs a domain ({DOMAIN.range()}) no other graph uses")
    try:
        DOMAIN.read_text(domain, "ROS_DOMAIN_ID")
    except ValueError as err:
        parser.error(str(err))
    return args


def main(argv: list[str] | None = None) -> int:
    started = time.monotonic()
    args = parse_args(argv)
    os.environ.update(discovery_env(os.environ, None))
    if args.node is not None:
        return run_child(args)
    try:
        if args.layout == "process":
            for signum in (signal.SIGINT, signal.SIGTERM):
                signal.signal(signum, lambda s, _frame: sys.exit(128 + s))
            result = run_process(args, started)
        else:
            result = run_composed(args, started)
    except FloorError as err:
        print(f"floor: error: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"floor: {result['n']} agents, {result['layout']}: {result['steps']} steps in {result['run_s']:.2f} s "
            f"({result['steps_per_s']:.0f} steps/s); step p50 {result['step_ms_p50']:.3f} ms, "
            f"p99 {result['step_ms_p99']:.3f} ms; CPU {result['cpu_s']:.2f} s; "
            f"start-up {result['startup_s']:.2f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
