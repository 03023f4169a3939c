"""Shared test setup: the ROS environment, one ROS_DOMAIN_ID per graph test, and the machine's share.

Graph tests run in parallel (pytest-xdist); each takes a domain no other test uses at the same
time: 20 + 40 * worker + a per-worker counter modulo 40 (Fast DDS accepts domains up to 232).
Module-scoped graph runs use fixed domains from 200 up.

A module marked `exclusive` (the 20-robot graphs: 23 processes on 2 cores) runs while no other
module of the session does; the others share the machine. Run beside another worker's graphs it
would starve them of CPU (their nodes then miss their exit grace or their realtime deadlines).

The order the workers take modules in (test.sh: --dist loadfile --no-loadscope-reorder): the
exclusive modules first, so none waits for a long module to end while the other worker idles; then
the graph, bag and reproduction modules (long, few tests); the unit modules last, short ones that
even out the two workers' ends.
"""

import fcntl
import itertools
import os
import sys

import pytest

# ament_index_python needs it (message definitions for bags); the wheels' bootstrapper does not set it.
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

_worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").lstrip("gw") or 0)
_domains = itertools.count()


@pytest.fixture
def domain_id() -> int:
    # A worker runs its tests one after another and each test's processes are gone when it ends,
    # so the worker's 40 domains are taken in turn, round and round.
    return 20 + 40 * _worker + next(_domains) % 40


def pytest_collection_modifyitems(items):
    # The fast tier (test.sh --fast): every unit test, and the modules that mark themselves fast
    # (in-process only, no node graph).
    for item in items:
        if "unit" in item.path.parts:
            item.add_marker(pytest.mark.fast)

    def rank(item) -> int:
        if item.get_closest_marker("exclusive") is not None:
            return 0
        return 2 if "unit" in item.path.parts else 1

    items.sort(key=rank)  # stable: the collection's order within a rank


def pytest_configure(config):
    config.addinivalue_line("markers", "exclusive: the module runs with no other test module of the session at once")
    config.addinivalue_line("markers", "fast: in the fast tier (test.sh --fast): no node graph, seconds each")


@pytest.fixture(scope="module", autouse=True)
def machine_share(request, tmp_path_factory):
    """An exclusive lock for the module's span if it is marked `exclusive`, else a shared one; the
    lock file is in the session's temporary directory, which every worker shares (and pytest prunes)."""
    base = tmp_path_factory.getbasetemp()
    session = base.parent if "PYTEST_XDIST_WORKER" in os.environ else base
    exclusive = request.node.get_closest_marker("exclusive") is not None
    with open(session / "machine.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
