"""Shared test setup: the ROS environment and one ROS_DOMAIN_ID per graph test.

Graph tests run in parallel (pytest-xdist); each takes a domain no other test uses at the same
time: 20 + 40 * worker + a per-worker counter (Fast DDS accepts domains up to 232).
"""
import itertools
import os
import subprocess
import sys
from pathlib import Path

import pytest

# ament_index_python needs it (message definitions for bags); the wheels' bootstrapper does not set it.
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
_worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").lstrip("gw") or 0)
_domains = itertools.count(20 + 40 * _worker)


@pytest.fixture
def domain_id() -> int:
    domain = next(_domains)
    assert domain < 20 + 40 * (_worker + 1), "this worker ran out of ROS domains"
    return domain


def launch(scenario, *args, domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run scripts' launcher on `scenario` on its own domain; returns the finished process."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([sys.executable, "-m", "sync_tools.launch", str(scenario), *map(str, args)],
                          env=env, capture_output=True, text=True, timeout=timeout)
