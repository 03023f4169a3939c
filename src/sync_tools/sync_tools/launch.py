"""The launcher: validate a scenario, start every node as its own process, wait, stop cleanly.

    python -m sync_tools.launch SCENARIO [--check] [--record DIR [--topics PATTERN ...]] [--set key=value]...
                                [--mode lockstep|realtime] [--layout process|composed|grouped[:K]]
                                [--domain ID|auto] [--discovery localhost|subnet] [--run-dir DIR]
                                [--realtime-priority N] [--exec-prefix NODE=COMMAND]...
    python -m sync_tools.launch --list | --format

The scenario is validated before any process starts: one error line naming the bad field, exit 2.
Then it is checked (`check`): the conditions of the law's theorem, the sampled loop's stability and
the in-process run with the run-time watch. A scenario outside its guarantees is refused, exit 2
with the violations named, unless its `allow_unproven` lets them stand (true, or a list such as
[Theorem 3.2]); it then runs and the planner reports DEGRADED. `--check` prints the whole check
with the margins and exits without starting anything: 0 inside the guarantees, 1 outside.

The run takes its ROS domain (`domain`: checked, locked, refused where a graph is live) and gives
itself an identity and a command key (`sync_control.ros.identity`). The scenario as given, the run
spec every node reads its part of (RUN_SPEC_FILE), the ROS 2 parameter file and the key go to the
run directory: `.<bag>.run/` beside the bag with --record, else runs/<name>-<time>/. With
--record the recorder starts first and subscribes to every topic of the graph up front, so nothing
is missed; the run fails if the recorder dies or freezes. The run ends when the sim finishes.
SIGINT or SIGTERM stops every node, and the recorder last, with SIGINT, so the bag is closed. The
exit code is 0 only if every node exited 0; a failed run names the process that failed first. A
run that ended but outside its guarantees (`degraded_reasons`) ends `degraded`, exit DEGRADED_EXIT.
How the run ended goes to outcome.yaml and into the bag.
"""

from __future__ import annotations

import argparse
import ctypes
import fnmatch
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from sync_control.core.fields import Field
from sync_control.core.specs import thaw
from sync_control.core.topology import AGENT_INDEX
from sync_control.ros.identity import new_run_id, write_secret
from sync_control.ros.memory import LOCK_MEMORY_ENV
from sync_control.ros.names import (
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    FORMATION_MARKERS_TOPIC,
    FORMATION_TOPIC,
    PLANNER_NODE,
    RING_TOPIC,
    SCENARIO_TOPIC,
    SIM_NODE,
    command_topic,
    controller_node,
    desired_topic,
    odom_topic,
    robot_description_topic,
    state_topic,
    status_topic,
    sync_error_topic,
    true_state_topic,
)
from sync_control.ros.params import parameter_file_text

from . import check, scheduling
from .bag.metadata import METADATA_FILE, RECORDING_KEY, update_custom_data
from .bag.reader import reindex
from .catalog import scenario_lines
from .domain import DISCOVERY_RANGES, DOMAIN, DomainError, claim, discovery_env, parse_domain
from .options import add_option
from .rundir import (
    ABANDONED_FILE,
    CHECK_FILE,
    RUN_SPEC_FILE,
    SECRET_FILE,
    STATUS_DIR,
    abandoned,
    final_statuses,
    recorded_run_dir,
    write_outcome,
)
from .scenario import HOSTINGS, LAYOUT_FIELDS, SCHEDULING_FIELDS, RunSpec, ScenarioError, load
from .schema import describe

STOP_GRACE_S = 5.0
EXIT_GRACE_PER_AGENT_S = 1.0  # each process's teardown takes about 0.5-1 s of CPU; 2 cores share them


IDENTITY_TYPES = {
    "sensor_msgs/msg/JointState",
    "sync_msgs/msg/SyncError",
    "sync_msgs/msg/DesiredState",
    "sync_msgs/msg/NodeStatus",
    "sync_msgs/msg/RingStatus",
    "diagnostic_msgs/msg/DiagnosticArray",
}  # header.frame_id = run id


def graph_topics(s: RunSpec) -> list[dict]:
    """Every topic of the scenario's graph with its type: what --record records.

    `identity` marks those whose messages carry the run's identity (`sync_control.ros.identity`).
    """
    n = s.n
    topics = [
        {"name": CLOCK_TOPIC, "type": "rosgraph_msgs/msg/Clock"},
        {"name": RING_TOPIC, "type": "sync_msgs/msg/RingStatus"},
        {"name": SCENARIO_TOPIC, "type": "std_msgs/msg/String"},
    ]
    for node in [SIM_NODE, PLANNER_NODE] + [controller_node(i) for i in range(1, n + 1)]:
        topics.append({"name": status_topic(node), "type": "sync_msgs/msg/NodeStatus"})
    for i in range(1, n + 1):
        topics += [
            {"name": state_topic(i), "type": "sensor_msgs/msg/JointState"},
            {"name": command_topic(i), "type": "sensor_msgs/msg/JointState"},
            {"name": desired_topic(i), "type": "sync_msgs/msg/DesiredState"},
            {"name": sync_error_topic(i), "type": "sync_msgs/msg/SyncError"},
        ]
    topics += [
        {"name": robot_description_topic(i), "type": "std_msgs/msg/String"}
        for i, agent in enumerate(s.agents, start=1)
        if agent.robot_description is not None
    ]
    topics += [
        {"name": odom_topic(i), "type": "nav_msgs/msg/Odometry"}
        for i, plant in enumerate(s.sim.plants, start=1)
        if plant.kind == "mobile"
    ]
    topics += [
        {"name": true_state_topic(i), "type": "sensor_msgs/msg/JointState"}
        for i, sensor in enumerate(s.sim.sensors, start=1)
        if sensor is not None
    ]
    if s.mode == "realtime":
        topics.append({"name": DIAGNOSTICS_TOPIC, "type": "diagnostic_msgs/msg/DiagnosticArray"})
    if s.planner.plan.get("kind") == "formation":
        topics += [
            {"name": FORMATION_TOPIC, "type": "sync_msgs/msg/FormationShape"},
            {"name": FORMATION_MARKERS_TOPIC, "type": "visualization_msgs/msg/MarkerArray"},
        ]
    return [{**t, "identity": t["type"] in IDENTITY_TYPES} for t in topics]


def select_topics(topics: list[dict], patterns: list[str] | None) -> list[dict]:
    """The topics whose name matches one of the fnmatch `patterns`, all of them for None."""
    if patterns is None:
        return topics
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(t["name"], pattern) for t in topics):
            raise ValueError(
                f"--topics {pattern!r}: matches no topic of this graph; topics: " + ", ".join(t["name"] for t in topics)
            )
    return [t for t in topics if any(fnmatch.fnmatchcase(t["name"], p) for p in patterns)]


def node_parameters(s: RunSpec, run_dir: Path, run_id: str, recording: bool) -> dict:
    """The ROS 2 parameter file content: one section per node, keyed by its full name.

    Each node finds its part of the run in the run spec; agents also get their ring index, and the
    sim and the agents the run's command key.
    """
    common = {"expect_recorder": recording, "spec_file": str(run_dir / RUN_SPEC_FILE), "run_id": run_id}
    keyed = {**common, "secret_file": str(run_dir / SECRET_FILE)}
    params = {
        SIM_NODE: keyed,
        PLANNER_NODE: {**common, "use_sim_time": True, "abandoned_file": str(run_dir / ABANDONED_FILE)},
    }
    for i in range(1, s.n + 1):
        params[controller_node(i)] = {**keyed, "index": i}
    status = run_dir / STATUS_DIR
    return {
        name: {"ros__parameters": {**p, "status_file": str(status / f"{name.strip('/').replace('/', '.')}.yaml")}}
        for name, p in params.items()
    }


NODE_MODULES = {SIM_NODE: "sync_sim.nodes.sim", PLANNER_NODE: "sync_control.nodes.planner"}
AGENT_MODULE = "sync_control.nodes.agent"


def parse_layout(text: str) -> list[str]:
    """--layout process | composed | grouped[:K] as the scenario overrides it sets.

    K is checked as the scenario's layout.group_size.
    """
    hosting, _, size = text.partition(":")
    if hosting not in HOSTINGS or (size and hosting != "grouped"):
        raise ValueError(f"--layout {text!r}: expected process, composed, grouped or grouped:K")
    group = [f"layout.group_size={LAYOUT_FIELDS['group_size'].read_text(size, '--layout grouped:K')}"] if size else []
    return [f"layout.hosting={hosting}", *group]


def hosts(s: RunSpec, cores: int) -> dict[str, list[str]]:
    """The processes of the run's layout in start order, agents, planner, sim, with their nodes' full names.

    Layout process: one process per node. Grouped: agents in groups of `layout.group_size`, by
    default n / cores rounded up, one group per core, beside a process each for the planner and the
    sim. Composed: every node in one process, "graph".
    """
    agents = [controller_node(i) for i in range(1, s.n + 1)]
    if s.layout.hosting == "composed":
        return {"graph": agents + [PLANNER_NODE, SIM_NODE]}
    if s.layout.hosting == "grouped":
        size = s.layout.group_size or -(-s.n // cores)
        groups = {
            f"agents {i + 1}-{min(i + size, s.n)}" if size > 1 else agents[i]: agents[i : i + size]
            for i in range(0, s.n, size)
        }
    else:
        groups = {name: [name] for name in agents}
    return {**groups, PLANNER_NODE: [PLANNER_NODE], SIM_NODE: [SIM_NODE]}


def host_command(nodes: list[str], params_file: Path) -> list[str]:
    """The command of a process hosting `nodes`: a node's own module for one, the container for several."""
    if len(nodes) > 1:
        return [sys.executable, "-m", "sync_tools.container", "--params-file", str(params_file), *nodes]
    name = nodes[0]
    namespace, _, base = name.rpartition("/")
    return _node_command(NODE_MODULES.get(name, AGENT_MODULE), namespace or "/", base, params_file)


def _node_command(module: str, namespace: str, name: str, params_file: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        module,
        "--ros-args",
        "-r",
        f"__ns:={namespace}",
        "-r",
        f"__node:={name}",
        "--params-file",
        str(params_file),
    ]


_PR_SET_PDEATHSIG = 1  # prctl(2): the signal a child gets when its parent dies


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL.

    So no node or recorder outlives it; SIGTERM closes a bag and ends a node cleanly.
    """
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _child(command: list[str], env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(command, env=env, preexec_fn=_die_with_parent)


def stop_process(proc: subprocess.Popen, first=signal.SIGINT) -> int:
    """End a child by its PID: `first`, then SIGTERM, then SIGKILL, each with a grace period."""
    return stop_processes([proc], first)[0]


def stop_processes(procs: list[subprocess.Popen], first=signal.SIGINT) -> list[int]:
    """End children by their PIDs, all at once; their exit codes.

    `first` goes to every one still running, then SIGTERM, then SIGKILL to those left, each round
    with one grace period.
    """
    for sig in (first, signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in procs if p.poll() is None]
        if not alive:
            break
        for p in alive:
            p.send_signal(sig)
            p.send_signal(signal.SIGCONT)  # a frozen (SIGSTOPped) child takes its signal at once
        deadline = time.monotonic() + STOP_GRACE_S
        for p in alive:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                continue
    return [p.wait() for p in procs]


# Beyond the silence rule's time: the planner's decision and its record. The rule counts sim time,
# which on a busy host runs behind the wall clock the launcher waits in.
ABANDON_GRACE_S = 5.0
DEGRADED_SHARE = 0.25
"""A node that ran on data older than the delay the start check found stable for more than this
share of its steps (the sim its commands, an agent its neighbours' signals) ends the run degraded."""
DEGRADED_EXIT = 3
REALTIME_PRIORITY = Field(
    "run the sim's process under SCHED_FIFO at this priority and the controllers' one below, memory locked "
    "(the scenario's scheduling section; refused where this user may not)",
    "integer",
    "",
    SCHEDULING_FIELDS["priority"].low,
    SCHEDULING_FIELDS["priority"].high,
)
SCENARIOS_DIR = Path(os.environ.get("SYNC_ROOT", ".")) / "scenarios"
# A process costs memory and CPU to start and discover the others, and a lockstep step wakes every
# process three times: the limit is on processes, which the grouped and composed layouts reduce.
MAX_PROCESSES_PER_CORE = 12
MAX_AGENTS = AGENT_INDEX.high


def check_machine(s: RunSpec, cores: int) -> None:
    """Refuse a graph this machine cannot run in the scenario's layout."""
    if s.n > MAX_AGENTS:
        raise ScenarioError(f"agents: {s.n} agents; at most {MAX_AGENTS}")
    processes = len(hosts(s, cores))
    limit = MAX_PROCESSES_PER_CORE * cores
    if processes > limit + 2:
        raise ScenarioError(
            f"agents: {s.n} agents in layout {s.layout.hosting} need {processes} processes; this "
            f"machine ({cores} cores) runs at most {limit + 2} ({MAX_PROCESSES_PER_CORE} agents' "
            "processes per core, and the planner's and the sim's): use --layout grouped or composed"
        )


FROZEN_S = 1.0  # a child stopped (SIGSTOP) this long is frozen: the recorder then fails the run
FAILED_GRACE_S = 2.0  # after a failure, the others' time to exit on the sim's FAILED before they are stopped


def is_stopped(pid: int) -> bool:
    """True when the process is stopped, by SIGSTOP (state T) or traced (t), from /proc/<pid>/stat."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] in ("T", "t")
    except (OSError, IndexError):
        return False


def describe_exit(code: int) -> str:
    """'exited 1', or 'was killed by SIGKILL' for a negative return code."""
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited {code}"


class Launch:
    """One run: its run directory, its processes, and how it ended.

    The processes are the layout's (`hosts`) and the recorder. `exits` records, in the order the
    launcher saw them, every node whose process ended on its own before the launcher stopped the
    rest; the first one that failed is the run's cause. A node's exit code is its process's, or, for
    a process hosting several, the code in its final status.
    """

    def __init__(
        self,
        spec: RunSpec,
        run_dir: Path,
        bag_dir: Path | None,
        record_topics: list[dict] | None = None,
        prefixes: list[tuple[str, list[str]]] = (),
        cores: int | None = None,
        launched: float | None = None,
        check_s: float = 0.0,
    ):
        self.spec = spec
        self.hosts = hosts(spec, cores or os.cpu_count() or 1)
        self.prefixes = list(prefixes)
        self.run_dir = run_dir
        self.bag_dir = bag_dir
        self.run_id = new_run_id()
        self.record_topics = graph_topics(spec) if record_topics is None else record_topics
        self.procs: dict[str, subprocess.Popen] = {}
        self.abandoned_codes: dict[str, int] = {}
        self.exits: list[tuple[str, int, float]] = []  # (node or recorder, code, seconds since the start)
        self.started = time.monotonic()
        self.launched = self.started if launched is None else launched  # launch.sh's start (time.monotonic)
        self.check_s = check_s  # the start check's seconds
        self.interrupted = False
        self.recorder_lost: int | None = None
        self.frozen: dict[str, float] = {}  # process -> seconds since the start it is stopped from, while it is
        self._stopped_since: dict[str, float] = {}

    def prepare(self) -> Path:
        """Write the run directory: scenario, run spec, command key, parameter file; its path."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / STATUS_DIR).mkdir(exist_ok=True)
        (self.run_dir / "scenario.yaml").write_text(yaml.safe_dump(thaw(self.spec.scenario), sort_keys=False))
        self.spec.write(self.run_dir / RUN_SPEC_FILE)
        (self.run_dir / SECRET_FILE).unlink(missing_ok=True)
        write_secret(self.run_dir / SECRET_FILE)
        params_file = self.run_dir / "params.yaml"
        params_file.write_text(
            parameter_file_text(node_parameters(self.spec, self.run_dir, self.run_id, self.bag_dir is not None))
        )
        return params_file

    def start_recorder(self) -> None:
        """Start the recorder and wait until it has subscribed to every topic of the graph."""
        topics_file = self.run_dir / "topics.yaml"
        every = graph_topics(self.spec)
        topics_file.write_text(yaml.safe_dump(every))
        # Every node waits for the recorder on each of its publishers, so the recorder subscribes
        # to all of them and only leaves the unselected ones out of the bag.
        unselected = [t["name"] for t in every if t not in self.record_topics]
        ready = self.run_dir / "recorder.ready"
        ready.unlink(missing_ok=True)
        self.procs["recorder"] = self._start(
            "recorder",
            [
                sys.executable,
                "-m",
                "sync_tools.bag.recorder",
                "-o",
                str(self.bag_dir),
                "--topics-file",
                str(topics_file),
                "--ready-file",
                str(ready),
                "--run-id",
                self.run_id,
            ]
            + (["--match-only", *unselected] if unselected else []),
        )
        deadline = time.monotonic() + 30.0
        while not ready.exists():
            if self.procs["recorder"].poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the recorder did not start")
            time.sleep(0.02)

    def _start(self, name: str, command: list[str]) -> subprocess.Popen:
        """Start process `name`: a node's full name, a group's, or "recorder".

        It starts behind the first --exec-prefix whose pattern matches it or one of the nodes it
        hosts; one that hosts the sim or controllers under the scenario's realtime scheduling.
        """
        names = [name, *self.hosts.get(name, ())]
        prefix = next(
            (words for pattern, words in self.prefixes if any(fnmatch.fnmatchcase(n, pattern) for n in names)), []
        )
        rt = self.spec.scheduling
        loop = {SIM_NODE} | {controller_node(i) for i in range(1, self.spec.n + 1)}
        scheduled = rt.realtime and any(n in loop for n in names)
        if not scheduled:
            return _child(prefix + command)
        proc = _child(prefix + command, {**os.environ, LOCK_MEMORY_ENV: "1"} if rt.lock_memory else None)
        scheduling.schedule(proc.pid, rt, SIM_NODE in names)
        return proc

    def start_nodes(self, params_file: Path) -> None:
        """Start the layout's processes in order."""
        for name, nodes in self.hosts.items():
            self.procs[name] = self._start(name, host_command(nodes, params_file))

    def node_codes(self, process: str, code: int) -> dict[str, int]:
        """The exit code of each node of an ended process.

        That is the process's, or for one hosting several and not killed, each node's own from its
        final status. A process whose every node had finished with exit code 0 but that did not end
        cleanly is done: its work was complete.
        """
        nodes = self.hosts[process]
        statuses = {s["node"]: s for s in final_statuses(self.run_dir)} if code else {}
        if code and all(statuses.get(name, {}).get("exit_code") == 0 for name in nodes):
            print(
                f"launch: {process} had finished but {describe_exit(code)} in its teardown; counted as done",
                file=sys.stderr,
            )
            return {name: 0 for name in nodes}
        if len(nodes) == 1 or code < 0:
            return {name: code for name in nodes}
        return {name: statuses[name]["exit_code"] if name in statuses else code for name in nodes}

    def _exited(self, name: str, code: int) -> None:
        self.exits.append((name, code, time.monotonic() - self.started))

    def _watch_frozen(self, now: float, at_least: float = FROZEN_S) -> None:
        """Note every child stopped for `at_least` s; a frozen node starves the ones waiting on it.

        A child is frozen only while it is: one that continues (SIGCONT) is no longer named.
        """
        for name, proc in self.procs.items():
            if proc.poll() is None and is_stopped(proc.pid):
                since = self._stopped_since.setdefault(name, now)
                if now - since >= at_least and name not in self.frozen:
                    self.frozen[name] = since - self.started
                    print(
                        f"launch: {name} is frozen (stopped, e.g. by SIGSTOP) since {since - self.started:.1f} s",
                        file=sys.stderr,
                    )
            else:
                self._stopped_since.pop(name, None)
                if name in self.frozen and proc.poll() is None:
                    since = self.frozen.pop(name)
                    print(
                        f"launch: {name} runs again at {now - self.started:.1f} s (frozen from {since:.1f} s)",
                        file=sys.stderr,
                    )

    def wait(self) -> dict[str, int]:
        """Wait for the sim, whose end is the run's, then every other node; every node's exit code.

        The other nodes exit on the sim's DONE. An agent that exits early ends the run, unless the
        planner had abandoned it (Ch.8): its code is then in `self.abandoned_codes`, and the run goes
        on without it. If the recorder ends, the run fails at once, as its bag would be cut short.
        """
        procs = {k: p for k, p in self.procs.items() if k != "recorder"}
        recorder = self.procs.get("recorder")
        agents = {controller_node(i) for i in range(1, self.spec.n + 1)}
        # A realtime planner abandons a silent agent after silence_s of sim time: so long, an agent's exit may wait.
        silence = self.spec.planner.supervision.silence_s if self.spec.planner.supervised else None
        grace = None if silence is None else silence + ABANDON_GRACE_S
        codes: dict[str, int] = {}
        exited: dict[str, float] = {}
        ended: set[str] = set()
        while len(ended) < len(procs) and not self.interrupted:
            now = time.monotonic()
            for name, proc in procs.items():
                if name not in ended and proc.poll() is not None:
                    ended.add(name)
                    for node, code in self.node_codes(name, proc.returncode).items():
                        codes[node] = code
                        exited[node] = now
                        self._exited(node, code)
            self._watch_frozen(now)
            if recorder is not None and recorder.poll() is not None:
                self.recorder_lost = recorder.returncode
                self._exited("recorder", recorder.returncode)
                break
            if "recorder" in self.frozen:
                break
            left = {name for name, code in codes.items() if code}
            out = {controller_node(a["agent"]) for a in abandoned(self.run_dir) if a.get("readmitted_at") is None}
            gone = out & left if left else set()
            for name in gone:
                self.abandoned_codes[name] = codes.pop(name)
                print(
                    f"launch: {name} exited {self.abandoned_codes[name]} after the planner abandoned it; "
                    "the run goes on without it",
                    file=sys.stderr,
                )
            pending = {
                name for name in left - gone if name in agents and grace is not None and now - exited[name] < grace
            }
            if SIM_NODE in codes or any(code for name, code in codes.items() if name not in pending):
                break
            time.sleep(0.05)
        self._watch_frozen(time.monotonic(), at_least=0.0)  # a node found stopped now is the likely cause
        # After the run every node exits on its own: 23 processes leaving together on 2 cores take their
        # time. Interrupted, or with the recorder gone, the nodes are stopped at once.
        at_once = self.interrupted or self.recorder_lost is not None or "recorder" in self.frozen
        # A node that failed by itself (exit 1) published FAILED, which the others follow; one that was
        # killed published nothing, so nobody would end on their own.
        if any(code < 0 for code in codes.values()):
            at_once = True
        failed = any(codes.values())
        grace = 0.0 if at_once else FAILED_GRACE_S if failed else STOP_GRACE_S + EXIT_GRACE_PER_AGENT_S * self.spec.n
        deadline = time.monotonic() + grace
        left = []
        for name, proc in procs.items():
            if name not in ended:
                try:
                    code = proc.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    left.append(name)
                    continue
                for node, node_code in self.node_codes(name, code).items():
                    codes[node] = node_code
                    self._exited(node, node_code)
        for name, code in zip(left, stop_processes([procs[name] for name in left])):
            codes.update(self.node_codes(name, code))
        return codes

    def stop_all(self) -> None:
        """Stop every process, the recorder last, and delete the command key."""
        stop_processes([proc for name, proc in self.procs.items() if name != "recorder"])
        if "recorder" in self.procs:
            stop_process(self.procs["recorder"])
        (self.run_dir / SECRET_FILE).unlink(missing_ok=True)

    def failure(self, codes: dict[str, int]) -> str | None:
        """Why the run failed, naming first the process that failed first; None if none did."""
        statuses = {s["node"]: s for s in final_statuses(self.run_dir)}
        if self.recorder_lost is not None:
            return (
                f"the recorder {describe_exit(self.recorder_lost)} "
                f"{self.exits[-1][2]:.1f} s after the start: the bag {self.bag_dir} is cut short there"
            )
        if "recorder" in self.frozen:
            return (
                f"the recorder was frozen (stopped) from {self.frozen['recorder']:.1f} s: the bag {self.bag_dir} "
                "misses what it did not take in"
            )
        if any(codes.values()) and self.frozen:
            name, since = min(self.frozen.items(), key=lambda f: f[1])
            return (
                f"{name} was frozen (stopped, e.g. by SIGSTOP) from {since:.1f} s, first; the nodes waiting on "
                f"it then failed ({self.failure_after_frozen(codes, statuses)})"
            )
        first = self.first_failure(codes, statuses)
        if first is None:
            return None
        name, code = first
        status = statuses.get(name)
        cause = (
            f": {status['detail']}"
            if status and status.get("detail")
            else ""
            if code < 0
            else " with no final status (it crashed: its log is above)"
        )
        on_their_own = {n for n, _c, _t in self.exits}
        others = sorted(n for n, c in codes.items() if c and n != name and n in on_their_own)
        return f"{name} {describe_exit(code)} first{cause}" + (f"; then {', '.join(others)} exited" if others else "")

    def first_failure(self, codes: dict[str, int], statuses: dict) -> tuple[str, int] | None:
        """The process that failed first, with its code; None if every code is 0.

        That is the first one seen killed, since it could not say why; else the first that failed for
        its own reason, its final status passing on no other's failure or a signal; else the first
        to exit non-zero.
        """
        killed = next(((name, code) for name, code, _t in self.exits if code < 0 and name in codes), None)
        if killed is not None:
            return killed
        own = sorted(
            (
                name
                for name, s in statuses.items()
                if s["state"] == "FAILED"
                and name in codes
                and " failed: " not in s["detail"]
                and not s["detail"].startswith("stopped by")
            ),
            key=lambda name: next((t for n, _c, t in self.exits if n == name), float("inf")),
        )
        if own:
            return own[0], codes[own[0]]
        first = next(((name, code) for name, code, _t in self.exits if code and name in codes), None)
        if first is not None:
            return first
        failed = sorted(name for name, code in codes.items() if code)
        return (failed[0], codes[failed[0]]) if failed else None

    def failure_after_frozen(self, codes: dict[str, int], statuses: dict) -> str:
        """What failed after a node froze: the first failure, or "stopped by the launcher"."""
        first = self.first_failure(codes, statuses)
        if first is None:
            return "stopped by the launcher"
        detail = statuses.get(first[0], {}).get("detail")
        return f"{first[0]} {describe_exit(first[1])}" + (f": {detail}" if detail else "")

    def outcome(self, codes: dict[str, int], domain: int) -> dict:
        """How the run ended, for outcome.yaml and the bag's metadata: done, degraded, failed or interrupted."""
        reason = self.failure(codes)
        state = "interrupted" if self.interrupted else "failed" if reason else "done"
        statuses = {s["node"]: s for s in final_statuses(self.run_dir)}
        degraded = degraded_reasons(statuses) if state == "done" else []
        state = "degraded" if degraded else state
        nodes = {}
        for name in sorted(codes | self.abandoned_codes):
            code = codes.get(name, self.abandoned_codes.get(name))
            status = statuses.get(name, {})
            nodes[name] = {
                "exit_code": code,
                "state": status.get("state", "none"),
                "detail": status.get("detail", ""),
                "dropped": status.get("dropped", {}),
            }
        recording = (
            "none"
            if self.bag_dir is None
            else "complete"
            if self.recorder_lost is None and state in ("done", "degraded")
            else f"cut short: the run {state}" + (f" ({reason})" if reason else "")
        )
        sim = statuses.get(SIM_NODE, {})
        return {
            "outcome": state,
            "reason": reason or "",
            **({"degraded": degraded} if degraded else {}),
            "run_id": self.run_id,
            "domain": domain,
            "recording": recording,
            "layout": self.spec.layout.hosting,
            "processes": len(self.hosts),
            "nodes": nodes,
            "timing": self.timing(statuses),
            **({"deadlines": sim["deadlines"]} if "deadlines" in sim else {}),
        }

    def timing(self, statuses: dict) -> dict:
        """How long the run took, for outcome.yaml.

        The start check, launch.sh to the sim's step 0, step 0 to the last step, its rate and step
        times as the sim saw them, the CPU of the node processes while they stepped, and the plants'
        share of the run (`SimNode.final_report`).
        """
        out = {"check_s": self.check_s}
        sim = statuses.get(SIM_NODE, {}).get("timing")
        if not sim:
            return out
        out.update(
            first_step_s=sim["first_step_monotonic_s"] - self.launched,
            run_s=sim["run_s"],
            steps=sim["steps"],
            steps_per_s=sim["steps"] / sim["run_s"] if sim["run_s"] > 0 else 0.0,
            sim_share=sim["plant_s"] / sim["run_s"] if sim["run_s"] > 0 else 0.0,
        )
        out.update({k: sim[k] for k in ("step_ms_p50", "step_ms_p99") if k in sim})
        cpu: dict[int, tuple[float, float]] = {}  # pid -> (CPU s when its first node ran, at its last exit)
        for status in statuses.values():
            if status.get("cpu_s_running") is not None:
                first, last = cpu.get(status["pid"], (status["cpu_s_running"], status["cpu_s"]))
                cpu[status["pid"]] = (min(first, status["cpu_s_running"]), max(last, status["cpu_s"]))
        out["cpu_s"] = sum(last - first for first, last in cpu.values())
        return out


def degraded_reasons(statuses: dict[str, dict]) -> list[str]:
    """Why a run that ended was outside its guarantees, from its nodes' final statuses; [] if it was not.

    A node noted that it left them (the planner, after a live change the ring check refuses), or
    ran on data older than the checked delay for more than DEGRADED_SHARE of its steps.
    """
    reasons = []
    for name, status in sorted(statuses.items()):
        for left in status.get("outside_guarantees") or ():
            reasons.append(f"{name}: outside its guarantees {left['reason']} (from t = {left['t_s']:.3f} s)")
        share = (status.get("deadlines") or {}).get("missed_fraction")
        if share is not None and share > DEGRADED_SHARE:
            reasons.append(
                f"{name}: {share:.0%} of the data it ran on older than the delay the start check found stable "
                f"(more than {DEGRADED_SHARE:.0%})"
            )
    return reasons


def _record_outcome(launch: Launch, codes: dict[str, int], domain: int) -> dict:
    """Write how the run ended to the run directory and, for a recorded run, into the bag's metadata.

    A bag whose recorder was killed is reindexed first, so it has metadata.
    """
    outcome = launch.outcome(codes, domain)
    write_outcome(launch.run_dir, outcome)
    bag = launch.bag_dir
    if bag is not None and bag.is_dir() and any(bag.glob("*.mcap")):
        if launch.recorder_lost is not None or not (bag / METADATA_FILE).is_file():
            reindex(bag)
        update_custom_data(
            bag,
            {
                RECORDING_KEY: outcome["recording"],
                "sync_control.outcome": outcome["outcome"],
                "sync_control.reason": outcome["reason"] or "; ".join(outcome.get("degraded", ())),
                "sync_control.run_id": launch.run_id,
                "sync_control.nodes": json.dumps(outcome["nodes"], sort_keys=True),
            },
        )
    return outcome


def _parser() -> argparse.ArgumentParser:
    """The launcher's options."""
    parser = argparse.ArgumentParser(prog="launch.sh", description="Run a scenario as a ROS 2 node graph.")
    parser.add_argument("scenario", nargs="?", help="scenario YAML file")
    parser.add_argument("--list", action="store_true", help="list the shipped scenarios with their descriptions")
    parser.add_argument("--format", action="store_true", help="print the scenario format (every section and field)")
    parser.add_argument(
        "--check",
        action="store_true",
        help="print the theorem conditions, the sampled-loop margins and the in-process run's "
        "verdict, without running (exit 0 inside the guarantees, 1 outside)",
    )
    parser.add_argument("--record", metavar="DIR", help="record every topic to a rosbag2 MCAP directory DIR")
    parser.add_argument(
        "--topics",
        metavar="PATTERN",
        nargs="+",
        help="with --record: record only the graph topics matching these fnmatch patterns, "
        "e.g. '/agent_*/sync_error' (default: every topic)",
    )
    parser.add_argument("--mode", choices=("lockstep", "realtime"), help="override the scenario's mode")
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a scenario field, e.g. --set law.gains.alpha=1.0 (repeatable)",
    )
    parser.add_argument(
        "--domain",
        metavar="ID|auto",
        help=f"{DOMAIN.doc()}, or auto: a free one (default: ROS_DOMAIN_ID, else 0)",
    )
    parser.add_argument(
        "--exec-prefix",
        metavar="NODE=COMMAND",
        action="append",
        default=[],
        dest="prefixes",
        help="start the processes matching the fnmatch pattern NODE (a node's full name, e.g. "
        "'/agent_2/*', or recorder) behind COMMAND, e.g. 'ip netns exec host2' (test hosts in "
        "network namespaces); the first matching pattern wins (repeatable)",
    )
    parser.add_argument(
        "--layout",
        metavar="process|composed|grouped[:K]",
        help="how the nodes are hosted: one process per node (process, the default), K agents "
        f"per process (grouped; K {LAYOUT_FIELDS['group_size'].range()}, default n / cores), or every node "
        "in one process (composed); overrides the scenario's layout",
    )
    add_option(parser, REALTIME_PRIORITY, "--realtime-priority", metavar="N")
    parser.add_argument(
        "--run-dir",
        metavar="DIR",
        help="the run directory (default: runs/<name>-<time>, or .<bag>.run beside a --record bag)",
    )
    parser.add_argument(
        "--discovery",
        choices=DISCOVERY_RANGES,
        help="DDS discovery range of the nodes: localhost (the default, this host only) or subnet "
        "(a multi-host run; or give the peers in ROS_STATIC_PEERS)",
    )
    return parser


class Refused(Exception):
    """The launcher refuses before anything starts: one line on stderr, exit 2."""


def main(argv: list[str] | None = None) -> int:
    """launch.sh: the phases of a run, top to bottom (each refusal is one line and exit 2)."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.list:
        print("\n".join(scenario_lines(SCENARIOS_DIR)))
        return 0
    if args.format:
        print(describe())
        return 0
    if args.scenario is None:
        parser.error("the scenario file is required (launch.sh --list shows the shipped ones)")
    launched = time.monotonic()
    prefixes, overrides = _exec_prefixes(parser, args.prefixes), _overrides(parser, args)
    cores = os.cpu_count() or 1
    try:
        scenario, requested = _scenario(args, overrides, cores)
        checking = time.monotonic()
        prepared = check.prepare(scenario)
        report = check.evaluate(scenario, prepared.check)
        check_s = time.monotonic() - checking
        if args.check:
            return _print_check(scenario, prepared, report)
        violations = _allowed_violations(args.scenario, prepared, report)
        scenario = check.attach(scenario, prepared.check, report)
        bag_dir, record_topics = _recording(args, scenario)
        refused = scheduling.refusal(scenario.scheduling)
        if refused:
            raise Refused(refused)
        lock = _claim_domain(requested, scenario, args.discovery)
    except Refused as err:
        print(f"launch: error: {err}", file=sys.stderr)
        return 2
    launch = Launch(
        scenario, _run_dir(args, scenario, bag_dir), bag_dir, record_topics, prefixes, cores, launched, check_s
    )
    code, outcome = _run(launch, report, lock)
    if code is None:
        _print_summary(launch, outcome, violations)
    if code is None and outcome["outcome"] == "degraded":
        print(f"launch: degraded: {'; '.join(outcome['degraded'])}", file=sys.stderr)
        return DEGRADED_EXIT
    return code or 0


def _exec_prefixes(parser: argparse.ArgumentParser, given: list[str]) -> list[tuple[str, list[str]]]:
    """--exec-prefix NODE=COMMAND, each as (pattern, command words)."""
    prefixes = []
    for text in given:
        pattern, sep, command = text.partition("=")
        if not sep or not pattern or not shlex.split(command):
            parser.error(f"--exec-prefix {text!r}: expected NODE=COMMAND, e.g. '/agent_2/*=ip netns exec host2'")
        prefixes.append((pattern, shlex.split(command)))
    return prefixes


def _overrides(parser: argparse.ArgumentParser, args) -> list[str]:
    """The scenario overrides of --set, --mode, --realtime-priority and --layout, in that order."""
    overrides = list(args.overrides) + ([f"mode={args.mode}"] if args.mode else [])
    if args.realtime_priority is not None:
        overrides += ["scheduling.policy=fifo", f"scheduling.priority={args.realtime_priority}"]
    try:
        return overrides + (parse_layout(args.layout) if args.layout else [])
    except ValueError as err:
        parser.error(str(err))


def _scenario(args, overrides: list[str], cores: int) -> tuple[RunSpec, str]:
    """The scenario resolved, for a machine of `cores`, and the domain asked for (a number or auto)."""
    try:
        requested = args.domain if args.domain is not None else os.environ.get("ROS_DOMAIN_ID", "0")
        if requested != "auto":
            parse_domain(requested, "--domain" if args.domain is not None else "ROS_DOMAIN_ID")
        scenario = load(args.scenario, overrides)
        check_machine(scenario, cores)
    except (ScenarioError, DomainError) as err:
        raise Refused(str(err)) from None
    return scenario, requested


def _print_check(scenario: RunSpec, prepared, report) -> int:
    """--check: the whole check with the margins; 0 inside the guarantees, 1 outside."""
    print(
        f"check: {scenario.name} ({scenario.agents[0].law}, {scenario.n} agents, dt {scenario.dt * 1e3:g} ms, "
        f"{scenario.mode}; {len(prepared.check.points)} operating points over {check.horizon_steps(scenario)} "
        "steps)"
    )
    print("\n".join(report.lines() + ["margins:"] + [f"  {m}" for m in check.margins(scenario, prepared)]))
    return 0 if report.proven else 1


def _allowed_violations(path: str, prepared, report) -> list[str]:
    """The check's violations that allow_unproven lets stand (a warning); Refused if any other."""
    violations = report.violations()
    refused = [v for v in violations if not prepared.check.allowed(v)]
    if refused:
        raise Refused(
            f"{path}: outside its guarantees: "
            + "; ".join(refused)
            + " (launch.sh --check shows every condition and margin; allow_unproven runs it anyway)"
        )
    if violations:
        print("launch: warning: running unproven (allow_unproven): " + "; ".join(violations), file=sys.stderr)
    return violations


def _recording(args, scenario: RunSpec) -> tuple[Path | None, list[dict]]:
    """The bag directory of --record (None without) and the topics it records."""
    bag_dir = Path(args.record).resolve() if args.record else None
    if args.topics and bag_dir is None:
        raise Refused("--topics: only allowed with --record DIR")
    try:
        record_topics = select_topics(graph_topics(scenario), args.topics)
    except ValueError as err:
        raise Refused(str(err)) from None
    if bag_dir is not None and bag_dir.exists() and any(bag_dir.iterdir()):
        raise Refused(f"--record {bag_dir}: directory exists and is not empty")
    return bag_dir, record_topics


def _claim_domain(requested: str, scenario: RunSpec, discovery: str | None):
    """The run's ROS domain, locked, with the discovery range set for the children."""
    try:
        lock = claim(requested, f"launch.sh {scenario.name}")
    except DomainError as err:
        raise Refused(str(err)) from None
    os.environ["ROS_DOMAIN_ID"] = str(lock.domain)
    os.environ.update(discovery_env(os.environ, discovery))
    if requested == "auto":
        print(f"launch: --domain auto: running on ROS_DOMAIN_ID={lock.domain}", file=sys.stderr)
    return lock


def _run_dir(args, scenario: RunSpec, bag_dir: Path | None) -> Path:
    """--run-dir, else .<bag>.run beside the bag, else runs/<name>-<time>."""
    if args.run_dir:
        return Path(args.run_dir).resolve()
    if bag_dir is not None:
        return recorded_run_dir(bag_dir)
    return Path(os.environ.get("SYNC_ROOT", ".")) / "runs" / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"


def _run(launch: Launch, report, lock) -> tuple[int | None, dict]:
    """Start, wait, stop and record the outcome; the exit code of a run that did not end done."""

    def on_signal(signum, _frame):
        launch.interrupted = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    codes: dict[str, int] = {}
    try:
        params_file = launch.prepare()
        (launch.run_dir / CHECK_FILE).write_text("\n".join(report.lines()) + "\n")
        if launch.bag_dir is not None:
            launch.start_recorder()
        launch.start_nodes(params_file)
        codes = launch.wait()
    except RuntimeError as err:
        print(f"launch: error: {err}", file=sys.stderr)
        return 1, {}
    finally:
        launch.stop_all()
        outcome = _record_outcome(launch, codes, lock.domain)
        lock.release()
    if launch.interrupted:
        print("launch: interrupted; every node stopped", file=sys.stderr)
        return 130, outcome
    if outcome["reason"]:
        print(f"launch: failed: {outcome['reason']}", file=sys.stderr)
        return 1, outcome
    return None, outcome


def _print_summary(launch: Launch, outcome: dict, violations: list[str]) -> None:
    """The last line of a run that ended done: steps, bag, speed, abandonments; dropped messages."""
    dropped = {
        kind: sum(node["dropped"].get(kind, 0) for node in outcome["nodes"].values())
        for kind in ("foreign", "malformed", "unsigned")
    }
    if any(dropped.values()):
        print(
            "launch: warning: messages dropped by the nodes: "
            + ", ".join(f"{count} {kind}" for kind, count in dropped.items() if count),
            file=sys.stderr,
        )
    scenario, bag_dir = launch.spec, launch.bag_dir
    gone = [
        f"agent {a['agent']} from step {a['from_step']}"
        + (f" to {a['readmitted_at']}, readmitted" if a.get("readmitted_at") is not None else "")
        + f" ({a['reason']})"
        for a in abandoned(launch.run_dir)
    ]
    timing = outcome["timing"]
    print(
        f"launch: {scenario.name}: {scenario.steps} steps done"
        + (f", bag {bag_dir}" if bag_dir else "")
        + (
            f" ({timing['steps_per_s']:.0f} steps/s in layout {scenario.layout.hosting}, {len(launch.hosts)} "
            f"processes; first step {timing['first_step_s']:.2f} s after launch.sh, of which the check "
            f"{timing['check_s']:.2f} s)"
            if "steps_per_s" in timing
            else ""
        )
        + (f"; abandoned: {'; '.join(gone)}" if gone else "")
        + (" (unproven: outside its guarantees, see check.txt)" if violations else "")
    )


if __name__ == "__main__":
    sys.exit(main())
