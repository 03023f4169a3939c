"""The run's identity on the wire and the command authenticator (`sync_control.ros.identity`), and
the recorder's raw identity filter on real serialized messages."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from sync_msgs.msg import NodeStatus, SyncError

from sync_control.ros.identity import command_frame, command_is_authentic, new_run_id, read_secret, write_secret
from sync_tools.bag.recorder import frame_id_is


@pytest.fixture
def key(tmp_path):
    write_secret(tmp_path / "secret")
    return read_secret(tmp_path / "secret")


def test_a_signed_command_verifies_and_any_change_does_not(key):
    run = new_run_id()
    tau = np.array([1.25, -3.5])
    frame = command_frame(run, key, 2, 5_000_000, tau)
    assert frame.startswith(run + ":")
    assert command_is_authentic(frame, run, key, 2, 5_000_000, tau)
    assert not command_is_authentic(frame, run, key, 3, 5_000_000, tau)  # another agent's topic
    assert not command_is_authentic(frame, run, key, 2, 10_000_000, tau)  # another step (a replay)
    assert not command_is_authentic(frame, run, key, 2, 5_000_000, tau + 1e-12)  # other efforts
    assert not command_is_authentic(frame, new_run_id(), key, 2, 5_000_000, tau)  # another run
    assert not command_is_authentic(run, run, key, 2, 5_000_000, tau)  # identity without a tag
    assert not command_is_authentic(f"{run}:{'0' * 32}", run, key, 2, 5_000_000, tau)
    other = bytes(reversed(key))
    assert not command_is_authentic(frame, run, other, 2, 5_000_000, tau)


def test_the_secret_is_owner_only_and_checked(tmp_path):
    path = tmp_path / "secret"
    write_secret(path)
    assert path.stat().st_mode & 0o777 == 0o600
    assert len(read_secret(path)) == 32
    with pytest.raises(FileExistsError):
        write_secret(path)
    path.chmod(0o644)
    with pytest.raises(ValueError, match="readable by others"):
        read_secret(path)
    with pytest.raises(ValueError, match="cannot be read"):
        read_secret(tmp_path / "missing")


def test_the_recorder_reads_the_identity_from_the_raw_bytes(key):
    run = new_run_id()
    status = NodeStatus(node="/sim", state=NodeStatus.RUNNING)
    status.header.frame_id = run
    error = SyncError(agent=1, step=7, e=[0.5])
    error.header.frame_id = run
    command = JointState(effort=[2.0])
    command.header.frame_id = command_frame(run, key, 1, 0, np.array([2.0]))
    for msg in (status, error, command):
        assert frame_id_is(serialize_message(msg), run.encode())
    for frame in ("", run[:-1], run + "x", "x" + run, new_run_id()):
        error.header.frame_id = frame
        assert not frame_id_is(serialize_message(error), run.encode()), frame
