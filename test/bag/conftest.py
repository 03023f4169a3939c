"""Shared setup of the bag-layer tests: the ROS environment and ending child processes."""

import os
import signal
import subprocess
import sys

import pytest

# ament_index_python (used to find .msg files) needs it; the venv bootstrapper does not set it.
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

# Escalation when ending a child: signal, then how long to wait for it to exit.
_END_SEQUENCE = ((signal.SIGINT, 5.0), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0))


def end_process(process: subprocess.Popen) -> None:
    """End a child by its PID: SIGINT, then SIGTERM, then SIGKILL, each with a timeout."""
    for sig, timeout in _END_SEQUENCE:
        if process.poll() is not None:
            return
        os.kill(process.pid, sig)
        try:
            process.wait(timeout=timeout)
            return
        except subprocess.TimeoutExpired:
            continue


@pytest.fixture
def children():
    """A list to append started child processes to; each is ended by PID when the test ends."""
    started = []
    try:
        yield started
    finally:
        for process in started:
            end_process(process)


@pytest.fixture
def ros_env():
    """The environment for ROS child processes, on a DDS domain of their own per xdist worker.

    100 + worker number isolates parallel workers; the bag tests add 50 to stay clear of the
    domains other test directories use.
    """
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    domain = 100 + int(worker.lstrip("gw") or 0) + 50
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
