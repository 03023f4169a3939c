"""Book Ch.6 (Sec 6.4, Table 6.3): contouring of a five-axis CNC machine through synchronization,
the synchronous runs through the real graph in lockstep, asserted from the bags; the PID baselines,
the ablation and the neighbourhood in process (the in-process reference equals a lockstep graph run
bit for bit, asserted here).

Table 6.3 (max |e|, |eps|, |delta| in mm, PID -> synchronous): every row 6-20x smaller on both
contours. Our plant (sync_sim.plants.axis.ch6_five_axis_axes) and gains (README "Chapter 6") give
the ordering on every row, the eps and delta ratios at or above the book's, and smaller e ratios:
most of the e gain comes from the robust and feed-forward terms, and the coupling itself trades
some tangential e for contour accuracy (the ablation, beta = k_eps = 0).
"""

import json

import numpy as np
import pytest

from support import SCENARIOS, record_runs
from sync_control.core.plans import build_plan
from sync_control.core.specs import thaw
from sync_tools import report
from sync_tools.contouring import contour_errors
from sync_tools.plots import write_plots
from sync_tools.reference import run_reference
from sync_tools.runs import load_bag
from sync_tools.scenario import load

GRAPH_RUNS = {"linear_sync": 225, "nonlinear_sync": 227}
IN_PROCESS = ("linear_pid", "nonlinear_pid")
CONTOURS = ("linear", "nonlinear")


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    paths = record_runs(
        tmp_path_factory.mktemp("ch6"),
        {name: (SCENARIOS / f"ch6_{name}.yaml", [], domain) for name, domain in GRAPH_RUNS.items()},
    )
    return {name: load_bag(path) for name, path in paths.items()}


def peaks(plan, run) -> dict:
    """Table 6.3's rows of one run: max |e_i|, |eps_i|, |delta_i| per axis (m)."""
    delta = contour_errors(plan, run).exact
    return {
        "e": np.max(np.abs(run.e_true), axis=0),
        "eps": np.max(np.abs(run.eps(true_state=True)), axis=0),
        "delta": np.max(np.abs(delta), axis=0),
    }


def reference(name: str, sets=()):
    spec = load(SCENARIOS / f"ch6_{name}.yaml", list(sets))
    return build_plan(thaw(spec.planner.plan), list(spec.planner.start)), run_reference(spec)


@pytest.fixture(scope="module")
def runs(bags):
    """(plan, run) of every run of Table 6.3: the graph's from their bags, the baselines' in process."""
    return {
        **{name: (bag.plan, bag.run) for name, bag in bags.items()},
        **{name: reference(name) for name in IN_PROCESS},
    }


@pytest.fixture(scope="module")
def table(runs):
    return {name: peaks(plan, run) for name, (plan, run) in runs.items()}


@pytest.mark.parametrize("contour", CONTOURS)
def test_synchronous_control_wins_every_row_of_table_6_3(table, contour):
    """Table 6.3: smaller max |e|, |eps|, |delta| on every axis; the book's ratios are 6-20x.
    Ours: eps and delta at least 10x on every axis, e at least 2.5x (README: why e gains less)."""
    sync, pid = table[f"{contour}_sync"], table[f"{contour}_pid"]
    for row in ("e", "eps", "delta"):
        assert np.all(sync[row] < pid[row]), (row, sync[row], pid[row])
    assert np.min(pid["eps"] / sync["eps"]) >= 10.0, pid["eps"] / sync["eps"]
    assert np.min(pid["delta"] / sync["delta"]) >= 10.0, pid["delta"] / sync["delta"]
    assert np.min(pid["e"] / sync["e"]) >= 2.5, pid["e"] / sync["e"]


@pytest.mark.parametrize("contour", CONTOURS)
def test_magnitudes_are_micrometres_as_in_table_6_3(table, contour):
    """Table 6.3 synchronous: e 1.5-9.3 um, eps 0.4-6.5 um, delta 1.0-7.1 um. Ours: e tens of um
    (the axes lag along the tangent, which the coupling allows), eps and delta within 0.1-5 um."""
    sync = table[f"{contour}_sync"]
    assert np.all((5e-6 < sync["e"]) & (sync["e"] < 1e-4)), sync["e"]
    assert np.all((1e-7 < sync["eps"]) & (sync["eps"] < 5e-6)), sync["eps"]
    assert np.all((1e-7 < sync["delta"]) & (sync["delta"] < 5e-6)), sync["delta"]


def test_the_graph_run_is_the_in_process_reference_bit_for_bit(bags):
    _, run = reference("nonlinear_sync")
    assert np.array_equal(bags["nonlinear_sync"].run.e, run.e)
    assert np.array_equal(bags["nonlinear_sync"].run.tau, run.tau)


def test_the_books_estimate_tracks_the_exact_contour_error_along_a_run(runs):
    """(6.4)-(6.6): delta ~ T e to first order in e_t / rho inside the contour (near its ends the
    nearest point can be an end point, which no tangent estimate knows):
    along the nonlinear runs the difference stays below 1 % of the peak contour error, and T's
    e_t term matters: without it (T_v = t) the PID run's estimate is 3 times further off (5 measured)."""
    for name in ("nonlinear_sync", "nonlinear_pid"):
        plan, run = runs[name]
        sigma = np.array([plan.sigma(float(t))[0] for t in run.t])
        inside = (0.02 < sigma) & (sigma < 0.98)
        errors = contour_errors(plan, run)
        exact, estimate = errors.exact[inside], errors.estimate[inside]
        assert np.max(np.abs(exact - estimate)) < 0.01 * np.max(np.abs(exact)), name
    t = plan.contour.at(sigma[inside]).t
    e = run.e_true[inside]
    tangent_only = e - t * np.sum(t * e, axis=1, keepdims=True)
    assert np.max(np.abs(exact - tangent_only)) > 3 * np.max(np.abs(exact - estimate))


def test_the_plans_coupling_is_the_books_to_half_a_percent(bags):
    """c_i from the tangent alone (the plan's) against the book's e_t-dependent c_i (6.6), (6.12)
    along both synchronous runs: within 0.5 % (2e-3 measured; README: why the ring uses the plan's)."""
    for name in ("linear_sync", "nonlinear_sync"):
        bag = bags[name]
        assert np.max(contour_errors(bag.plan, bag.run).state_dependence) < 5e-3


@pytest.mark.parametrize("contour", CONTOURS)
def test_ablation_the_coupling_buys_eps_and_delta_the_robust_term_buys_e(table, contour):
    """beta = k_eps = 0, all else equal: eps and delta at least 3x larger; e up to 2.5x smaller (the
    coupling holds axes back to keep the tool on the contour: 2.1x on the nonlinear contour's Y).
    Then K^s = 0 as well: e at least 3x larger still (the robust term is what beats the friction)."""
    sync = table[f"{contour}_sync"]
    ablation = peaks(*reference(f"{contour}_ablation"))
    assert np.min(ablation["eps"] / sync["eps"]) >= 3.0, ablation["eps"] / sync["eps"]
    assert np.max(ablation["delta"]) >= 3.0 * np.max(sync["delta"]), (ablation["delta"], sync["delta"])
    assert np.all(sync["e"] < 2.5 * ablation["e"]), sync["e"] / ablation["e"]
    bare = peaks(*reference(f"{contour}_ablation", ["law.gains.k_s=0"]))
    assert np.min(bare["e"] / ablation["e"]) >= 3.0, bare["e"] / ablation["e"]


NEIGHBOURS = {
    "half the control period": ["dt=0.0005"],
    "twice the control period": ["dt=0.002"],
    "a 0.5 A pulse on Y": ["disturbances=[{agent: 2, start: 0.4, end: 0.5, amplitude: 0.5}]"],
    "twice the feed rate": ["plan.profile.duration=0.6", "plan.profile.ramp=0.1"],
    # a 2,000-line quadrature encoder on each motor: 0.625 um of carriage a count on the 5 mm screw
    "8,000-count motor encoders": [f"agents.{i}.sensor={{counts_per_rev: 8000}}" for i in range(3)],
}


@pytest.mark.parametrize("case", NEIGHBOURS)
def test_the_ordering_holds_next_to_the_shipped_runs(case):
    """Nearby cases on the nonlinear contour: eps and delta stay at least 10x below PID's."""
    sync, pid = (peaks(*reference(f"nonlinear_{law}", NEIGHBOURS[case])) for law in ("sync", "pid"))
    assert np.min(pid["eps"] / sync["eps"]) >= 10.0, pid["eps"] / sync["eps"]
    assert np.min(pid["delta"] / sync["delta"]) >= 10.0, pid["delta"] / sync["delta"]


def test_where_it_stops_a_control_period_beyond_the_loop_and_the_books_own_gains():
    """At 4 ms the sampled loop is unstable (the errors grow to metres in 1.8 s); Table 6.1's gains
    as printed, read in A, m, s (the reading in which K^H is of the order of the axes' inertias), leave the
    axes hundreds of um behind: worse than our PID (README)."""
    _, fast = reference("linear_sync", ["dt=0.004"])
    assert np.max(np.abs(fast.e)) > 1e-2
    book = [
        "law.gains={beta: 0.5, lam: 0.5, k_eps: 1.2, k_r: 0.4, k_c: 0.1, delta_h: 1.2, delta_c: 0.1, k_s: 1.2, "
        "robust_width: 0.002}",
        "agents.0.gains={k_h: 1.4}",
        "agents.1.gains={k_h: 3.8}",
        "agents.2.gains={k_h: 1.1, g: 0.39}",
        "allow_unproven=true",
    ]
    as_printed = peaks(*reference("linear_sync", book))
    pid = peaks(*reference("linear_pid"))
    assert np.all(as_printed["e"] > pid["e"]) and np.all(as_printed["delta"] > pid["delta"])


def test_the_report_gives_the_contour_error_and_draws_the_contour(bags, table, capsys, tmp_path):
    """report.sh --json: the contour section holds Table 6.3's delta row; the plots include the 3-D
    contour and delta per axis."""
    bag = bags["nonlinear_sync"]
    assert report.main([str(bag.path), "--json", "--no-plots"]) == 0
    contour = json.loads(capsys.readouterr().out)["bags"][0]["contour"]
    assert contour["peak_delta"] == pytest.approx(table["nonlinear_sync"]["delta"].tolist(), rel=1e-12)
    assert contour["estimate_gap"] < 0.01 * contour["peak_delta_norm"]
    written = write_plots(bag, tmp_path, ["contour", "contour_errors", "formation"])
    assert sorted(written) == ["contour", "contour_errors"] and all(p.stat().st_size > 10_000 for p in written.values())
