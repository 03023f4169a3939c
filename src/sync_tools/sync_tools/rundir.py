"""The run directory the launcher writes beside a bag (`.<bag>.run/`) or under runs/.

    scenario.yaml    the scenario as given, with --set applied
    run_spec.json    the resolved spec every node reads its part of (with the start check's data)
    params.yaml      the ROS 2 parameter file of the nodes
    check.txt        the start check's report (conditions, sampled loop, in-process run)
    status/<node>.yaml  each node's final status (state, detail, exit code)
    abandoned.yaml   the agents the planner abandoned (agent, from_step, reason), if any
"""
from __future__ import annotations

from pathlib import Path

import yaml

RUN_SPEC_FILE = "run_spec.json"
CHECK_FILE = "check.txt"
STATUS_DIR = "status"
ABANDONED_FILE = "abandoned.yaml"


def recorded_run_dir(bag_dir: Path) -> Path:
    """Where a recorded run's files go: `.<bag name>.run` beside the bag."""
    return bag_dir.parent / f".{bag_dir.name}.run"


def final_statuses(run_dir: Path) -> list[dict]:
    """The nodes' final statuses (GraphNode.finish), root causes first: a node that failed for its
    own reason before one that failed because another did ("... failed: ...")."""
    found = [yaml.safe_load(p.read_text()) for p in sorted((Path(run_dir) / STATUS_DIR).glob("*.yaml"))]
    return sorted((s for s in found if s), key=lambda s: (s["state"] != "FAILED", " failed: " in s["detail"]))


def abandoned(run_dir: Path) -> list[dict]:
    """The planner's record of abandoned agents ({agent, from_step, reason}), empty if none."""
    path = Path(run_dir) / ABANDONED_FILE
    try:
        return yaml.safe_load(path.read_text()) or []
    except (OSError, yaml.YAMLError):
        return []
