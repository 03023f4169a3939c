"""The nonlinear-dynamics paper's claims C1-C9 (seed digest §3), qualitatively: its numbers were lost.

All numbers of the plants and controllers are the assumed configuration
(scenarios/analysis/paper_assumed.yaml). The sweeps of the README (416 points of F_v in [0, 4.15],
200 + 200 periods at T/256) take minutes; these tests integrate the points they need with shorter
settings (stated per test) chosen where the regime does not depend on them (README: where the
claims hold and where they stop). C3 runs on the graph: a master node, a slave node, the sim and
the recorder, asserted from the bag, which equals the in-process reference bit for bit.
"""

import copy

import numpy as np
import pytest
import yaml

from support import SCENARIOS, record_runs
from sync_tools.analysis.config import check_case, with_value
from sync_tools.analysis.floquet import evidence, multipliers
from sync_tools.analysis.integrate import strobe
from sync_tools.analysis.lyapunov import per_joint, spectrum
from sync_tools.analysis.point import analyze_point
from sync_tools.analysis.regimes import classify
from sync_tools.analysis.systems import build_system
from sync_tools.reference import run_reference
from sync_tools.runs import load_bag
from sync_tools.scenario import load

CASES = yaml.safe_load((SCENARIOS / "analysis" / "paper_assumed.yaml").read_text())["cases"]
GRAPH_DOMAIN = 232


def batch(name: str, points: list[dict], steps=128, transient=100, sampled=50, samples=16):
    """Each point's regime (`points`: {parameter: value} changes of case `name`), one batch."""
    base = check_case(CASES[name])
    cases = []
    for changes in points:
        case = base
        for parameter, value in changes.items():
            case = with_value(case, parameter, value)
        cases.append(case)
    system = build_system(cases)
    run = strobe(system, system.initial_state(), steps, transient, sampled, tangent=True, samples=samples)
    n = system.n
    found = [
        classify(run.points[i, :, : 2 * n], run.lyapunov[i], float(system.period[i]), n, run.series[i, :, 0], samples)
        for i in range(len(points))
    ]
    return found, run, system


ROTATION = [
    {"friction.viscous": 1.0},  # chaotic
    {"friction.viscous": 2.51},  # lambda_1 ~ 0: the 2 -> 4 flip
    {"friction.viscous": 3.0},  # period-2
    {"friction.viscous": 3.0, "friction.static": 3.0},  # C7: chaotic
    {"friction.viscous": 3.5, "friction.coulomb": 0.25},  # C8: period-2
    {"friction.viscous": 3.5, "friction.coulomb": 1.0},  # C8: chaotic
    {"friction.viscous": 2.5, "controller.B.1": 0.1},  # C4: period-4
    {"friction.viscous": 2.5, "controller.B.1": 0.6},  # C4: chaotic
    {"friction.viscous": 2.1},  # period-4, towards a flip
    {"friction.viscous": 3.55},
]  # period-2, towards a fold


@pytest.fixture(scope="module")
def rotation():
    """The giant rotation's points (README: the regimes along F_v), one batch at T/128 with 150
    transient and 100 sampled periods (the README's sweep: T/256, 200 + 200; the regimes of these
    points agree between the two)."""
    return batch("opcl_rotation", ROTATION, transient=150, sampled=100)


def test_c1_the_neuron_controller_drives_a_small_rhythmic_swing():
    """Fig. 3: the Matsuoka pair at joint 2 (K = 2 N m) settles into a periodic swing: the q'_2 = 0
    section is period-1 and the swing small (joint 1 under 0.1 rad, joint 2 under 0.3 rad peak to
    peak); the largest exponent of this autonomous loop is ~0 (the flow direction): |lambda_1| <
    0.05 1/s. Twice the gain (4 N m) no longer settles (README)."""
    result = analyze_point(CASES["neuron_swing"], spectrum_periods=0, joints_exponents=False)
    assert result.regime["regime"] == "period-1", result.regime
    swing = np.ptp(result.series[:, :2], axis=0)
    assert swing[0] < 0.1 and swing[1] < 0.3, swing
    assert abs(result.lyapunov_complex_step) < 0.05


def test_c2_mrac_pd_orbits_close():
    """Fig. 4: MRAC-PD's arm orbit closes (T/128): over the last 10 of 60 periods the stroboscopic points
    of (q, q') stay within 0.01 (rad, rad/s; the adaptive gains still drift slowly, so not to
    round-off) and the slave follows the reference models within 0.03 rad."""
    raw = copy.deepcopy(CASES["mrac_pd_swing"])
    raw["integration"].update(transient_periods=50, sampled_periods=10, steps_per_period=128)
    result = analyze_point(raw, spectrum_periods=0, joints_exponents=False)
    spread = np.ptp(result.section[:, :4], axis=0)
    assert np.all(spread < 0.01), spread
    follow = np.abs(result.series[:, 4:6] - result.series[:, :2]).max(axis=0)
    assert np.all(follow < 0.03), follow


@pytest.fixture(scope="module")
def master_slave_bag(tmp_path_factory):
    paths = record_runs(
        tmp_path_factory.mktemp("paper"),
        {"adaptive": (SCENARIOS / "paper_master_slave_adaptive.yaml", ["--set", "duration=4"], GRAPH_DOMAIN)},
    )
    return load_bag(paths["adaptive"])


def test_c3_the_slave_converges_to_the_master_on_the_graph(master_slave_bag):
    """Fig. 5 as a graph (leader_follower: the slave reads only the master's signal): the joint lag
    q_s - q_m starts at 0.3 rad and is below 5 mrad in the last 0.5 s of 4 s (2.5 mrad measured; 1.4
    at 6 s, README), and the graph run is the in-process reference bit for bit."""
    run = master_slave_bag.run
    assert master_slave_bag.topology == "leader_follower"
    lag = np.abs(run.q_true[:, 1] - run.q_true[:, 0]).max(axis=1)
    assert lag[0] == pytest.approx(0.3) and lag[-500:].max() < 5e-3, lag[-500:].max()
    eps = np.abs(run.eps("leader_follower", true_state=True))
    assert np.all(eps[:, 0] == 0.0) and eps[-1, 1].max() < 5e-3
    reference = run_reference(load(SCENARIOS / "paper_master_slave_adaptive.yaml", ["duration=4"]))
    for field in ("q_true", "tau", "z"):
        assert np.array_equal(getattr(run, field), getattr(reference, field)), field


def test_c4_the_opcl_coefficients_move_the_motion_through_its_regimes(rotation):
    """Fig. 6: changing a feed-forward coefficient (B_1, a harmonic added to the rotation goal of
    joint 1) takes the rotation at F_v = 2.5 from period-4 (0.1 rad) to chaos (0.6 rad)."""
    found = rotation[0]
    assert (found[6]["regime"], found[6]["period"]) == ("period-n", 4), found[6]
    assert found[7]["regime"] == "chaotic", found[7]


def test_c5_c6_fv_regimes_and_the_chaotic_exponents(rotation):
    """Fig. 7 along F_v: the rotation is chaotic at F_v = 1.0 and period-2 at 3.0 N m s/rad; the
        small swing is period-1 (here at 2.0; along the whole range in the README's sweep). At 2.51,
        where the period-2 orbit doubles, lambda_1 T is within +-0.01 like a torus's, but the section
        creeps towards the period-2 points: unsettled, not quasi-periodic (the paper's quasi-periodic
        regime does not appear in our configuration: README). C5: at the chaotic point the largest exponent is
        positive by the complex-step tangent, by Benettin/QR on Pinocchio's derivatives (within 25 %
        of each other: 40-period estimates on orbits that chaos separates) and per joint by Rosenstein on
    each angle's series; the paper's 0.5496 and
        0.1431 are matched in sign and order of magnitude only (README)."""
    found, run, system = rotation
    assert [r["regime"] for r in found[:3]] == ["chaotic", "unsettled", "period-n"], found[:3]
    assert found[2]["period"] == 2
    assert abs(found[1]["lyapunov_per_period"]) <= 0.01 and found[1]["approaching"] in (2, 4), found[1]
    swing, _, _ = batch("opcl_swing", [{"friction.viscous": 2.0}], transient=30, sampled=10)
    assert swing[0]["regime"] == "period-1", swing
    spec = spectrum(system, 0, run.points[0, 0], 128, 0, 40, t0=151 * float(system.period[0]))  # the window's first 40
    lam = run.lyapunov_trace[0, 40]  # the tangent's estimate over the same ones
    assert lam > 0.05 and spec.exponents[0] > 0.05, (lam, spec.exponents)
    assert spec.exponents[0] == pytest.approx(lam, rel=0.25)
    joints = per_joint(run.series[0, :, :2], float(system.period[0]) / 16)
    assert np.all((0.01 < joints) & (joints < 10.0)), joints


def test_c6_the_periodic_orbits_end_at_real_multipliers_and_no_torus_is_born(rotation):
    """Why the paper's quasi-periodic regime is missing in ours (README): a torus is born from a
    periodic orbit only where a complex pair of Floquet multipliers crosses the unit circle
    (Neimark-Sacker). Along F_v the rotation's orbits end at real ones: the period-4 orbit's largest
    is negative at F_v = 2.1 (towards the flip that continues the doubling cascade below 2.08), the
    period-2 orbit's positive at 3.55 (towards the fold at 3.56 where chaos returns), and between
    them its complex pair stays small (3.0). The swing's slow complex pair is largest at F_v = 0
    and still well inside the circle there."""

    def leading(found, run, system, transient, picks):
        end = (transient + run.points.shape[1]) * system.period
        mu = multipliers(system.cases, run.points[:, -1], end, 128, [r["period"] for r in found])
        return [(found[i]["period"], evidence(mu[i])) for i in picks]

    flip, pair, fold = leading(*rotation, 150, (8, 2, 9))
    assert flip[0] == 4 and flip[1]["leading_type"] == "negative" and flip[1]["leading_modulus"] > 0.6, flip
    assert pair[0] == 2 and pair[1]["leading_type"] == "complex" and pair[1]["leading_modulus"] < 0.4, pair
    assert fold[0] == 2 and fold[1]["leading_type"] == "positive" and fold[1]["leading_modulus"] > 0.6, fold
    swing = batch("opcl_swing", [{"friction.viscous": 0.0}, {"friction.viscous": 4.15}], transient=100, sampled=8)
    still, damped = leading(*swing, 100, (0, 1))
    assert still[0] == damped[0] == 1
    assert still[1]["leading_type"] == damped[1]["leading_type"] == "complex"
    assert damped[1]["leading_modulus"] < still[1]["leading_modulus"] < 0.9, (still, damped)


def test_c7_c8_static_and_coulomb_friction_change_the_regime(rotation):
    """C7: at F_v = 3.0 the assumed break-away F_s = 1.0 N m gives period-2, F_s = 3.0 N m chaos.
    C8: at F_v = 3.5 a Coulomb level F_c = 0.25 N m gives period-2, F_c = 1.0 N m chaos."""
    found = rotation[0]
    assert found[3]["regime"] == "chaotic", found[3]
    assert (found[4]["regime"], found[4]["period"]) == ("period-n", 2), found[4]
    assert found[5]["regime"] == "chaotic", found[5]
