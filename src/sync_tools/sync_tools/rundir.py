"""The run directory the launcher writes beside a bag (`.<bag>.run/`) or under runs/.

scenario.yaml    the scenario as given, with --set applied
run_spec.json    the resolved spec every node reads its part of (with the start check's data)
params.yaml      the ROS 2 parameter file of the nodes
check.txt        the start check's report (conditions, sampled loop, in-process run)
status/<node>.yaml  each node's final status (state, detail, exit code, messages dropped)
abandoned.yaml   the agents the planner abandoned (agent, from_step, reason), if any
outcome.yaml     how the run ended (`write_outcome`): also in a recorded bag's metadata.yaml
secret           the run's command key (0600; deleted when the run ends)
"""

from __future__ import annotations

from pathlib import Path

import yaml

RUN_SPEC_FILE = "run_spec.json"
CHECK_FILE = "check.txt"
STATUS_DIR = "status"
ABANDONED_FILE = "abandoned.yaml"
OUTCOME_FILE = "outcome.yaml"
SECRET_FILE = "secret"


def recorded_run_dir(bag_dir: Path) -> Path:
    """Where a recorded run's files go: `.<bag name>.run` beside the bag."""
    return bag_dir.parent / f".{bag_dir.name}.run"


def final_statuses(run_dir: Path) -> list[dict]:
    """The nodes' final statuses (`GraphNode.finish`), root causes first.

    A node that failed for its own reason comes before one that failed because another did, whose
    detail reads "... failed: ...".
    """
    found = [yaml.safe_load(p.read_text()) for p in sorted((Path(run_dir) / STATUS_DIR).glob("*.yaml"))]
    return sorted((s for s in found if s), key=lambda s: (s["state"] != "FAILED", " failed: " in s["detail"]))


def abandoned(run_dir: Path) -> list[dict]:
    """The planner's record of abandonments ({agent, from_step, reason, readmitted_at}), empty if none.

    readmitted_at is the step a readmitted agent was taken back from, None while it is abandoned.
    """
    path = Path(run_dir) / ABANDONED_FILE
    try:
        return yaml.safe_load(path.read_text()) or []
    except (OSError, yaml.YAMLError):
        return []


def write_outcome(run_dir: Path, outcome: dict) -> None:
    """Write how the run ended into outcome.yaml.

    `outcome` is {outcome: done|degraded|failed|interrupted, reason, degraded (its reasons), run_id,
    domain, recording: complete|cut|none, nodes: {node: {exit_code, state, detail, dropped}}}.
    """
    (Path(run_dir) / OUTCOME_FILE).write_text(yaml.safe_dump(outcome, sort_keys=False))


def read_outcome(run_dir: Path) -> dict | None:
    """The outcome `write_outcome` wrote, None if there is none or it is unreadable."""
    try:
        return yaml.safe_load((Path(run_dir) / OUTCOME_FILE).read_text())
    except (OSError, yaml.YAMLError):
        return None
