"""Helpers for graph tests (imported by name; conftest.py holds the fixtures)."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def launch(scenario, *args, domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run the launcher on `scenario` on its own ROS domain; returns the finished process."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([sys.executable, "-m", "sync_tools.launch", str(scenario), *map(str, args)],
                          env=env, capture_output=True, text=True, timeout=timeout)
