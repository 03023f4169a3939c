"""Book Ch.3 Exp.2 (Figs 3.6-3.12): the shipped synchronous and disturbed synchronous runs through
the real graph in lockstep, asserted from their bags; the PD baselines, the alpha sweep and the
ablation in process (the lockstep graph equals the reference bit for bit, test_graph.py).

The book's hardware shows ~5x smaller peak eps under synchronization. For three axes with equal
c the coupling alone scales the synchronization dynamics by |1 + alpha lambda|, lambda = 1.5 +/-
0.87j (1.8x at alpha = 0.5); the tolerances below ask for at least 1.3x (README explains why our
plant cannot give the book's 5x).

The encoder ablation rows (in-process; the lockstep graph equals the reference bit for bit, with a
sensor too, test_graph.py) measure every axis as the book's hardware does: its 10,000 counts/rev
encoder (6.28e-4 rad per count) and the velocity from counts differenced over the period.
"""

import math

import numpy as np
import pytest

from support import SCENARIOS, record_runs
from sync_tools.reference import run_reference
from sync_tools.report import metrics
from sync_tools.runs import run_from_bag
from sync_tools.scenario import load

GRAPH_RUNS = {
    "sync": "ch3_tracking_sync.yaml",
    "disturbed_sync": "ch3_disturbed_sync.yaml",
}
IN_PROCESS = {
    "pd": ("ch3_tracking_pd.yaml", []),
    "sync_alpha_0.1": ("ch3_tracking_sync.yaml", ["law.gains.alpha=0.1"]),
    # Outside the sampled loop's stability (the start check refuses it; README): a limit cycle bounded
    # by the drive limit.
    "sync_alpha_1": ("ch3_tracking_sync.yaml", ["law.gains.alpha=1.0"]),
    "ablation": ("ch3_tracking_ablation.yaml", []),
    "disturbed_pd": ("ch3_disturbed_pd.yaml", []),
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    bags = record_runs(
        tmp_path_factory.mktemp("ch3_tracking"),
        {name: (SCENARIOS / scenario, [], 200 + offset) for offset, (name, scenario) in enumerate(GRAPH_RUNS.items())},
    )
    return {
        **{name: run_from_bag(bag) for name, bag in bags.items()},
        **{name: run_reference(load(SCENARIOS / scenario, sets)) for name, (scenario, sets) in IN_PROCESS.items()},
    }


def peak_eps(run):
    return metrics(run).peak_eps.max()


def test_synchronization_reduces_peak_eps_in_tracking(runs):
    ratio = peak_eps(runs["pd"]) / peak_eps(runs["sync"])
    assert ratio > 1.3, f"PD / sync peak |eps| = {ratio:.2f}"
    # tracking stays comparable (the book: e not necessarily smaller with coupling)
    assert metrics(runs["sync"]).peak_e.max() < 2.0 * metrics(runs["pd"]).peak_e.max()


def test_alpha_u_shape(runs):
    """Figs 3.7, 3.9, 3.10: alpha = 0.5 beats 0.1, and a too large alpha = 1 makes eps grow."""
    assert peak_eps(runs["sync"]) < peak_eps(runs["sync_alpha_0.1"]) <= peak_eps(runs["pd"])
    assert peak_eps(runs["sync_alpha_1"]) > peak_eps(runs["sync"])


def test_ablation_shows_the_gain_is_synchronization(runs):
    """alpha = 0 with K_e and K_N kept is within 10% of PD: the extra damping is not the gain."""
    assert peak_eps(runs["ablation"]) == pytest.approx(peak_eps(runs["pd"]), rel=0.1)


def test_disturbance_on_axis_3(runs):
    """Figs 3.11-3.12: +1 A on axis 3 (90-130 ms) raises eps far less under synchronization."""
    ratio = peak_eps(runs["disturbed_pd"]) / peak_eps(runs["disturbed_sync"])
    assert ratio > 1.3, f"disturbed PD / sync peak |eps| = {ratio:.2f}"
    # Under PD the axes are decoupled: axes 1 and 2 do not notice the pulse at all ...
    assert np.abs(runs["disturbed_pd"].e[:, :2] - runs["pd"].e[:, :2]).max() < 1e-12
    # ... under synchronization they respond with a sizeable share of axis 3's deviation.
    de = np.abs(runs["disturbed_sync"].e - runs["sync"].e).max(axis=0)
    assert de[0] > 0.1 * de[2] and de[1] > 0.1 * de[2], de


@pytest.mark.parametrize("name", ["sync", "pd", "disturbed_sync", "disturbed_pd"])
def test_errors_vanish_at_the_end_of_the_move(runs, name):
    m = metrics(runs[name])
    assert m.final_e.max() < 1e-3 and m.final_eps.max() < 1e-3, (m.final_e, m.final_eps)


QUANTUM = 2.0 * math.pi / 10_000  # rad per count of the book's encoder
DRIVE_LIMIT_A = 15.0
ENCODED = {"sync": "ch3_tracking_encoder.yaml", "pd": "ch3_tracking_pd_encoder.yaml"}


@pytest.fixture(scope="module")
def encoded():
    return {name: run_reference(load(SCENARIOS / scenario)) for name, scenario in ENCODED.items()}


def at_limit(run) -> float:
    """The share of steps and axes whose command is at or beyond the drive's limit."""
    return float((np.abs(run.tau) >= DRIVE_LIMIT_A).mean())


def test_encoders_raise_the_pd_errors_to_the_scale_of_their_counts(encoded, runs):
    """PD through the book's encoders: peak e and eps of the true state are 1-4 counts (1.8 and 2.1),
    more than 5x those with the exact state (which are a seventh of a count; the book's Fig 3.8
    shows 0.08 rad, ~130 counts); what the controllers saw lies 0 to 1 count below the truth."""
    pd, exact = metrics(encoded["pd"]), metrics(runs["pd"])
    assert 1.0 < pd.peak_e.max() / QUANTUM < 4.0 and 1.0 < pd.peak_eps.max() / QUANTUM < 4.0
    assert pd.peak_e.max() > 5.0 * exact.peak_e.max() and pd.peak_eps.max() > 5.0 * exact.peak_eps.max()
    below = encoded["pd"].q_true - encoded["pd"].q
    assert below.min() >= 0.0 and below.max() < QUANTUM * (1 + 1e-9)
    assert at_limit(encoded["pd"]) == 0.0


def test_differenced_velocity_makes_the_synchronous_loop_limit_cycle(encoded, runs):
    """The sync law (3.26) through the same encoders limit-cycles between the drive limits (the start
    check: sampled loop unstable, test_check_predictions.py), so the book's ratio inverts: PD's peak eps
    is under half the synchronized one's (exact state: PD 1.75x sync's). It is the velocity's
    half-period lag, not the counts: with 1e9 counts/rev the loop limit-cycles as well."""
    sync, pd = metrics(encoded["sync"]), metrics(encoded["pd"])
    assert at_limit(encoded["sync"]) > 0.2, at_limit(encoded["sync"])
    assert pd.peak_eps.max() / sync.peak_eps.max() < 0.5
    assert peak_eps(runs["pd"]) / peak_eps(runs["sync"]) > 1.3
    fine = run_reference(
        load(SCENARIOS / "ch3_tracking_encoder.yaml", [f"agents.{i}.sensor.counts_per_rev=1.0e9" for i in range(3)])
    )
    assert at_limit(fine) > 0.2, at_limit(fine)
