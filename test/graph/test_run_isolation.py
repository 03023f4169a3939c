"""A run is its own: it takes no other graph's messages, its sim obeys only its own controllers, and
no second graph starts on its domain.

While a lockstep graph runs, an intruder on the same ROS domain publishes what another graph or a
hostile user would: SyncErrors of agent 2 and states of agent 1 stamped with another run's
identity, a latched /sim/status DONE of another run, and forged commands on /agent_1/command for
the very step the sim is at (one with this run's public identity but a made-up tag, one with no
frame, as `ros2 topic pub` sends it), with the effort 12.345 N m that sent an axis to 17,000 rad,
400 a second.
The run must equal the in-process reference bit for bit, the nodes must have counted what they
dropped, and the recorder must have left the foreign messages out. A second launch on the same
domain is refused naming the live one; `--domain auto` runs it on a free one.
"""

import time

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from sync_msgs.msg import DesiredState, NodeStatus, SyncError

from support import SCENARIOS, launch, start_launch
from sync_control.ros.convert import stamp_ns, time_msg
from sync_control.ros.qos import DATA, LATCHED
from sync_tools.bag.metadata import FOREIGN_KEY, read_custom_data
from sync_tools.bag.reader import read_decoded
from sync_tools.launch import stop_process
from sync_tools.reference import run_reference
from sync_tools.rundir import read_outcome, recorded_run_dir
from sync_tools.runs import load_bag
from sync_tools.scenario import load

SCENARIO = SCENARIOS / "ch3_disturbed_sync.yaml"
# Long enough for the intruder's publishers to be discovered while it runs: 0.5 s (2000 steps) was,
# until the faster graph of issue 11 sometimes finished before the sim had matched the intruder.
SECONDS = 1.0
DURATION = ["--set", f"duration={SECONDS}"]
STEPS = 4000


def run_id_of(graph, bag, log, deadline: float) -> str:
    """The identity of the run the launcher `graph` is starting (from its parameter file), once written."""
    params = recorded_run_dir(bag) / "params.yaml"
    while not params.is_file():
        assert graph.poll() is None and time.monotonic() < deadline, log.read_text()[-2000:]
        time.sleep(0.05)
    return yaml.safe_load(params.read_text())["/sim"]["ros__parameters"]["run_id"]


# Rerun once (README, Tests): under the intruders' flood the run fails now and then (open, issue 23).
@pytest.mark.flaky(reruns=1)
def test_a_graph_takes_no_foreign_message_and_obeys_only_its_controllers(tmp_path, domain_id):
    bag = tmp_path / "bag"
    log = tmp_path / "launch.log"
    graph = start_launch(SCENARIO, "--record", bag, *DURATION, domain=domain_id, log=log)
    context = rclpy.Context()
    try:
        deadline = time.monotonic() + 120.0
        run_id = run_id_of(graph, bag, log, deadline)

        # the domain is taken: a second launch is refused at once, --domain auto takes another
        second = launch(SCENARIO, "--set", "duration=0.05", domain=domain_id)
        assert second.returncode == 2 and f"ROS_DOMAIN_ID={domain_id}" in second.stderr, second.stderr
        assert "another launch runs on it" in second.stderr and "--domain auto" in second.stderr
        elsewhere = launch(SCENARIO, "--set", "duration=0.05", "--domain", "auto", domain=domain_id)
        assert elsewhere.returncode == 0, elsewhere.stderr[-2000:]
        assert "--domain auto: running on ROS_DOMAIN_ID=" in elsewhere.stderr
        assert f"ROS_DOMAIN_ID={domain_id}\n" not in elsewhere.stderr

        rclpy.init(context=context, domain_id=domain_id)
        node = rclpy.create_node("intruder", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        step = {"k": 0, "dt_ns": 250_000}
        node.create_subscription(
            JointState,
            "/agent_1/state",
            lambda m: step.__setitem__("k", stamp_ns(m.header.stamp) // step["dt_ns"]),
            DATA,
        )
        commands = node.create_publisher(JointState, "/agent_1/command", DATA)
        errors = node.create_publisher(SyncError, "/agent_2/sync_error", DATA)
        states = node.create_publisher(JointState, "/agent_1/state", DATA)
        done = NodeStatus(node="/sim", state=NodeStatus.DONE, detail="another graph's end")
        done.header.frame_id = "f00dfeedbeef"
        node.create_publisher(NodeStatus, "/sim/status", LATCHED).publish(done)
        # 400 forged commands a second and 80 foreign SyncErrors and states a second, beside the other
        # tests of the suite (a manual run on an idle machine took the `ros2 topic pub -r 1000` rate of
        # the issue, README "Faults and limits"); a flood costs CPU, which no participant without DDS
        # security can refuse.
        sent, period = 0, 0.005
        next_round = time.monotonic()
        while graph.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=max(0.0, next_round - time.monotonic()))
            if time.monotonic() < next_round:
                continue
            next_round += period
            k = step["k"]
            for frame in (f"{run_id}:{'ab' * 16}", ""):
                forged = JointState(effort=[12.345])
                forged.header.stamp, forged.header.frame_id = time_msg(k * step["dt_ns"]), frame
                commands.publish(forged)
            sent += 1
            if sent % 5:
                continue
            foreign = SyncError(agent=2, step=k, e=[1e3], w=[1e3], w_dot=[0.0], eps=[0.0], z=[0.0])
            foreign.header.stamp, foreign.header.frame_id = time_msg(k * step["dt_ns"]), "f00dfeedbeef"
            errors.publish(foreign)
            state = JointState(position=[1e3], velocity=[0.0], effort=[0.0])
            state.header.stamp, state.header.frame_id = foreign.header.stamp, "f00dfeedbeef"
            states.publish(state)
        assert graph.wait(timeout=60) == 0, log.read_text()[-3000:]
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
        stop_process(graph)
    assert sent > 300, f"the intruder sent only {sent} rounds while the graph ran"

    run = load_bag(bag).run
    reference = run_reference(load(SCENARIO, [f"duration={SECONDS}"]))
    for field in ("e", "w", "w_dot", "z", "q", "x_d"):
        assert np.array_equal(getattr(run, field), getattr(reference, field)), field

    # statuses carry the sim time of their change: the sim's DONE is at the end of the run, t = 0.5 s
    done_stamps = [
        stamp_ns(msg.header.stamp)
        for topic, _type, _t, msg in read_decoded(bag, lambda t: t == "/sim/status")
        if msg.state == NodeStatus.DONE
    ]
    assert done_stamps == [STEPS * 250_000]

    outcome = read_outcome(recorded_run_dir(bag))
    assert outcome["outcome"] == "done" and outcome["recording"] == "complete"
    dropped = {name: node["dropped"] for name, node in outcome["nodes"].items()}
    assert dropped["/sim"].get("unsigned", 0) > 300, dropped
    assert dropped["/agent_1/controller"].get("foreign", 0) > 60, dropped  # agent 2's and its own state
    assert dropped["/agent_3/controller"].get("foreign", 0) > 30, dropped  # agent 3's predecessor is 2
    assert int(read_custom_data(bag)[FOREIGN_KEY]) > 300
    assert "messages dropped by the nodes" in log.read_text()
    print(
        f"isolation: {sent} intruder rounds; dropped {dropped}; "
        f"the recorder left out {read_custom_data(bag)[FOREIGN_KEY]}"
    )


def test_malformed_messages_of_the_run_are_counted_drops_never_a_crash_or_a_wrong_run(tmp_path, domain_id):
    """With the run's own identity (which is public), an intruder sends what a broken publisher
    would: wrong lengths, NaN and inf, a SyncError on agent 2's topic naming agent 5, states stamped
    50 steps in the past. Each is dropped and counted (or, the old states, ignored by step); the
    run equals the reference bit for bit, and so does the report's reading of the bag, which
    skips them too. (Identity is not authenticity: a well-formed state for a step still to come,
    with the run's identity, would be taken; only commands are signed, README "Faults and limits".)"""
    bag = tmp_path / "bag"
    log = tmp_path / "launch.log"
    graph = start_launch(SCENARIO, "--record", bag, "--set", "duration=0.3", domain=domain_id, log=log)
    context = rclpy.Context()
    sent = 0
    try:
        deadline = time.monotonic() + 120.0
        run_id = run_id_of(graph, bag, log, deadline)
        rclpy.init(context=context, domain_id=domain_id)
        node = rclpy.create_node("broken_publisher", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        step = {"k": None}
        node.create_subscription(
            JointState, "/agent_1/state", lambda m: step.__setitem__("k", stamp_ns(m.header.stamp) // 250_000), DATA
        )
        errors = node.create_publisher(SyncError, "/agent_2/sync_error", DATA)
        states = node.create_publisher(JointState, "/agent_1/state", DATA)
        desired = node.create_publisher(DesiredState, "/agent_1/desired", DATA)
        commands = node.create_publisher(JointState, "/agent_1/command", DATA)
        next_round = time.monotonic()
        while graph.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=max(0.0, next_round - time.monotonic()))
            if time.monotonic() < next_round:
                continue
            next_round += 0.02
            k = step["k"]
            if k is None or k < 50:  # stamps in the past need a past
                continue
            bad = [
                SyncError(agent=2, step=k, e=[], w=[0.0], w_dot=[0.0], eps=[0.0], z=[0.0]),
                SyncError(agent=2, step=k, e=[float("nan")], w=[0.0], w_dot=[0.0], eps=[0.0], z=[0.0]),
                SyncError(agent=5, step=k, e=[0.0], w=[0.0], w_dot=[0.0], eps=[0.0], z=[0.0]),
            ]
            for msg in bad:
                msg.header.stamp, msg.header.frame_id = time_msg(k * 250_000), run_id
                errors.publish(msg)
            for position, k_state in (([float("nan")], k), ([1.0, 2.0], k), ([0.5], k - 50)):
                msg = JointState(position=position, velocity=[0.0] * len(position), effort=[0.0] * len(position))
                msg.header.stamp, msg.header.frame_id = time_msg(k_state * 250_000), run_id
                states.publish(msg)
            wish = DesiredState(
                agent=1, x=[float("inf")], x_dot=[0.0], x_ddot=[0.0], c=[1.0], c_dot=[0.0], c_ddot=[0.0]
            )
            wish.header.stamp, wish.header.frame_id = time_msg((k + 1) * 250_000), run_id
            desired.publish(wish)
            command = JointState(effort=[1.0, 2.0])
            command.header.stamp, command.header.frame_id = time_msg(k * 250_000), f"{run_id}:{'00' * 16}"
            commands.publish(command)
            sent += 1
        assert graph.wait(timeout=60) == 0, log.read_text()[-3000:]
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
        stop_process(graph)
    assert sent > 20, sent
    assert any("recorded agent messages skipped" in w for w in load_bag(bag).warnings)
    run = load_bag(bag).run
    reference = run_reference(load(SCENARIO, ["duration=0.3"]))
    for field in ("e", "w", "w_dot", "z", "q", "x_d"):
        assert np.array_equal(getattr(run, field), getattr(reference, field)), field
    dropped = {name: node["dropped"] for name, node in read_outcome(recorded_run_dir(bag))["nodes"].items()}
    assert dropped["/agent_1/controller"].get("malformed", 0) > 3 * 20, dropped  # states, desired, sync_error
    assert dropped["/agent_3/controller"].get("malformed", 0) > 3 * 20, dropped  # agent 2's three kinds
    assert dropped["/sim"].get("malformed", 0) > 20, dropped  # wrong-length commands
    print(f"malformed: {sent} rounds; dropped {dropped}")
