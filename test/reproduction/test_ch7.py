"""Book Ch.7 (Sec 7.4, Table 7.2): the P-R-R planar parallel manipulator's triangle task, the
synchronous run through the real graph in lockstep, asserted from its bag (the in-process reference
equals it bit for bit, asserted here), the adaptive and PID baselines in process; the ablation, the
neighbourhood and where the claim stops are in test_ch7_neighbourhood.py, in process.

Table 7.2 (max |error| per row, PID / Slotine-Li adaptive / synchronous): platform X 0.679 / 0.672 /
0.412 mm, Y 0.818 / 0.810 / 0.376 mm, orientation 0.393 / 0.070 / 0.058 deg, joints 0.50-0.76 /
0.29-0.42 / 0.20-0.29 mm, eps 0.22-0.32 / 0.13-0.30 / 0.07-0.17: synchronous < adaptive < PID on
every row. Our plant (the closed chain, sync_sim.plants.parallel) and gains (README "Chapter 7")
give the ordering on every row; the magnitudes differ (README: why).
"""

import json

import numpy as np
import pytest

from support import SCENARIOS, record_runs
from sync_control.core.plans import build_plan
from sync_control.core.specs import thaw
from sync_tools import report
from sync_tools.platform_pose import platform_errors
from sync_tools.plots import write_plots
from sync_tools.reference import run_reference
from sync_tools.runs import load_bag
from sync_tools.scenario import load

GRAPH_RUNS = {"sync": 229}
IN_PROCESS = ("adaptive", "pid")
ROWS = ("x", "y", "phi", "q", "eps")


def table_7_2(run, errors) -> dict:
    """Table 7.2's rows of one run: max |error| of platform x, y (m), phi (deg), of each joint (m),
    of each eps_i (c = 1/q^d, so eps is dimensionless)."""
    peak = np.max(np.abs(errors.error), axis=0)
    return {
        "x": peak[0],
        "y": peak[1],
        "phi": np.degrees(peak[2]),
        "q": np.max(np.abs(run.e_true), axis=0).ravel(),
        "eps": np.max(np.abs(run.eps(true_state=True)), axis=0).ravel(),
    }


def rows(name: str, sets=()) -> dict:
    """Table 7.2's rows of scenario ch7_prr_<name> (with --set `sets`) run in process."""
    spec = load(SCENARIOS / f"ch7_prr_{name}.yaml", list(sets))
    run = run_reference(spec)
    return table_7_2(run, platform_errors(build_plan(thaw(spec.planner.plan), list(spec.planner.start)), run))


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    paths = record_runs(
        tmp_path_factory.mktemp("ch7"),
        {name: (SCENARIOS / f"ch7_prr_{name}.yaml", [], domain) for name, domain in GRAPH_RUNS.items()},
    )
    return {name: load_bag(path) for name, path in paths.items()}


@pytest.fixture(scope="module")
def table(bags):
    graph = {name: table_7_2(bag.run, bag.platform_errors) for name, bag in bags.items()}
    return {**graph, **{name: rows(name) for name in IN_PROCESS}}


def test_synchronous_beats_adaptive_beats_pid_on_every_row_of_table_7_2(table):
    """The book's ordering on all nine rows; ours with margins: the synchronous law's joint and
    platform-position errors at least 3x below the adaptive law's, its eps at least 10x, its
    orientation 1.5x (1.8x measured); the adaptive law's at least 2x below PID's (4x measured)."""
    sync, adaptive, pid = table["sync"], table["adaptive"], table["pid"]
    for row in ROWS:
        assert np.all(sync[row] < adaptive[row]) and np.all(adaptive[row] < pid[row]), (
            row,
            sync[row],
            adaptive[row],
            pid[row],
        )
    for row, factor in (("x", 3.0), ("y", 3.0), ("q", 3.0), ("eps", 10.0), ("phi", 1.5)):
        assert np.min(adaptive[row] / sync[row]) >= factor, (row, adaptive[row] / sync[row])
        assert np.min(pid[row] / adaptive[row]) >= 2.0, (row, pid[row] / adaptive[row])


def test_magnitudes_next_to_table_7_2(table):
    """Table 7.2 puts PID's joint errors at 0.50-0.76 mm: ours 0.3-3 mm. The synchronous law's are
    0.20-0.29 mm in the book and tens of um here (no encoder or amplifier noise, a calibrated model:
    README), asserted at 5-100 um, its platform position under 50 um, its orientation under 0.05 deg."""
    sync, pid = table["sync"], table["pid"]
    assert np.all((3e-4 < pid["q"]) & (pid["q"] < 3e-3)), pid["q"]
    assert np.all((5e-6 < sync["q"]) & (sync["q"] < 1e-4)), sync["q"]
    assert max(sync["x"], sync["y"]) < 5e-5 and sync["phi"] < 0.05, (sync["x"], sync["y"], sync["phi"])


def test_the_graph_run_is_the_in_process_reference_bit_for_bit(bags):
    run = run_reference(load(SCENARIOS / "ch7_prr_sync.yaml"))
    assert np.array_equal(bags["sync"].run.e, run.e)
    assert np.array_equal(bags["sync"].run.tau, run.tau)


def test_the_report_gives_the_platform_rows_and_draws_the_platform(bags, table, capsys, tmp_path):
    """report.sh --json: the platform section holds Table 7.2's platform rows and the singularity
    distances passed; the plots include the platform path and its pose error."""
    bag = bags["sync"]
    assert report.main([str(bag.path), "--json", "--no-plots"]) == 0
    platform = json.loads(capsys.readouterr().out)["bags"][0]["platform"]
    assert [platform["peak_x"], platform["peak_y"], platform["peak_phi_deg"]] == pytest.approx(
        [table["sync"]["x"], table["sync"]["y"], table["sync"]["phi"]], rel=1e-12
    )
    assert min(platform["min_singularity"]) > 0.4
    written = write_plots(bag, tmp_path, ["platform", "platform_errors", "contour"])
    assert sorted(written) == ["platform", "platform_errors"] and all(
        p.stat().st_size > 10_000 for p in written.values()
    )
