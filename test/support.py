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


def start_launch(scenario, *args, domain: int, log: Path) -> subprocess.Popen:
    """Start the launcher on `scenario` in the background on its own ROS domain, its output (and its
    nodes') going to the file `log` so that no pipe fills up; stop it with launch.stop_process."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    with open(log, "w") as out:
        return subprocess.Popen([sys.executable, "-m", "sync_tools.launch", str(scenario), *map(str, args)],
                                env=env, stdout=out, stderr=subprocess.STDOUT, text=True)


def synctl(*args, domain: int, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run `synctl ARGS` on a ROS domain; returns the finished process (stdout, stderr, returncode)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([sys.executable, "-m", "sync_tools.synctl", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=timeout)
