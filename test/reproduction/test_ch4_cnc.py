"""Book Ch.4 case study (Sec 4.4, Figs 4.4-4.5): the synchronous run through the real graph in
lockstep, from its bag; the independent baseline and the ablation in process (the lockstep graph
equals the reference bit for bit, test_graph.py).

Two axes of a CNC table under the adaptive law (4.28-4.31) with the book's gains: independent
(beta = K_eps = 0, Fig 4.4) against synchronized (Fig 4.5). The book reports position errors
within about +-0.8 mm in both and a synchronization error about 5x smaller with coupling; our
plant (sync_sim.plants.axis.ch4_cnc_table_axes, chosen before any run) gives far more than 5x
(README: no encoder, velocity or friction spread in our model). The ablation keeps K_eps and
drops beta, to show where the gain comes from.

The encoder rows (in-process; the lockstep graph equals the reference bit for bit, with a sensor
too, test_graph.py) measure both axes through a 10,000 counts/rev motor encoder (2,500 lines in
quadrature), 1 um of carriage per count over the 10 mm lead, the velocity from counts differenced
over the 1 ms period; the errors are those of the true state.
"""

import numpy as np
import pytest

from support import SCENARIOS, record_runs
from sync_tools.reference import run_reference
from sync_tools.report import metrics
from sync_tools.runs import run_from_bag
from sync_tools.scenario import load

RUNS = {"sync": "ch4_cnc_sync.yaml"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    bags = record_runs(
        tmp_path_factory.mktemp("ch4_cnc"),
        {name: (SCENARIOS / scenario, [], 212 + offset) for offset, (name, scenario) in enumerate(RUNS.items())},
    )
    return {
        **{name: run_from_bag(bag) for name, bag in bags.items()},
        "independent": run_reference(load(SCENARIOS / "ch4_cnc_independent.yaml")),
        "ablation": run_reference(load(SCENARIOS / "ch4_cnc_ablation.yaml")),
    }


def peak_eps_mm(run):
    return 1e3 * np.max(np.abs(run.eps()))


def peak_e_mm(run):
    return 1e3 * np.max(np.abs(run.e), axis=0)


def test_synchronization_error_is_at_least_five_times_smaller(runs):
    """Figs 4.4(b) vs 4.5(b): peak |eps| about 1 mm independent, within 0.2 mm synchronized."""
    ratio = peak_eps_mm(runs["independent"]) / peak_eps_mm(runs["sync"])
    assert ratio >= 5.0, f"independent / sync peak |eps| = {ratio:.1f}"


def test_position_errors_are_similar_and_sub_millimetre(runs):
    """Figs 4.4(a), 4.5(a): both within about +-0.8 mm; coupling does not buy sync with tracking."""
    sync, independent = peak_e_mm(runs["sync"]), peak_e_mm(runs["independent"])
    assert np.all((0.1 < independent) & (independent < 2.0)), independent
    assert np.allclose(sync, independent, rtol=0.25), (sync, independent)


def test_independent_errors_mirror_after_the_y_reversal(runs):
    """Fig 4.4: after y reverses at 2 s the two errors have opposite signs, so eps peaks."""
    run = runs["independent"]
    k = int(np.argmax(np.abs(run.eps()[:, 0])))
    assert run.t[k] > 2.0 and run.e[k, 0] * run.e[k, 1] < 0.0


def test_ablation_shows_the_gain_is_the_beta_coupling(runs):
    """beta = 0 with K_eps = 8 kept stays within 10 % of independent control."""
    assert peak_eps_mm(runs["ablation"]) == pytest.approx(peak_eps_mm(runs["independent"]), rel=0.1)


QUANTUM_M = 1e-6
ENCODED = {"sync": "ch4_cnc_encoder.yaml", "independent": "ch4_cnc_independent_encoder.yaml"}


@pytest.fixture(scope="module")
def encoded():
    return {name: metrics(run_reference(load(SCENARIOS / scenario))) for name, scenario in ENCODED.items()}


def test_encoders_leave_the_cnc_errors_and_the_ratio_nearly_where_they_were(encoded, runs):
    """A 1 um count is small against these errors: peak e moves by -15 to +5 % (0.58 against 0.61 mm,
    the differenced velocity's lag), the synchronized peak eps is a few counts (7.2 um), and independent
    / sync peak eps stays within 10 % of the exact state's and far above the book's 5x (146x against
    149x): the encoder does not explain the book's smaller ratio."""
    exact = {law: metrics(runs[law]) for law in ENCODED}
    for law in ENCODED:
        moved = encoded[law].peak_e.max() / exact[law].peak_e.max()
        assert 0.85 < moved < 1.05, (law, moved)
    assert 2.0 < encoded["sync"].peak_eps.max() / QUANTUM_M < 20.0
    ratio = encoded["independent"].peak_eps.max() / encoded["sync"].peak_eps.max()
    before = exact["independent"].peak_eps.max() / exact["sync"].peak_eps.max()
    assert ratio >= 5.0 and ratio == pytest.approx(before, rel=0.1), (ratio, before)
