"""Shared setup of the bag-layer tests: the ROS environment and ending child processes."""

import os
import sys

import pytest

from sync_tools.launch import stop_process

# ament_index_python (used to find .msg files) needs it; the venv bootstrapper does not set it.
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)


@pytest.fixture
def children():
    """A list to append started child processes to; each is ended by PID when the test ends."""
    started = []
    try:
        yield started
    finally:
        for process in started:
            stop_process(process)


@pytest.fixture(scope="module")
def ros_env():
    """The environment for ROS child processes, on a DDS domain of their own per xdist worker.

    100 + worker number isolates parallel workers; the bag tests add 50 to stay clear of the
    domains other test directories use.
    """
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    domain = 100 + int(worker.lstrip("gw") or 0) + 50
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
