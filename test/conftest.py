"""Shared test setup: the ROS environment, one ROS_DOMAIN_ID per graph test, and the machine's share.

Graph tests run in parallel (pytest-xdist); each takes a domain no other test uses at the same
time: 20 + 40 * worker + a per-worker counter modulo 40 (Fast DDS accepts domains up to 232).
Module-scoped graph runs use fixed domains from 200 up.

What a module may run beside, by its marker (two locks in the session's temporary directory):

- `exclusive` (the realtime 20-robot graph, the load test): nothing else at all; beside other work
  its realtime loops would miss their deadlines.
- `heavy` (the lockstep 20-robot graph, the colcon build, the sweep's process pool): no other
  graph, whose realtime nodes it would starve, but in-process tests, which have no deadline.
- `inprocess` (and every unit test): no ROS graph; runs beside anything but an exclusive module.
- any other module: a graph; beside other graphs and in-process tests.

The order (test.sh: --dist loadgroup --no-loadscope-reorder): the exclusive and heavy modules
first, as one group that one worker takes (so two of them never wait for each other while the
other worker idles), exclusive ones first; the in-process and unit modules next, which the other
worker runs beside the heavy ones; the graph modules last. Every other module is its own group,
so a module's shared graph runs stay on one worker as with loadfile.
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
ALONE_GROUP = "exclusive and heavy modules"


@pytest.fixture
def domain_id() -> int:
    # A worker runs its tests one after another and each test's processes are gone when it ends,
    # so the worker's 40 domains are taken in turn, round and round.
    return 20 + 40 * _worker + next(_domains) % 40


def _kind(item) -> str:
    """exclusive, heavy, inprocess or graph: what the item's module may run beside (docstring)."""
    for kind in ("exclusive", "heavy", "inprocess"):
        if item.get_closest_marker(kind) is not None:
            return kind
    return "inprocess" if "unit" in item.path.parts else "graph"


def pytest_collection_modifyitems(items):
    rank = {"exclusive": 0, "heavy": 1, "inprocess": 2, "graph": 3}
    kinds = {item: _kind(item) for item in items}
    for item, kind in kinds.items():
        # The fast tier (test.sh --fast): every test without a ROS graph, the unit tests included.
        if kind == "inprocess":
            item.add_marker(pytest.mark.fast)
        alone = kind in ("exclusive", "heavy")
        item.add_marker(pytest.mark.xdist_group(ALONE_GROUP if alone else str(item.path)))
    items.sort(key=lambda item: rank[kinds[item]])  # stable: the collection's order within a kind


def pytest_configure(config):
    for line in (
        "exclusive: the module runs with no other test module of the session at once",
        "heavy: the module runs beside no other graph module, only beside in-process ones",
        "inprocess: the module starts no ROS graph (unit tests are in-process by their folder)",
        "fast: in the fast tier (test.sh --fast): no node graph, seconds each",
    ):
        config.addinivalue_line("markers", line)


@pytest.fixture(scope="module", autouse=True)
def machine_share(request, tmp_path_factory):
    """The module's locks for its span, by its kind (module docstring): `machine.lock` exclusive for
    an exclusive module, else shared; `graphs.lock` exclusive for an exclusive or heavy module,
    shared for a graph module, not taken by an in-process one. The lock files are in the session's
    temporary directory, which every worker shares (and pytest prunes)."""
    base = tmp_path_factory.getbasetemp()
    session = base.parent if "PYTEST_XDIST_WORKER" in os.environ else base
    kind = _kind(request.node)
    with open(session / "machine.lock", "a") as machine, open(session / "graphs.lock", "a") as graphs:
        fcntl.flock(machine, fcntl.LOCK_EX if kind == "exclusive" else fcntl.LOCK_SH)
        if kind != "inprocess":
            fcntl.flock(graphs, fcntl.LOCK_EX if kind in ("exclusive", "heavy") else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(graphs, fcntl.LOCK_UN)
            fcntl.flock(machine, fcntl.LOCK_UN)
