"""Mobile robots on the graph with standard types: three Pioneer-like differential drives on the
book's §8.5 triangles (ch8_triangle_diff_drive, lockstep), recorded with every topic.

The sim publishes each robot's nav_msgs/Odometry beside its JointState, the controllers command
wheel torques as JointState efforts of the wheel joints, the planner latches the shape as
sync_msgs/FormationShape and visualization_msgs/MarkerArray; the run equals the reference bit for
bit and the report draws the formation and the wheel torques.
"""

import math
import subprocess
import sys

import numpy as np
import pytest
from visualization_msgs.msg import Marker

from support import SCENARIOS, launch
from sync_tools.bag.reader import decode, read_messages
from sync_tools.reference import run_reference
from sync_tools.runs import load_bag
from sync_tools.scenario import load

SCENARIO = SCENARIOS / "ch8_triangle_diff_drive.yaml"
DOMAIN = 215


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp("mobile") / "triangle"
    done = launch(SCENARIO, "--record", bag, domain=DOMAIN)
    assert done.returncode == 0, done.stderr[-3000:]
    messages = {}
    for topic, type_name, _t, raw in read_messages(bag):
        messages.setdefault(topic, []).append((type_name, raw))
    return bag, messages


def test_odometry_wheel_commands_and_the_shape_use_standard_types(recorded):
    _, messages = recorded
    spec = load(SCENARIO)
    ref = run_reference(spec)
    for i in range(1, 4):
        odom = [decode(t, raw) for t, raw in messages[f"/agent_{i}/odom"]]
        assert len(odom) == spec.steps and {t for t, _ in messages[f"/agent_{i}/odom"]} == {"nav_msgs/msg/Odometry"}
        last = odom[-1]
        assert last.header.frame_id == "odom" and last.child_frame_id == f"agent_{i}/base_link"
        # the pose of the last published step is the reference's state there
        q = ref.q[-1, i - 1]
        assert (last.pose.pose.position.x, last.pose.pose.position.y) == (q[0], q[1])
        yaw = 2.0 * math.atan2(last.pose.pose.orientation.z, last.pose.pose.orientation.w)
        assert math.remainder(yaw - q[2], 2.0 * math.pi) == pytest.approx(0.0, abs=1e-12)
        command = decode(*messages[f"/agent_{i}/command"][-1])
        assert list(command.name) == [f"agent_{i}_wheel_left", f"agent_{i}_wheel_right"]
    shapes = [decode(t, raw) for t, raw in messages["/formation"]]
    assert shapes[0].kind == "circumcircle" and shapes[0].parameter_names == ["R"] and len(shapes[0].angles) == 3
    assert shapes[0].parameter_values[0] == pytest.approx(2.4) and len(shapes) == math.ceil(spec.steps * spec.dt / 0.1)
    markers = decode(*messages["/formation/markers"][-1])
    assert [m.type for m in markers.markers] == [Marker.LINE_STRIP, Marker.SPHERE_LIST]
    assert len(markers.markers[1].points) == 3 and markers.markers[0].header.frame_id == "odom"


def test_the_run_equals_the_reference_and_the_report_draws_wheels(recorded):
    bag_dir, _ = recorded
    bag = load_bag(bag_dir)
    ref = run_reference(load(SCENARIO))
    assert bag.run.tau.shape == ref.tau.shape == (ref.t.size, 3, 2)
    for name in ("q", "e", "w", "tau"):
        assert np.array_equal(getattr(bag.run, name), getattr(ref, name)), name
    done = subprocess.run([sys.executable, "-m", "sync_tools.report", str(bag_dir)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert {p.name for p in (bag_dir / "plots").iterdir()} == {
        "formation.png",
        "formation_errors.png",
        "wheel_torques.png",
    }
    assert "c_i guard (p_min 0.2) clamped c on this share of the steps: robot 1:" in done.stdout
