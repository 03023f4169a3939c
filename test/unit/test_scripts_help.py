"""Every user script in scripts/ answers --help with its usage and exit 0, doing nothing else, and
refuses an unknown option with one error line and a non-zero exit.

"Nothing else" is checked where a script would leave traces: its working directory (a temporary
one), the bags/ tree (demo.sh and make_example_bags.sh write there) and the time it takes (a
bench or demo run takes minutes; help, with the bootstrap's warm check, about a second).
"""

import os
import subprocess
import time

import pytest

from support import ROOT

SCRIPTS = [
    "bag.sh",
    "bench.sh",
    "demo.sh",
    "launch.sh",
    "make_example_bags.sh",
    "record.sh",
    "replay.sh",
    "report.sh",
    "test.sh",
    "synctl",
    "analyze.sh",
]
# Generous: the bootstrap's warm check may wait for another bootstrap of this work tree (its lock).
HELP_S = 60.0


@pytest.fixture(scope="module", autouse=True)
def bootstrapped():
    """Bring the venv up to date first, so that no script's help pays for a rebuild (after a change
    of the requirements or of src/sync_msgs) and only its own time is measured."""
    subprocess.run(
        [str(ROOT / "scripts" / "bootstrap.sh")],
        env=dict(os.environ, BOOTSTRAP_QUIET="1"),
        check=True,
        capture_output=True,
        timeout=900,
    )


def _tree(directory):
    """Every path under `directory` with its modification time: a created, removed or rewritten
    file or directory changes it."""
    return {str(p): p.stat().st_mtime_ns for p in directory.rglob("*")} if directory.exists() else {}


def _run(script, *args, cwd, domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    t0 = time.monotonic()
    done = subprocess.run(
        [str(ROOT / "scripts" / script), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )
    return done, time.monotonic() - t0


@pytest.mark.parametrize("script", SCRIPTS)
def test_help_prints_usage_and_does_nothing_else(script, tmp_path, domain_id):
    bags = _tree(ROOT / "bags")
    done, took = _run(script, "--help", cwd=tmp_path, domain=domain_id)
    assert done.returncode == 0, done.stderr
    assert "usage" in done.stdout.lower(), done.stdout
    assert "error" not in done.stderr.lower(), done.stderr
    assert took < HELP_S, f"{script} --help took {took:.1f} s: it ran more than its help"
    assert list(tmp_path.iterdir()) == []
    assert _tree(ROOT / "bags") == bags, f"{script} --help changed bags/"


@pytest.mark.parametrize("script", SCRIPTS)
def test_an_unknown_option_is_one_error_line_and_a_failure(script, tmp_path, domain_id):
    bags = _tree(ROOT / "bags")
    done, took = _run(script, "--no-such-option", cwd=tmp_path, domain=domain_id)
    assert done.returncode != 0
    assert done.stdout == ""
    errors = [line for line in done.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1, done.stderr
    assert took < HELP_S and list(tmp_path.iterdir()) == [] and _tree(ROOT / "bags") == bags
