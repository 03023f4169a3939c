"""The report's metrics on synthetic runs with hand-computed answers, and its handling of bad bags."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sync_msgs.msg import SyncError

from sync_tools.bag.writer import BagWriter
from sync_tools.report import ROUNDOFF_REL, Report, main, metrics, ratio_table, ratios, settling_time
from sync_tools.runs import Run, load_bag

STEPS, DT = 100, 0.01
T = np.arange(STEPS) * DT


def _run(e, w=None):
    e = np.asarray(e, dtype=float)
    w = e.copy() if w is None else np.asarray(w, dtype=float)
    nan = np.full_like(e, np.nan)
    return Run(t=np.arange(e.shape[0]) * DT, q=nan, x_d=nan, e=e, w=w, w_dot=nan, z=nan, tau=nan)


@pytest.fixture
def run():
    """Agent 1: pulses 3, -4, 0.3 at steps 10, 20, 30, else 0. Agent 2: 1 until step 97, then 0
    (leaves its band in the run's last 5 %). Agent 3: 1 until step 50, then a held offset 0.2.
    w is constant: 1, 3, 0, so eps = w_i - w_{i+1} = -2, 3, -1 on the closed ring."""
    e = np.zeros((STEPS, 3))
    e[[10, 20, 30], 0] = [3.0, -4.0, 0.3]
    e[:97, 1] = 1.0
    e[:50, 2], e[50:, 2] = 1.0, 0.2
    w = np.tile([1.0, 3.0, 0.0], (STEPS, 1))
    return _run(e, w)


def test_peak_rms_and_final_values(run):
    m = metrics(run)
    np.testing.assert_allclose(m.peak_e, [4.0, 1.0, 1.0])
    np.testing.assert_allclose(
        m.rms_e, [math.sqrt((9 + 16 + 0.09) / 100), math.sqrt(97 / 100), math.sqrt((50 + 50 * 0.04) / 100)]
    )
    np.testing.assert_allclose(m.final_e, [0.0, 0.0, 0.2])


def test_eps_is_recomputed_from_the_neighbours_w(run):
    closed, chain = metrics(run, topology=True), metrics(run, topology=False)
    np.testing.assert_allclose(closed.peak_eps, [2.0, 3.0, 1.0])
    np.testing.assert_allclose(closed.rms_eps, [2.0, 3.0, 1.0])
    # Open chain (book Fig 2.9): eps_n := 0.
    np.testing.assert_allclose(chain.peak_eps, [2.0, 3.0, 0.0])


def test_settling_about_the_final_value(run):
    m = metrics(run)
    # Agent 1: 2 % of its peak 4 is 0.08; it last leaves that band at step 30, so t_s = t[31].
    # Agent 2 leaves it at step 96, inside the run's last 5 %: not settled. Agent 3 settles onto
    # its held offset 0.2 at step 50 (last outside: 49).
    np.testing.assert_allclose(m.settle_e, [0.31, np.nan, 0.50])
    # Constant eps never leaves its band: settled from the start.
    np.testing.assert_allclose(m.settle_eps, [0.0, 0.0, 0.0])
    # An absolute band of 0.5 ignores the 0.3 pulse: agent 1 settles after the -4 at step 20.
    assert metrics(run, band=0.5).settle_e[0] == pytest.approx(0.21)
    # Relative bands: 5 % of 4 = 0.2 still sees the 0.3 pulse, 10 % = 0.4 does not.
    assert metrics(run, band_percent=5.0).settle_e[0] == pytest.approx(0.31)
    assert metrics(run, band_percent=10.0).settle_e[0] == pytest.approx(0.21)


def test_summary_row_is_max_of_peaks_and_mean_of_rms(run):
    m = metrics(run)
    s = m.summary()
    assert s["peak_e"] == 4.0 and s["peak_eps"] == 3.0
    assert s["rms_e"] == pytest.approx(np.mean(m.rms_e)) and s["rms_eps"] == pytest.approx(2.0)
    assert math.isnan(s["settle_e"])  # one agent did not settle, so neither did the ring


def test_many_dof_agents_take_the_largest_component():
    e = np.zeros((STEPS, 2, 2))
    e[5, 0] = [0.5, -2.0]
    e[7, 1] = [1.0, 0.0]
    m = metrics(_run(e))
    np.testing.assert_allclose(m.peak_e, [2.0, 1.0])
    np.testing.assert_allclose(m.rms_e, [math.sqrt(4.25 / 200), math.sqrt(1 / 200)])
    np.testing.assert_allclose(settling_time(T, e, np.array([0.1, 0.1])), [0.06, 0.08])


def test_ratios_to_the_reference(run):
    reference = metrics(run)
    worse = metrics(_run(run.e * 1.75, run.w * 1.75))
    r = ratios(worse, reference)
    for name in ("peak_e", "rms_e", "peak_eps", "rms_eps"):
        assert r["all"][name] == pytest.approx(1.75)
        assert [a[name] for a in r["agents"]] == pytest.approx([1.75] * 3)
    assert r["agents"][0]["settle_e"] == pytest.approx(1.0)
    # No ratio to a zero (agent 1's final e) or to an unsettled reference (agent 2's t_s).
    assert math.isnan(r["agents"][0]["final_e"]) and math.isnan(r["agents"][1]["settle_e"])


def _converging(final, peak=0.1):
    """Three agents whose e and w = e jump to `peak` at step 0 and end at `final` from step 50 on;
    so |e(T)| = final for every agent and |eps(T)| = 0 on the ring."""
    e = np.full((STEPS, 3), float(final))
    e[:50] = peak
    e[0] = [peak, 2 * peak, 3 * peak]
    return _run(e)


def test_ratios_of_round_off_values_are_undefined():
    # Both runs converge to rounding: |e(T)| of 1e-12 against 1e-21 is no 1e9-fold difference.
    reference, other = metrics(_converging(1e-21)), metrics(_converging(1e-12))
    r = ratios(other, reference)
    assert math.isnan(r["all"]["final_e"]) and all(math.isnan(a["final_e"]) for a in r["agents"])
    # Values well above the floor (peaks, RMS) keep their ratios.
    assert r["all"]["peak_e"] == pytest.approx(1.0) and r["all"]["rms_e"] == pytest.approx(1.0)
    # One value at round-off is enough: 1e-3 against 1e-21 is not a ratio of errors either.
    assert math.isnan(ratios(metrics(_converging(1e-3)), reference)["all"]["final_e"])
    # The floor is relative to the largest peak of e (0.3 here) over both runs: just above it counts.
    floor = ROUNDOFF_REL * 0.3
    r = ratios(metrics(_converging(4 * floor)), metrics(_converging(2 * floor)))
    assert r["all"]["final_e"] == pytest.approx(2.0)
    assert math.isnan(ratios(metrics(_converging(4 * floor)), metrics(_converging(0.5 * floor)))["all"]["final_e"])


def test_round_off_ratios_show_a_dash_in_the_table_and_null_in_json(tmp_path, capsys):
    reference, other = metrics(_converging(1e-21)), metrics(_converging(1e-12))
    text = ratio_table([Report("ref", None, reference, {}), Report("other", None, other, {})])
    rows = [line.split() for line in text.splitlines() if line.startswith("other ")]
    assert len(rows) == 4 and all(row[4] == "—" and row[2] == "1.00×" for row in rows), text
    a = _write_bag(tmp_path / "a", e_of=lambda i, k: 0.1 * i if k < 20 else 1e-21)
    b = _write_bag(tmp_path / "b", e_of=lambda i, k: 0.1 * i if k < 20 else 1e-12)
    assert main([str(a), str(b), "--json", "--no-plots"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)["ratios"]
    assert entry["all"]["final_e"] is None and all(agent["final_e"] is None for agent in entry["agents"])
    assert entry["all"]["peak_e"] == pytest.approx(1.0)


def _sync_error(agent, step, e, w, eps=0.0):
    msg = SyncError(agent=agent, step=step, e=[e], w=[w], w_dot=[0.0], eps=[eps], z=[0.0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(step * 10_000_000, 1_000_000_000)
    return msg


def _write_bag(directory, steps=40, flush_every=None, close=True, e_of=lambda i, k: 0.001 * i):
    """Three agents; agent i has e = e_of(i, k) (default 0.001 i) and w = 2 e at step k, eps field
    garbage (9.0)."""
    bag = BagWriter(directory)
    for i in (1, 2, 3):
        bag.add_topic(f"/agent_{i}/sync_error", "sync_msgs/msg/SyncError")
    for k in range(steps):
        for i in (1, 2, 3):
            e = e_of(i, k)
            data = serialize_message(_sync_error(i, k, e, 2 * e, eps=9.0))
            bag.write(f"/agent_{i}/sync_error", data, 1000 + 3 * k + i, 1000 + 3 * k + i)
        if flush_every and (k + 1) % flush_every == 0:
            bag.flush()
    if close:
        bag.close()
    return directory


def test_report_json_of_a_bag_uses_w_not_the_published_eps(tmp_path, capsys):
    bag = _write_bag(tmp_path / "synthetic")
    assert main([str(bag), "--json", "--no-plots"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (entry,) = doc["bags"]
    assert entry["steps"] == 40 and entry["n"] == 3 and entry["dt_s"] == pytest.approx(0.01)
    assert entry["unit"] == "state units"  # no resolved scenario beside the bag
    # eps = w_i - w_{i+1}: 0.002 - 0.004, 0.004 - 0.006, 0.006 - 0.002.
    assert [a["peak_eps"] for a in entry["agents"]] == pytest.approx([0.002, 0.002, 0.004])
    assert [a["peak_e"] for a in entry["agents"]] == pytest.approx([0.001, 0.002, 0.003])
    assert doc["ratios"] == [] and doc["reference"] == "synthetic"


def test_ratio_view_names_the_reference(tmp_path, capsys):
    a, b = _write_bag(tmp_path / "a"), _write_bag(tmp_path / "b")
    assert main([str(a), str(b), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "Ratios to the reference (the first bag) a" in out
    # Rows of bag b: agents 1-3 and all; column 5 is peak |eps|.
    assert [line.split()[5] for line in out.splitlines() if line.startswith("b ") and "×" in line] == ["1.00×"] * 4


def _report(*args):
    return subprocess.run(
        [sys.executable, "-m", "sync_tools.report", *map(str, args)], capture_output=True, text=True, timeout=60
    )


@pytest.mark.parametrize(
    "case, reason",
    [
        ("missing", "no such file or directory"),
        ("empty_dir", "not a rosbag2 bag: no .mcap file in it"),
        ("text_file", "is not an MCAP file"),
        ("no_sync_error", "no /agent_1..n/sync_error topics"),
    ],
)
def test_bad_input_is_one_error_line_and_exit_1(tmp_path, case, reason):
    path = tmp_path / case
    if case == "empty_dir":
        path.mkdir()
    elif case == "text_file":
        path.write_text("not a bag\n")
    elif case == "no_sync_error":
        with BagWriter(path) as bag:
            bag.add_topic("/chatter", "sync_msgs/msg/SyncError")
            bag.write("/chatter", serialize_message(_sync_error(1, 0, 0.0, 0.0)), 1, 1)
    done = _report(path, "--no-plots")
    assert done.returncode == 1
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"report: error: {path}: ") and reason in lines[0], done.stderr


def test_bad_band_is_refused_with_its_range(tmp_path):
    done = _report(tmp_path, "--band-percent", "90")
    assert done.returncode == 2 and "outside the allowed range [0.01, 50]" in done.stderr


def test_killed_bag_is_reported_with_a_warning(tmp_path):
    # A writer that never closes: the 20 steps after the last flush are still in its memory, as
    # with a SIGKILLed recorder; the 8 completed chunks of 50 steps each are on disk.
    bag = _write_bag(tmp_path / "killed", steps=420, flush_every=50, close=False)
    loaded = load_bag(bag)
    assert loaded.run.t.size == 400 and not loaded.complete
    done = _report(bag, "--no-plots")
    assert done.returncode == 0, done.stderr
    assert "warning" in done.stderr and "did not close this bag" in done.stderr
    assert "read 1200 messages" in done.stderr
