"""Book Ch.8 in-process: formations of mobile robots, synchronous vs non-synchronous (same c_i).

The book gives no tables for Ch.8; its figures' envelopes (seeds/book-ch6-8.md §4) show the
synchronous formation error smaller than the non-synchronous one (Figs 8.5-8.6: ~8x in y; Figs
8.10-8.11 for the triangles) and errors converging once the final shape is reached. Asserted here
with the magnitudes our plants give (README "Ch. 8"), an ablation that shows where the reduction
comes from, and a nearby control period.
"""

import numpy as np
import pytest

from support import SCENARIOS
from sync_tools import check
from sync_tools.reference import run_reference
from sync_tools.scenario import load

pytestmark = pytest.mark.inprocess  # no ROS graph (conftest)


def peaks(name: str, *overrides: str) -> dict:
    """Peak |e| and |eps| for x and y over the run (m), and the largest |e| at the end."""
    run = run_reference(load(SCENARIOS / f"{name}.yaml", list(overrides)))
    eps = run.eps()
    return {
        "e_x": np.abs(run.e[:, :, 0]).max(),
        "e_y": np.abs(run.e[:, :, 1]).max(),
        "eps_x": np.abs(eps[:, :, 0]).max(),
        "eps_y": np.abs(eps[:, :, 1]).max(),
        "final_e": np.abs(run.e[-1, :, :2]).max(),
    }


@pytest.fixture(scope="module")
def superellipse():
    return {
        "sync": peaks("ch8_superellipse_sync"),
        "nonsync": peaks("ch8_superellipse_nonsync"),
        "beta_only": peaks("ch8_superellipse_sync", "law.gains.k_eps=0"),
        "k_eps_only": peaks("ch8_superellipse_sync", "law.gains.beta=0"),
    }


def test_20_robots_synchronous_control_holds_the_shape_better(superellipse):
    """§8.4, Figs 8.5-8.6: the formation error (eps) is smaller with synchronous control, in x and y
    (ours: 0.76x in x, 0.67x in y; the book's plots suggest ~2.5x and ~8x)."""
    sync, non = superellipse["sync"], superellipse["nonsync"]
    assert sync["eps_x"] < 0.85 * non["eps_x"] and sync["eps_y"] < 0.75 * non["eps_y"], (sync, non)
    # both converge once the shape settles (m(3 s) = 0.17, moving slowly): sub-millimetre at 3 s
    assert sync["final_e"] < 1e-3 and non["final_e"] < 1e-3
    # the price: the position errors are slightly larger (ours 1.13x), as coupling slows the fast robots
    assert sync["e_y"] < 1.25 * non["e_y"]


def test_20_robots_the_reduction_comes_from_beta(superellipse):
    """Ablation: beta alone gives the whole reduction; K_eps alone (beta = 0) changes nearly nothing."""
    sync, non = superellipse["sync"], superellipse["nonsync"]
    beta, k_eps = superellipse["beta_only"], superellipse["k_eps_only"]
    assert beta["eps_y"] == pytest.approx(sync["eps_y"], rel=0.05)
    assert k_eps["eps_y"] == pytest.approx(non["eps_y"], rel=0.05)


def test_20_robots_at_a_nearby_period():
    """The comparison at dt = 2 ms (the book's 5 ms is the scenario's)."""
    sync, non = peaks("ch8_superellipse_sync", "dt=0.002"), peaks("ch8_superellipse_nonsync", "dt=0.002")
    assert sync["eps_y"] < 0.75 * non["eps_y"] and sync["eps_x"] < 0.85 * non["eps_x"]


@pytest.mark.parametrize("dt", [0.2, 0.1])
def test_three_robots_on_growing_turning_triangles(dt):
    """§8.5 case 1 at the book's 200 ms (and 100 ms): the formation error is about half with
    synchronous control (Figs 8.10-8.11: ~0.5 m vs ~1-2 m); position errors ~0.5 m vs ~1 m in x."""
    sync, non = peaks("ch8_triangle_sync", f"dt={dt}"), peaks("ch8_triangle_nonsync", f"dt={dt}")
    assert sync["eps_x"] < 0.7 * non["eps_x"] and sync["eps_y"] < 0.7 * non["eps_y"], (sync, non)
    assert sync["e_x"] < 0.5 * non["e_x"]


def test_a_gain_below_theorem_8_1_is_outside_the_guarantees():
    """K_r below lambda_max(M (d/dt c^-1) c) along the schedule: the start check names the theorem."""
    spec = load(SCENARIOS / "ch8_triangle_sync.yaml", ["law.gains.k_r=0.05"])
    prepared = check.prepare(spec)
    violations = check.evaluate(spec, prepared.check).violations()
    assert any(v.startswith("Theorem 8.1") and "lambda_min(K_r)" in v for v in violations), violations


def test_the_books_200_ms_experiments_are_outside_the_guarantees_for_a_9_kg_robot():
    """§8.5's gains with a Pioneer-like 9 kg robot at 200 ms. Case 1 (triangles): the sampled loop is
    unstable at some operating points and Theorem 8.1 fails near the axes, which is why the
    scenarios run unproven. Case 2 (ellipse arcs, linearized with M_hat at the plant's M): the
    sampled loop is stable, at the edge (spectral radius within 1e-5 of 1), and Theorem 8.1 fails
    for robots 1 and 3 only."""

    def verdict(name):
        spec = load(SCENARIOS / f"{name}.yaml")
        return check.evaluate(spec, check.prepare(spec).check)

    triangle, ellipse = verdict("ch8_triangle_sync"), verdict("ch8_ellipse_adaptive_sync")
    assert not triangle.margin.stable and any(v.startswith("Theorem 8.1") for v in triangle.violations())
    assert ellipse.margin.stable and ellipse.margin.rho > 1 - 1e-5
    assert sorted(v.split(",")[1].split(":")[0].strip() for v in ellipse.violations()) == ["agent 1", "agent 3"]


def test_adaptive_mass_from_zero_converges_on_ellipse_arcs():
    """§8.5 case 2: from M_hat(0) = 0 the errors converge (book: "despite M_hat(0) = 0"); at the
    book's 200 ms within 30 s (ours: 0.12 m at 10 s, 0.03 m at 30 s). Synchronous control lowers
    the formation error only at shorter periods: at 10 ms eps is 0.82x (x) and 0.76x (y) of the
    uncoupled one; at 200 ms eps_y is 1.65x larger (README "Ch. 8")."""
    assert peaks("ch8_ellipse_adaptive_sync", "duration=30")["final_e"] < 0.05
    sync, non = peaks("ch8_ellipse_adaptive_sync", "dt=0.01"), peaks("ch8_ellipse_adaptive_nonsync", "dt=0.01")
    assert sync["eps_x"] < 0.9 * non["eps_x"] and sync["eps_y"] < 0.85 * non["eps_y"], (sync, non)


def test_on_wheels_the_point_mass_law_holds_the_shape_much_worse():
    """The triangles with differential drives (wheel torques by (8.47)-(8.48), only the force along
    the heading exists; outside Theorem 8.1): at 50 ms the errors are meters, several times the point
    mass's; the plant term is named by the start check."""
    wheels = peaks("ch8_triangle_diff_drive")
    point = peaks("ch8_triangle_sync", "dt=0.05")
    assert wheels["e_y"] > 3.0 * point["e_y"] and wheels["eps_y"] > 5.0 * point["eps_y"], (wheels, point)
    spec = load(SCENARIOS / "ch8_triangle_diff_drive.yaml")
    lines = check.evaluate(spec, check.prepare(spec).check).lines()
    assert any("only the force along the heading is realized (8.44)" in line for line in lines)
