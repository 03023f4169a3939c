"""A run's identity on the wire, and the sim's proof that a command came from the run's controller.

DDS security, SROS2, is not in the PyPI Fast DDS build: any participant of the domain may publish
on any topic. Two rules keep a run's data its own.

Identity. The launcher gives every run a random `run_id`. Every message of the graph whose header
frame has no meaning of its own carries it as `header.frame_id`: the states and commands
(sensor_msgs/JointState), SyncError, DesiredState, NodeStatus and RingStatus. A node drops and
counts whatever does not, another graph's or a stray publisher's, and the recorder leaves it out
of the bag. Messages whose frame is a real frame keep it: Odometry, FormationShape, markers.

Authenticity. A command carries `<run_id>:<tag>`, the tag the first 128 bits of an HMAC-SHA256
over the agent, the stamp and the efforts' IEEE bytes. Its key is the run's secret: 32 random
bytes the launcher writes to an owner-only file, mode 0600, that only the sim and the
controllers read, and deletes when the run ends. The sim applies only commands whose tag
verifies, so an outside publisher (`ros2 topic pub /agent_1/command ...`) cannot drive an axis.
A recorded command replayed later is refused by its stamp: lockstep takes only the current
step's, realtime only a newer one.
"""

from __future__ import annotations

import hmac
import os
import secrets
import struct
from pathlib import Path

import numpy as np

RUN_ID_BYTES = 6  # 12 hex digits: unique enough among the graphs of one domain
SECRET_BYTES = 32
TAG_BYTES = 16


def new_run_id() -> str:
    return secrets.token_hex(RUN_ID_BYTES)


def write_secret(path: Path) -> None:
    """Create the run's key file, readable by its owner only (fails if it exists)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as out:
        out.write(secrets.token_hex(SECRET_BYTES))


def read_secret(path: str | Path) -> bytes:
    """The run's key; ValueError if the file is missing, unreadable, malformed or open to others."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
        key = bytes.fromhex(path.read_text().strip())
    except (OSError, ValueError) as err:
        raise ValueError(f"secret_file {path}: cannot be read as the run's key ({err})") from None
    if mode & 0o077:
        raise ValueError(f"secret_file {path}: readable by others (mode {mode & 0o777:o}); the launcher writes it 0600")
    if len(key) != SECRET_BYTES:
        raise ValueError(f"secret_file {path}: {len(key)} bytes, expected {SECRET_BYTES}")
    return key


def _tag(key: bytes, agent: int, stamp_ns: int, effort: np.ndarray) -> str:
    body = struct.pack("<Iq", agent, stamp_ns) + np.asarray(effort, dtype="<f8").tobytes()
    return hmac.digest(key, body, "sha256")[:TAG_BYTES].hex()


def command_frame(run_id: str, key: bytes, agent: int, stamp_ns: int, effort: np.ndarray) -> str:
    """The header.frame_id of agent `agent`'s command: the run's identity and its tag."""
    return f"{run_id}:{_tag(key, agent, stamp_ns, effort)}"


def command_is_authentic(frame_id: str, run_id: str, key: bytes, agent: int, stamp_ns: int, effort: np.ndarray) -> bool:
    """True when the command's frame is this run's and its tag verifies (constant-time compare)."""
    ours, sep, tag = frame_id.partition(":")
    return bool(sep) and ours == run_id and hmac.compare_digest(tag, _tag(key, agent, stamp_ns, effort))
