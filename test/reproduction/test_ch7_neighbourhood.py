"""Book Ch.7 (Table 7.2) in process, next to the shipped runs (test_ch7.py asserts those; the
in-process reference is the graph bit for bit): what the coupling itself buys, nearby cases, and
where the claim stops."""

import numpy as np
import pytest
from test_ch7 import ROWS, rows

from support import SCENARIOS
from sync_tools.reference import Diverged, run_reference
from sync_tools.scenario import load

pytestmark = pytest.mark.inprocess  # no ROS graph (conftest)


@pytest.fixture(scope="module")
def sync():
    return rows("sync")


def test_ablation_the_coupling_buys_eps_and_the_platform_position(sync):
    """beta = k_eps = 0, every other gain equal: eps at least 3x larger (4.4-6.9x measured) and the
    platform position at least 2x (2.4-2.7x), the joints' errors about the same (the robust and
    feed-forward terms make those); the coupling costs some orientation (sync's phi 1.5x the
    ablation's), as Ch.6's coupling costs tangential error."""
    ablation = rows("ablation")
    assert np.min(ablation["eps"] / sync["eps"]) >= 3.0, ablation["eps"] / sync["eps"]
    assert min(ablation["x"] / sync["x"], ablation["y"] / sync["y"]) >= 2.0
    assert np.max(sync["q"]) < 1.2 * np.max(ablation["q"])
    assert ablation["phi"] < sync["phi"] < 2.0 * ablation["phi"]


def test_the_baselines_gap_is_learning_friction_and_coupling(sync):
    """The chain from the adaptive baseline to the synchronous law, one change at a time (joint
    rows): theta_hat(0) = the true [H, C] removes over half the adaptive law's error (learning
    during the lap); the robust term K^s against the Coulomb friction halves what is left (the
    ablation with and without K^s); the coupling then lowers joints 2 and 3 by a third and leaves the
    worst, joint 1, where it was (27.5 and 27.6 um)."""
    adaptive = rows("adaptive")["q"]
    calibrated = rows("adaptive", ["law.model.theta=[0.334, 0.105]"])["q"]
    without_robust = rows("ablation", ["law.gains.k_s=0.0"])["q"]
    ablation = rows("ablation")["q"]
    assert np.all(calibrated < 0.6 * adaptive), calibrated / adaptive
    assert np.all(ablation < 0.7 * without_robust), ablation / without_robust
    assert np.all(ablation < calibrated)
    assert np.all(sync["q"][1:] < 0.75 * ablation[1:]) and abs(sync["q"][0] / ablation[0] - 1.0) < 0.05


NEIGHBOURS = {
    # poses of our choice inside the workspace: other q^d, so other c_i = 1/q_i^d
    "another triangle": [
        "plan.poses=[[0.015, 0.020, 42.0], [0.055, 0.055, 46.0], [0.020, 0.060, 44.0], [0.015, 0.020, 42.0]]",
        "agents.0.initial.q=[0.033633965]",
        "agents.1.initial.q=[0.08457484]",
        "agents.2.initial.q=[0.08337674]",
    ],
    "twice the control period": ["dt=0.002"],
    "a faster task (0.5 m/s, 6 m/s^2)": ["plan.profile.speed=0.5", "plan.profile.accel=6.0"],
    # the BM200's 1,000-line encoder read in quadrature: 1.5 um of slider a count on the 6 mm lead
    "4,000-count motor encoders": [f"agents.{i}.sensor={{counts_per_rev: 4000}}" for i in range(3)],
}


@pytest.mark.parametrize("case", NEIGHBOURS)
def test_the_ordering_holds_next_to_the_shipped_runs(case):
    """Nearby cases: the synchronous law below the adaptive one on every row of Table 7.2."""
    sync, adaptive = (rows(law, NEIGHBOURS[case]) for law in ("sync", "adaptive"))
    for row in ROWS:
        assert np.all(sync[row] < adaptive[row]), (row, sync[row], adaptive[row])


def test_under_a_push_the_coupling_keeps_eps_but_spreads_the_joint_error():
    """A 1 A pulse on slider 2 for 50 ms: the synchronous law still holds eps and the platform
    position below the adaptive law's, but slider 1, undisturbed, follows slider 2 and errs more
    than under the adaptive law (the goal q_i / q_i^d equal makes the others yield): the ordering
    stops on that row (README)."""
    push = ["disturbances=[{agent: 2, start: 0.3, end: 0.35, amplitude: 1.0}]"]
    sync, adaptive = rows("sync", push), rows("adaptive", push)
    assert np.all(sync["eps"] < adaptive["eps"]) and sync["x"] < adaptive["x"] and sync["y"] < adaptive["y"]
    assert sync["q"][1] < adaptive["q"][1]
    assert sync["q"][0] > adaptive["q"][0]


def test_where_it_stops_a_long_control_period_and_the_books_own_gains(sync):
    """At 3 ms the loop is at its edge (errors 50x the shipped run's), at 4 ms it runs away; the
    book's printed 100 m/s^2 needs 33 A of the 10 A drives (the start check refuses it: K^s no longer
    covers Delta^H |q^d''|), and run anyway the sliders saturate, millimetres behind; Table 7.1's
    gains as printed, read in A, m, s, drive the sliders where the chain cannot close (the sim ends
    the run naming it)."""
    assert np.max(rows("sync", ["dt=0.003"])["q"]) > 20 * np.max(sync["q"])
    assert np.max(rows("sync", ["dt=0.004"])["q"]) > 5e-3
    assert np.min(rows("sync", ["plan.profile.accel=100.0"])["q"]) > 5e-3
    book = [
        "law.gains={beta: 0.15, lam: 0.06, k_eps: 0.01, k_r: 0.002, k_h: 0.014, k_c: 1.6, delta_h: 0.013, "
        "delta_c: 1.2, k_s: 1.4, robust_width: 0.21}",
        "allow_unproven=true",
    ]
    with pytest.raises(Diverged, match="the P-R-R mechanism cannot move on: forward kinematics"):
        run_reference(load(SCENARIOS / "ch7_prr_sync.yaml", book))
