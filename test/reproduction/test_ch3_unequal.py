"""Ch.3 with unequal c (README "Unequal c"): c = (1, 2, 1.33), the book's line plan for displacements
6.28, 3.14, 4.71 rad. In the book's form the sampled loop is unstable and the graph run fails by the
run-time watch (test/graph/test_run_guarantees.py); normalized (alpha_i = alpha / c_i) the start
check calls it stable, and synchronization beats PD again, as with equal c (1.75x there). The
normalized run goes through the graph (its bag and the check's report beside it), PD in process
(the graph equals the reference bit for bit, test_graph.py)."""

import pytest

from support import SCENARIOS, record_runs
from sync_tools.reference import run_reference
from sync_tools.report import metrics
from sync_tools.rundir import CHECK_FILE, recorded_run_dir
from sync_tools.runs import run_from_bag
from sync_tools.scenario import load


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    bag = record_runs(
        tmp_path_factory.mktemp("ch3_unequal"), {"normalized": (SCENARIOS / "ch3_unequal_normalized.yaml", [], 222)}
    )["normalized"]
    return {
        "normalized": (run_from_bag(bag), (recorded_run_dir(bag) / CHECK_FILE).read_text()),
        "pd": (run_reference(load(SCENARIOS / "ch3_unequal_pd.yaml")), None),
    }


def test_the_check_calls_the_normalized_loop_stable(runs):
    report = runs["normalized"][1]
    assert "sampled loop: spectral radius 0.845" in report and ": stable" in report
    assert "in-process run: 1600 steps with the run-time watch on, nothing found" in report


def test_normalized_synchronization_beats_pd_on_unequal_c(runs):
    ratio = metrics(runs["pd"][0]).peak_eps.max() / metrics(runs["normalized"][0]).peak_eps.max()
    assert ratio > 1.3, f"PD / normalized sync peak |eps| = {ratio:.2f}"
    assert metrics(runs["normalized"][0]).final_eps.max() < 1e-3
