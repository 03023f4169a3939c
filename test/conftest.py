"""Shared test setup: the ROS environment and one ROS_DOMAIN_ID per graph test.

Graph tests run in parallel (pytest-xdist); each takes a domain no other test uses at the same
time: 20 + 40 * worker + a per-worker counter (Fast DDS accepts domains up to 232). Module-scoped
graph runs use fixed domains from 200 up.
"""
import itertools
import os
import sys

import pytest

# ament_index_python needs it (message definitions for bags); the wheels' bootstrapper does not set it.
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

_worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").lstrip("gw") or 0)
_domains = itertools.count(20 + 40 * _worker)


@pytest.fixture
def domain_id() -> int:
    domain = next(_domains)
    assert domain < 20 + 40 * (_worker + 1), "this worker ran out of ROS domains"
    return domain
