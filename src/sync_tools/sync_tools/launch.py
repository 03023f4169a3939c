"""The launcher: validate a scenario, start every node as its own process, wait, stop cleanly.

    python -m sync_tools.launch SCENARIO [--check] [--record DIR] [--mode lockstep|realtime] [--set key=value]...

The scenario is validated before any process starts (one error line naming the bad field, exit
2), then checked (`check`): the conditions of the law's theorem, the sampled loop's stability and
the in-process run with the run-time watch. A scenario outside its guarantees is refused (exit 2,
the violations named) unless its `allow_unproven` lets them stand (true, or a list such as
[Theorem 3.2]); then it runs and the planner reports DEGRADED. `--check` prints the whole check with the margins and exits (0 inside the
guarantees, 1 outside) without starting anything. The scenario as given (with --set applied), the run spec resolved from it (RUN_SPEC_FILE,
which every node reads its part of) and the ROS 2 parameter file are written to the run
directory (`.<bag>.run/` beside the bag with --record, else runs/<name>-<time>/). With --record the recorder
starts first and subscribes to every topic of the graph up front, so nothing is missed. The run
ends when the sim finishes; Ctrl-C (SIGINT) or SIGTERM stops every node, and the recorder is
stopped last with SIGINT so the bag is closed. Exit code 0 only if every node exited 0.
"""
from __future__ import annotations

import argparse
import ctypes
import fnmatch
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from sync_control.core.specs import thaw
from sync_control.ros.names import (CLOCK_TOPIC, FORMATION_MARKERS_TOPIC, FORMATION_TOPIC, PLANNER_NODE, RING_TOPIC,
                                    SIM_NODE, command_topic, controller_node, desired_topic, odom_topic,
                                    robot_description_topic, state_topic, status_topic, sync_error_topic)

from . import check
from .rundir import ABANDONED_FILE, CHECK_FILE, RUN_SPEC_FILE, STATUS_DIR, abandoned, final_statuses, recorded_run_dir
from .scenario import RunSpec, ScenarioError, load

STOP_GRACE_S = 5.0
EXIT_GRACE_PER_AGENT_S = 1.0  # each process's teardown takes about 0.5-1 s of CPU; 2 cores share them


def graph_topics(s: RunSpec) -> list[dict]:
    """Every topic of the scenario's graph with its type (what --record records)."""
    n = s.n
    topics = [{"name": CLOCK_TOPIC, "type": "rosgraph_msgs/msg/Clock"},
              {"name": RING_TOPIC, "type": "sync_msgs/msg/RingStatus"}]
    for node in [SIM_NODE, PLANNER_NODE] + [controller_node(i) for i in range(1, n + 1)]:
        topics.append({"name": status_topic(node), "type": "sync_msgs/msg/NodeStatus"})
    for i in range(1, n + 1):
        topics += [{"name": state_topic(i), "type": "sensor_msgs/msg/JointState"},
                   {"name": command_topic(i), "type": "sensor_msgs/msg/JointState"},
                   {"name": desired_topic(i), "type": "sync_msgs/msg/DesiredState"},
                   {"name": sync_error_topic(i), "type": "sync_msgs/msg/SyncError"}]
    topics += [{"name": robot_description_topic(i), "type": "std_msgs/msg/String"}
               for i, agent in enumerate(s.agents, start=1) if agent.robot_description is not None]
    topics += [{"name": odom_topic(i), "type": "nav_msgs/msg/Odometry"}
               for i, plant in enumerate(s.sim.plants, start=1) if plant.kind == "mobile"]
    if s.planner.plan.get("kind") == "formation":
        topics += [{"name": FORMATION_TOPIC, "type": "sync_msgs/msg/FormationShape"},
                   {"name": FORMATION_MARKERS_TOPIC, "type": "visualization_msgs/msg/MarkerArray"}]
    return topics


def select_topics(topics: list[dict], patterns: list[str] | None) -> list[dict]:
    """The topics whose name matches one of the fnmatch `patterns` (all of them for None)."""
    if patterns is None:
        return topics
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(t["name"], pattern) for t in topics):
            raise ValueError(f"--topics {pattern!r}: matches no topic of this graph; topics: "
                             + ", ".join(t["name"] for t in topics))
    return [t for t in topics if any(fnmatch.fnmatchcase(t["name"], p) for p in patterns)]


def node_parameters(s: RunSpec, spec_file: Path, recording: bool) -> dict:
    """The ROS 2 parameter file content: one section per node, keyed by its full name. Each node
    finds its part of the run in `spec_file`; agents also get their ring index."""
    common = {"expect_recorder": recording, "spec_file": str(spec_file)}
    params = {SIM_NODE: common,
              PLANNER_NODE: {**common, "use_sim_time": True, "abandoned_file": str(spec_file.parent / ABANDONED_FILE)}}
    for i in range(1, s.n + 1):
        params[controller_node(i)] = {**common, "use_sim_time": True, "index": i}
    status = spec_file.parent / STATUS_DIR
    return {name: {"ros__parameters": {**p, "status_file": str(status / f"{name.strip('/').replace('/', '.')}.yaml")}}
            for name, p in params.items()}


def _node_command(module: str, namespace: str, name: str, params_file: Path) -> list[str]:
    return [sys.executable, "-m", module, "--ros-args", "-r", f"__ns:={namespace}", "-r", f"__node:={name}",
            "--params-file", str(params_file)]


_PR_SET_PDEATHSIG = 1  # prctl(2): the signal a child gets when its parent dies


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL, so no node or
    recorder outlives it (SIGTERM closes a bag and ends a node cleanly)."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _child(command: list[str]) -> subprocess.Popen:
    return subprocess.Popen(command, preexec_fn=_die_with_parent)


def stop_process(proc: subprocess.Popen, first=signal.SIGINT) -> int:
    """End a child by its PID: `first`, then SIGTERM, then SIGKILL, each with a grace period."""
    return stop_processes([proc], first)[0]


def stop_processes(procs: list[subprocess.Popen], first=signal.SIGINT) -> list[int]:
    """End children by their PIDs, all at once: `first` to every one still running, then SIGTERM,
    then SIGKILL to those left, each round with one grace period; their exit codes."""
    for sig in (first, signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in procs if p.poll() is None]
        if not alive:
            break
        for p in alive:
            p.send_signal(sig)
        deadline = time.monotonic() + STOP_GRACE_S
        for p in alive:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                continue
    return [p.wait() for p in procs]


ABANDON_GRACE_S = 1.0  # beyond the silence rule's time: the planner's decision and its record


class Launch:
    def __init__(self, spec: RunSpec, run_dir: Path, bag_dir: Path | None,
                 record_topics: list[dict] | None = None):
        self.spec = spec
        self.run_dir = run_dir
        self.bag_dir = bag_dir
        self.record_topics = graph_topics(spec) if record_topics is None else record_topics
        self.procs: dict[str, subprocess.Popen] = {}
        self.abandoned_codes: dict[str, int] = {}
        self.interrupted = False

    def prepare(self) -> Path:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / STATUS_DIR).mkdir(exist_ok=True)
        (self.run_dir / "scenario.yaml").write_text(yaml.safe_dump(thaw(self.spec.scenario), sort_keys=False))
        spec_file = self.run_dir / RUN_SPEC_FILE
        self.spec.write(spec_file)
        params_file = self.run_dir / "params.yaml"
        params_file.write_text(yaml.safe_dump(node_parameters(self.spec, spec_file, self.bag_dir is not None)))
        return params_file

    def start_recorder(self) -> None:
        topics_file = self.run_dir / "topics.yaml"
        every = graph_topics(self.spec)
        topics_file.write_text(yaml.safe_dump(every))
        # Every node waits for the recorder on each of its publishers, so the recorder subscribes
        # to all of them and only leaves the unselected ones out of the bag.
        unselected = [t["name"] for t in every if t not in self.record_topics]
        ready = self.run_dir / "recorder.ready"
        ready.unlink(missing_ok=True)
        self.procs["recorder"] = _child(
            [sys.executable, "-m", "sync_tools.bag.recorder", "-o", str(self.bag_dir),
             "--topics-file", str(topics_file), "--ready-file", str(ready)]
            + (["--match-only", *unselected] if unselected else []))
        deadline = time.monotonic() + 30.0
        while not ready.exists():
            if self.procs["recorder"].poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the recorder did not start")
            time.sleep(0.02)

    def start_nodes(self, params_file: Path) -> None:
        s = self.spec
        for i in range(1, s.n + 1):
            self.procs[controller_node(i)] = _child(
                _node_command("sync_control.nodes.agent", f"/agent_{i}", "controller", params_file))
        self.procs[PLANNER_NODE] = _child(_node_command("sync_control.nodes.planner", "/", "planner", params_file))
        self.procs[SIM_NODE] = _child(_node_command("sync_sim.nodes.sim", "/", "sim", params_file))

    def wait(self) -> dict[str, int]:
        """Wait for the sim (the run's end); then every other node, which exits on the sim's DONE.
        An agent that exits early ends the run, unless the planner had abandoned it (Ch.8): its
        code is then in `self.abandoned_codes`, and the run goes on without it."""
        nodes = {k: p for k, p in self.procs.items() if k != "recorder"}
        agents = {controller_node(i) for i in range(1, self.spec.n + 1)}
        # A realtime planner abandons a silent agent after silence_s: so long, an agent's exit may wait.
        silence = self.spec.planner.supervision.silence_s if self.spec.planner.supervised else None
        grace = None if silence is None else silence + ABANDON_GRACE_S
        codes: dict[str, int] = {}
        exited: dict[str, float] = {}
        while len(codes) < len(nodes) and not self.interrupted:
            now = time.monotonic()
            for name, proc in nodes.items():
                if name not in codes and proc.poll() is not None:
                    codes[name] = proc.returncode
                    exited[name] = now
            left = {name for name, code in codes.items() if code}
            gone = {controller_node(a["agent"]) for a in abandoned(self.run_dir)} & left if left else set()
            for name in gone:
                self.abandoned_codes[name] = codes.pop(name)
                nodes.pop(name)
                print(f"launch: {name} exited {self.abandoned_codes[name]} after the planner abandoned it; "
                      "the run goes on without it", file=sys.stderr)
            pending = {name for name in left - gone if name in agents and grace is not None
                       and now - exited[name] < grace}
            if SIM_NODE in codes or any(code for name, code in codes.items() if name not in pending):
                break
            time.sleep(0.05)
        # After the run every node exits on its own: 23 processes leaving together on 2 cores take their
        # time. Interrupted, the nodes are stopped at once.
        grace = 0.0 if self.interrupted else STOP_GRACE_S + EXIT_GRACE_PER_AGENT_S * self.spec.n
        deadline = time.monotonic() + grace
        left = []
        for name, proc in nodes.items():
            if name not in codes:
                try:
                    codes[name] = proc.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    left.append(name)
        codes.update(zip(left, stop_processes([nodes[name] for name in left])))
        return codes

    def stop_all(self) -> None:
        stop_processes([proc for name, proc in self.procs.items() if name != "recorder"])
        if "recorder" in self.procs:
            stop_process(self.procs["recorder"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="launch.sh", description="Run a scenario as a ROS 2 node graph.")
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("--check", action="store_true",
                        help="print the theorem conditions, the sampled-loop margins and the in-process run's "
                             "verdict, without running (exit 0 inside the guarantees, 1 outside)")
    parser.add_argument("--record", metavar="DIR", help="record every topic to a rosbag2 MCAP directory DIR")
    parser.add_argument("--topics", metavar="PATTERN", nargs="+",
                        help="with --record: record only the graph topics matching these fnmatch patterns, "
                             "e.g. '/agent_*/sync_error' (default: every topic)")
    parser.add_argument("--mode", choices=("lockstep", "realtime"), help="override the scenario's mode")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
                        help="override a scenario field, e.g. --set law.gains.alpha=1.0 (repeatable)")
    args = parser.parse_args(argv)
    overrides = list(args.overrides) + ([f"mode={args.mode}"] if args.mode else [])
    try:
        scenario = load(args.scenario, overrides)
    except ScenarioError as err:
        print(f"launch: error: {err}", file=sys.stderr)
        return 2
    prepared = check.prepare(scenario)
    report = check.evaluate(scenario, prepared.check)
    if args.check:
        print(f"check: {scenario.name} ({scenario.agents[0].law}, {scenario.n} agents, dt {scenario.dt * 1e3:g} ms, "
              f"{scenario.mode}; {len(prepared.check.points)} operating points over {check.horizon_steps(scenario)} "
              "steps)")
        print("\n".join(report.lines() + ["margins:"] + [f"  {m}" for m in check.margins(scenario, prepared)]))
        return 0 if report.proven else 1
    violations = report.violations()
    refused = [v for v in violations if not prepared.check.allowed(v)]
    if refused:
        print(f"launch: error: {args.scenario}: outside its guarantees: " + "; ".join(refused)
              + " (launch.sh --check shows every condition and margin; allow_unproven runs it anyway)",
              file=sys.stderr)
        return 2
    if violations:
        print("launch: warning: running unproven (allow_unproven): " + "; ".join(violations), file=sys.stderr)
    scenario = check.attach(scenario, prepared.check, report)
    bag_dir = Path(args.record).resolve() if args.record else None
    if args.topics and bag_dir is None:
        print("launch: error: --topics: only allowed with --record DIR", file=sys.stderr)
        return 2
    try:
        record_topics = select_topics(graph_topics(scenario), args.topics)
    except ValueError as err:
        print(f"launch: error: {err}", file=sys.stderr)
        return 2
    if bag_dir is not None and bag_dir.exists() and any(bag_dir.iterdir()):
        print(f"launch: error: --record {bag_dir}: directory exists and is not empty", file=sys.stderr)
        return 2
    if bag_dir is not None:
        run_dir = recorded_run_dir(bag_dir)
    else:
        run_dir = Path(os.environ.get("SYNC_ROOT", ".")) / "runs" / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    launch = Launch(scenario, run_dir, bag_dir, record_topics)

    def on_signal(signum, _frame):
        launch.interrupted = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        params_file = launch.prepare()
        (run_dir / CHECK_FILE).write_text("\n".join(report.lines()) + "\n")
        if bag_dir is not None:
            launch.start_recorder()
        launch.start_nodes(params_file)
        codes = launch.wait()
    except RuntimeError as err:
        print(f"launch: error: {err}", file=sys.stderr)
        return 1
    finally:
        launch.stop_all()
    failed = {name: code for name, code in codes.items() if code != 0}
    if launch.interrupted:
        print("launch: interrupted; every node stopped", file=sys.stderr)
        return 130
    if failed:
        causes = [f"{s['node']}: {s['detail']}" for s in final_statuses(run_dir) if s["state"] == "FAILED"]
        print("launch: failed: " + ", ".join(f"{n} exited {c}" for n, c in sorted(failed.items()))
              + (f"; {causes[0]}" if causes else ""), file=sys.stderr)
        return 1
    gone = [f"agent {a['agent']} from step {a['from_step']} ({a['reason']})" for a in abandoned(run_dir)]
    print(f"launch: {scenario.name}: {scenario.steps} steps done" + (f", bag {bag_dir}" if bag_dir else "")
          + (f"; abandoned: {'; '.join(gone)}" if gone else "")
          + (" (unproven: outside its guarantees, see check.txt)" if violations else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
