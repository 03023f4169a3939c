"""The sweeps' processes: a local pool resumed after a lost chunk, Ctrl-C of analyze.sh, and a real
Dask cluster (a scheduler and two workers, each its own process) that must give the local pool's
numbers bit for bit. `heavy` (conftest): these start up to five Python processes, which beside
another worker's realtime graphs would starve them of CPU."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from support import ROOT
from support import analysis_case as short
from sync_tools.analysis.sweep import SweepPlan, plan_for, run_sweep

pytestmark = pytest.mark.heavy  # a process pool on both cores: no graph beside it (conftest)


def test_a_stopped_sweep_resumes_and_another_plan_is_refused(tmp_path):
    plan = plan_for(short(), "friction.viscous", 0.0, 0.4, 0.1, chunk_size=2)
    first = run_sweep(plan, tmp_path / "s", workers=2, progress=False)
    (tmp_path / "s" / "chunks" / "0001.npz").unlink()  # as if stopped before chunk 1 finished
    stamp = (tmp_path / "s" / "chunks" / "0000.npz").stat().st_mtime_ns
    again = run_sweep(plan, tmp_path / "s", workers=2, progress=False)
    assert (tmp_path / "s" / "chunks" / "0000.npz").stat().st_mtime_ns == stamp  # kept, not redone
    assert np.array_equal(first["points"], again["points"]) and np.array_equal(first["lyapunov"], again["lyapunov"])
    manifest = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert manifest["plan"]["policy"] == "fresh" and manifest["versions"]["numpy"] == np.__version__
    other = plan_for(short(), "friction.viscous", 0.0, 0.4, 0.2)
    with pytest.raises(ValueError, match="holds another sweep"):
        run_sweep(other, tmp_path / "s", progress=False)


def test_ctrl_c_keeps_the_finished_chunks(tmp_path):
    """SIGINT to analyze.sh sweep after its first chunk: exit 130, the finished chunks stay, and a
    rerun computes only the rest (the kept files untouched). 17 chunks of about 0.3 s on one
    worker, so the signal lands seconds before the end even on a loaded machine (with 4 the sweep
    could finish first). That a resumed sweep's numbers are an uninterrupted one's:
    test_a_stopped_sweep_resumes_and_another_plan_is_refused."""
    out = tmp_path / "s"
    args = [
        sys.executable,
        "-m",
        "sync_tools.analysis.cli",
        "sweep",
        "opcl_swing",
        "--param",
        "friction.viscous",
        "--start",
        "0",
        "--stop",
        "1.6",
        "--step",
        "0.1",
        "--chunk",
        "1",
        "--workers",
        "1",
        "--no-plots",
        "--no-exponent",
        "--set",
        "friction.coulomb=0.5",
        "--out",
        str(out),
    ]
    config = tmp_path / "cases.yaml"
    config.write_text(yaml.safe_dump({"cases": {"opcl_swing": short(transient=10, sampled=5, steps=64)}}))
    args += ["--config", str(config)]
    proc = subprocess.Popen(args, cwd=ROOT, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list((out / "chunks").glob("0000.npz")) if out.exists() else True:
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    signalled = sorted(p.name for p in (out / "chunks").glob("*.npz"))  # finished when it was sent
    assert proc.wait(60) == 130, f"SIGINT sent with {signalled} finished\n{proc.stderr.read()}"
    kept = {p.name: p.read_bytes() for p in (out / "chunks").glob("*.npz")}
    assert kept and len(kept) < 17, sorted(kept)
    assert subprocess.run(args, cwd=ROOT, capture_output=True).returncode == 0
    assert all((out / "chunks" / name).read_bytes() == data for name, data in kept.items())
    assert len(list((out / "chunks").glob("*.npz"))) == 17
    assert len(np.load(out / "sweep.npz")["values"]) == 17


@pytest.fixture
def cluster(tmp_path):
    """A Dask scheduler and two single-thread workers, each its own process on this machine."""
    file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [
        subprocess.Popen(
            dask + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(file)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not file.exists() or not file.read_text().strip():
            assert time.monotonic() < deadline and procs[0].poll() is None, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--no-dashboard"],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in procs[::-1]:  # nothing of theirs outlives the test: their results are checked
            proc.kill()
            proc.wait(20)


def test_the_cluster_gives_the_local_pools_numbers_bit_for_bit(cluster, tmp_path):
    plan = plan_for(short(transient=3, sampled=4), "friction.viscous", 0.0, 0.5, 0.1, chunk_size=2)
    local = run_sweep(plan, tmp_path / "local", workers=2, progress=False)
    remote = run_sweep(plan, tmp_path / "remote", scheduler=cluster, progress=False)
    for key in ("points", "lyapunov", "lyapunov_trace", "final"):
        assert np.array_equal(local[key], remote[key]), key
    assert [r["regime"] for r in local["regimes"]] == [r["regime"] for r in remote["regimes"]]
    assert "tcp://127.0.0.1" in json.loads((tmp_path / "remote" / "manifest.json").read_text())["executor"]
    assert (
        isinstance(SweepPlan.from_json(plan.to_json()), SweepPlan) and Path(tmp_path / "remote" / "sweep.npz").exists()
    )
