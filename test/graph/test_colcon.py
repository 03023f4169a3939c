"""The colcon path: `scripts/colcon_build.sh` builds a copy of src/ into an install prefix, and a shell
that sources only that prefix's setup.bash runs the graph from the installed executables, loads the
installed sync_msgs libraries in every process (not the venv's copy, whatever the hash seed), and
records the same run as the source tree's `launch.sh`.

Marked exclusive: the build keeps both cores busy for about 30 s, which would starve other
modules' realtime graphs.
"""

import json
import os
import re
import shlex
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from support import ROOT, SCENARIOS
from sync_tools.runs import run_from_bag

pytestmark = pytest.mark.heavy  # the build keeps both cores busy: no graph beside it (conftest)

VENV = ROOT / ".venv"
SCENARIO = SCENARIOS / "ch3_tracking_sync.yaml"
SHORT = ["--set", "duration=0.2"]
# The variables a sourced env.sh or install/setup.bash sets: stripped, so that each shell below
# starts as a user's new terminal would.
OVERLAY_VARS = (
    "AMENT_PREFIX_PATH",
    "CMAKE_PREFIX_PATH",
    "COLCON_PREFIX_PATH",
    "LD_LIBRARY_PATH",
    "PYTHONPATH",
    "VIRTUAL_ENV",
    "SYNC_ROOT",
    "_ROS_WHEELS_BOOTSTRAP_COMPLETE",
)
# The console scripts the setup.py files declare, by the module the launcher runs with `python -m`.
EXECUTABLES = {
    "sync_control.nodes.agent": "sync_control/lib/sync_control/controller",
    "sync_control.nodes.planner": "sync_control/lib/sync_control/planner",
    "sync_sim.nodes.sim": "sync_sim/lib/sync_sim/sim",
    "sync_tools.bag.recorder": "sync_tools/lib/sync_tools/recorder",
}

# The launcher from the install prefix, starting each child as the installed executable instead of
# `python -m MODULE`, and sampling each child's /proc/PID/maps for the sync_msgs libraries it loaded.
# argv: PREFIX REPORT LAUNCHER-ARGS...
DRIVER = r"""
import json, os, sys, threading, time
import sync_tools.launch as launch
prefix, report = sys.argv[1], sys.argv[2]
executables = json.loads(os.environ["TEST_COLCON_EXECUTABLES"])
processes, samplers = {}, []

def sample(proc, seen):
    while proc.poll() is None:
        try:
            with open(f"/proc/{proc.pid}/maps") as maps:
                found = {line.split()[-1] for line in maps if "sync_msgs" in line and ".so" in line}
        except OSError:
            break
        seen.update(found)
        time.sleep(0.02)

assert hasattr(launch, "_child"), "the launcher no longer starts its children through _child"
start = launch._child

def installed_child(command):
    if command[:2] != [sys.executable, "-m"] or command[2] not in executables:
        raise AssertionError(f"not a node or recorder command: {command}")
    executable = os.path.join(prefix, executables[command[2]])
    proc = start([executable, *command[3:]])
    seen = set()
    processes[str(proc.pid)] = {"executable": executable, "libraries": seen}
    samplers.append(threading.Thread(target=sample, args=(proc, seen), daemon=True))
    samplers[-1].start()
    return proc

launch._child = installed_child
try:
    code = launch.main(sys.argv[3:])
finally:
    for thread in samplers:
        thread.join(timeout=2.0)
    with open(report, "w") as out:
        json.dump({"launch": launch.__file__, "processes": {pid: {**p, "libraries": sorted(p["libraries"])}
                                                              for pid, p in processes.items()}}, out)
sys.exit(code)
"""

# In one process of the installed shell: where the packages come from, and which sync_msgs
# libraries a publisher of a sync_msgs type maps. argv: DOMAIN
PROBE = r"""
import json, sys
import rclpy
import sync_control, sync_msgs, sync_sim, sync_tools
from sync_msgs.msg import SyncError
context = rclpy.Context()
rclpy.init(context=context, domain_id=int(sys.argv[1]))
node = rclpy.create_node("colcon_probe", context=context)
node.create_publisher(SyncError, "colcon_probe", 1)
with open("/proc/self/maps") as maps:
    libraries = sorted({line.split()[-1] for line in maps if "sync_msgs" in line and ".so" in line})
node.destroy_node()
rclpy.shutdown(context=context)
print(json.dumps({"modules": [m.__file__ for m in (sync_control, sync_msgs, sync_sim, sync_tools)],
                  "libraries": libraries}))
"""


def plain_env(**extra) -> dict:
    """The test's environment as a new terminal's: no venv, no overlay (other variables, e.g.
    OPENBLAS_*, kept so both runs compute alike)."""
    env = {k: v for k, v in os.environ.items() if k not in OVERLAY_VARS}
    ours = {str(VENV / "bin"), str(ROOT / "scripts")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "/usr/bin:/bin").split(os.pathsep) if p not in ours)
    env.update(extra)
    return env


def sourced(script: Path, env: dict) -> dict:
    """The environment of a bash that sourced `script` (and nothing else) from `env`."""
    done = subprocess.run(
        ["bash", "-c", f"source {shlex.quote(str(script))} >&2 && env -0"], env=env, capture_output=True, timeout=60
    )
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    return dict(item.split("=", 1) for item in done.stdout.decode().split("\0") if "=" in item)


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    """A colcon build of a copy of src/ (so concurrent edits cannot reach it mid-build), from the repo
    root with colcon.meta, into a temporary build, install and log base; the install prefix."""
    base = tmp_path_factory.mktemp("colcon")
    shutil.copytree(
        ROOT / "src",
        base / "src",
        ignore=shutil.ignore_patterns("*.egg-info", "__pycache__", "build", "install", "log"),
    )
    t0 = time.monotonic()
    done = subprocess.run(
        [
            str(ROOT / "scripts" / "colcon_build.sh"),
            "--base-paths",
            str(base / "src"),
            "--build-base",
            str(base / "build"),
            "--install-base",
            str(base / "install"),
            "--event-handlers",
            "console_direct-",
            "console_cohesion-",
        ],
        cwd=base,
        env=plain_env(COLCON_LOG_PATH=str(base / "log")),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, (done.stdout + done.stderr)[-4000:]
    assert "5 packages finished" in done.stdout, done.stdout[-2000:]
    print(f"colcon build: {time.monotonic() - t0:.1f} s")
    return base / "install"


def installed_env(install: Path, domain: int, **extra) -> dict:
    env = sourced(install / "setup.bash", plain_env(ROS_DOMAIN_ID=str(domain), **extra))
    # setup.bash alone chains the venv (.venv/local_setup.bash -> env.sh) beneath the overlay.
    ament = env["AMENT_PREFIX_PATH"].split(os.pathsep)
    assert ament[-1] == str(VENV) and str(install / "sync_msgs") in ament, ament
    assert shutil.which("python", path=env["PATH"]) == str(VENV / "bin" / "python")
    return env


def assert_installed(libraries: list[str], install: Path, where: str) -> None:
    assert libraries, f"{where}: no sync_msgs library loaded"
    assert any(Path(lib).name == "libsync_msgs__rosidl_typesupport_c.so" for lib in libraries), (where, libraries)
    outside = [lib for lib in libraries if not lib.startswith(str(install) + os.sep)]
    assert not outside, f"{where}: sync_msgs libraries from outside {install}: {outside}"


def test_installed_sync_msgs_libraries_load_in_every_process_whatever_the_hash_seed(install, domain_id):
    # The wheels' hook reorders LD_LIBRARY_PATH through a set, so the order changed with the hash
    # seed (seeds 1, 4 and 5 put the venv first); start from the wrong order, too.
    for seed in range(1, 7):
        env = installed_env(
            install,
            domain_id,
            PYTHONHASHSEED=str(seed),
            LD_LIBRARY_PATH=f"{VENV / 'lib'}:{install / 'sync_msgs' / 'lib'}",
        )
        python = shutil.which("python", path=env["PATH"])
        done = subprocess.run(
            [python, "-c", PROBE, str(domain_id)], env=env, capture_output=True, text=True, timeout=60
        )
        assert done.returncode == 0, done.stderr[-2000:]
        probe = json.loads(done.stdout.strip().splitlines()[-1])
        for module in probe["modules"]:
            assert module.startswith(str(install) + os.sep), module
        assert_installed(probe["libraries"], install, f"PYTHONHASHSEED={seed}")


def test_colcon_installed_graph_runs_from_its_executables_and_equals_the_source_run(install, domain_id, tmp_path):
    for module, executable in EXECUTABLES.items():
        assert os.access(install / executable, os.X_OK), f"{module}: no installed {executable}"

    source_env = sourced(ROOT / "scripts" / "env.sh", plain_env(ROS_DOMAIN_ID=str(domain_id)))
    source = subprocess.run(
        [str(ROOT / "scripts" / "launch.sh"), str(SCENARIO), "--record", str(tmp_path / "source"), *SHORT],
        env=source_env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert source.returncode == 0, source.stderr[-2000:]

    env = installed_env(install, domain_id, TEST_COLCON_EXECUTABLES=json.dumps(EXECUTABLES))
    report = tmp_path / "installed.json"
    installed = subprocess.run(
        [
            shutil.which("python", path=env["PATH"]),
            "-c",
            DRIVER,
            str(install),
            str(report),
            str(SCENARIO),
            "--record",
            str(tmp_path / "installed"),
            *SHORT,
        ],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert installed.returncode == 0, installed.stderr[-2000:]

    started = json.loads(report.read_text())
    assert started["launch"].startswith(str(install) + os.sep), started["launch"]
    executables = sorted(p["executable"] for p in started["processes"].values())
    assert executables == sorted(
        str(install / EXECUTABLES[m])
        for m in ["sync_control.nodes.agent"] * 3
        + ["sync_control.nodes.planner", "sync_sim.nodes.sim", "sync_tools.bag.recorder"]
    )
    for p in started["processes"].values():
        assert_installed(p["libraries"], install, p["executable"])

    a, b = run_from_bag(tmp_path / "source"), run_from_bag(tmp_path / "installed")
    assert a.e.shape == (800, 3)
    for field in ("e", "w", "w_dot", "z", "tau", "q", "x_d"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    # The launcher's last line names the run and its steps, the same from both but for the bag and
    # the run's timing (rate, start-up).
    last = [
        re.sub(
            r" \(\d+ steps/s in layout .*? of which the check [\d.]+ s\)",
            "",
            done.stdout.strip().splitlines()[-1].replace(str(tmp_path / name), "BAG"),
        )
        for name, done in (("source", source), ("installed", installed))
    ]
    assert last[0] == last[1] and last[0].startswith("launch: ch3_tracking_sync: 800 steps done"), last
