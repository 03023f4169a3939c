"""The sim node with arm agents: each arm's URDF is latched on /agent_<i>/robot_description."""

import os
import subprocess
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String

from sync_control.core.specs import write_json
from sync_control.ros.identity import new_run_id, write_secret
from sync_control.ros.names import robot_description_topic
from sync_control.ros.params import parameter_file_text
from sync_control.ros.qos import LATCHED
from sync_sim.plants import SimSpec, resolve_plant
from sync_sim.plants.arm import planar_arm_urdf, read_urdf
from sync_tools.launch import stop_process

AGENTS = [
    {"kind": "arm", "plant": {"urdf": "planar_2link"}, "initial": {"q": [2.0944, -0.5236]}},
    {"kind": "axis", "plant": "pcb_drill_x"},
    {"kind": "arm", "plant": {"model": "planar_arm", "lengths": [0.4, 0.25], "masses": [1.5, 0.7]}},
]


def test_sim_latches_each_arms_urdf_and_nothing_for_axes(tmp_path, domain_id):
    spec = SimSpec(
        plants=tuple(resolve_plant(a).spec for a in AGENTS),
        disturbances=(),
        integrator="rk4",
        substeps=1,
        dt_ns=1_000_000,
        steps=10,
        mode="lockstep",
        lockstep_timeout=10.0,
    )
    spec_file = tmp_path / "run_spec.json"
    write_json(spec_file, {"sim": spec})
    write_secret(tmp_path / "secret")
    params = tmp_path / "sim.yaml"
    params.write_text(
        parameter_file_text(
            {
                "/sim": {
                    "ros__parameters": {
                        "spec_file": str(spec_file),
                        "run_id": new_run_id(),
                        "secret_file": str(tmp_path / "secret"),
                    }
                }
            }
        )
    )
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    sim = subprocess.Popen(
        [sys.executable, "-m", "sync_sim.nodes.sim", "--ros-args", "-r", "__node:=sim", "--params-file", str(params)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        node = rclpy.create_node("h4_description_probe", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        got: dict[int, str] = {}
        for i in (1, 3):
            # Subscribed after the sim published once: only a latched (transient local) sample arrives.
            node.create_subscription(
                String, robot_description_topic(i), lambda msg, i=i: got.__setitem__(i, msg.data), LATCHED
            )
        deadline = time.monotonic() + 30.0
        while len(got) < 2 and time.monotonic() < deadline and sim.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        assert sim.poll() is None, sim.stderr.read().decode()[-2000:]
        assert got == {1: read_urdf("planar_2link"), 3: planar_arm_urdf([0.4, 0.25], [1.5, 0.7])}
        topics = dict(node.get_topic_names_and_types())
        assert topics[robot_description_topic(1)] == ["std_msgs/msg/String"]
        assert robot_description_topic(2) not in topics  # the axis has no URDF
        assert node.count_publishers(robot_description_topic(2)) == 0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
        stop_process(sim)
        sim.stdout.close()
        sim.stderr.close()
