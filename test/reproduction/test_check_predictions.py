"""The start check against runs: it calls the cases that fail unstable and the shipped ones stable,
and its linearization predicts how a perturbation of the running loop evolves.

The failing cases are those found next to the shipped scenarios (README "Stability and
guarantees"): Ch.3 with unequal c in the book's form (c_2 = 3, and c = (1, 2, 1.33)), Ch.3 at
alpha = 1, the four arms pushed on other arms at 1 ms (fine at 0.5 ms), and the first live-tuning
gains with commands one step late.
"""

import dataclasses
import glob
from pathlib import Path

import numpy as np
import pytest
import yaml

from support import SCENARIOS
from sync_control.core.guarantees import closed_loop, point_spectrum
from sync_tools import check
from sync_tools.reference import run_reference
from sync_tools.scenario import load, validate

pytestmark = pytest.mark.inprocess  # no ROS graph (conftest)

SHIPPED = sorted(Path(p).name for p in glob.glob(str(SCENARIOS / "*.yaml")))
# ch3_unequal_sync: shipped to show the run-time watch failing it; the Ch.8 experiments at 200 ms:
# the book's gains for a 9 kg robot, outside Theorem 8.1 and the sampled loop (test_ch8.py).
# ch8_triangle_diff_drive: the point-mass law on wheels, outside Theorem 8.1 by its plant.
# ch3_tracking_encoder: the book's gains with velocity from differenced counts, outside the sampled
# loop's stability (shipped to show it; test below).
KNOWN_OUTSIDE = {
    "ch3_unequal_sync.yaml",
    "ch3_tracking_encoder.yaml",
    "ch8_triangle_sync.yaml",
    "ch8_triangle_nonsync.yaml",
    "ch8_ellipse_adaptive_sync.yaml",
    "ch8_ellipse_adaptive_nonsync.yaml",
    "ch8_triangle_diff_drive.yaml",
}


def verdict(name, overrides=()):
    spec = load(SCENARIOS / name, list(overrides))
    prepared = check.prepare(spec)
    return spec, prepared, check.evaluate(spec, prepared.check)


@pytest.mark.parametrize("name", [n for n in SHIPPED if n not in KNOWN_OUTSIDE])
def test_shipped_scenarios_are_inside_what_they_claim(name):
    """Stable sampled loop and a clean in-process run; the only violations are those the scenario
    allows by name (the book's Delta_C against our axes' viscous C, Theorem 3.2)."""
    spec, prepared, report = verdict(name)
    assert report.margin.stable, report.margin.describe()
    assert prepared.check.reference_failure is None, prepared.check.reference_failure
    assert all(v.startswith("Theorem 3.2") and prepared.check.allowed(v) for v in report.violations()), (
        report.violations()
    )


def test_unequal_c_in_the_books_form_is_called_unstable():
    """c = (1, 2, 1.33) at alpha = 0.5: the sampled loop is unstable and the watch names the limit cycle."""
    spec, prepared, report = verdict("ch3_unequal_sync.yaml")
    assert not report.margin.stable and report.margin.rho > 1.0
    assert "agent 2 diverged at step" in prepared.check.reference_failure
    assert "limit cycle" in prepared.check.reference_failure
    normalized = verdict("ch3_unequal_normalized.yaml")[2]
    assert normalized.margin.stable and normalized.margin.rho == pytest.approx(0.845, abs=0.005)


def test_the_c2_sweep_crosses_the_stability_limit_where_the_runs_start_to_limit_cycle():
    """rho grows with c_2 (agent 2's own gain is 1 + alpha c_2): stable to c_2 = 2, unstable at 3,
    where the in-process run limit-cycles; normalized alpha_i = alpha / c_i keeps rho at its c = 1 value."""
    rhos = {}
    for c2 in (1.0, 1.5, 2.0, 3.0):
        displacement = f"plan.displacement=[6.28, {6.28 / c2!r}, 6.28]"
        _, prepared, report = verdict("ch3_tracking_sync.yaml", [displacement])
        rhos[c2] = report.margin.rho
        assert report.margin.stable == (c2 < 3.0), (c2, report.margin.describe())
        assert (prepared.check.reference_failure is None) == (c2 < 3.0), prepared.check.reference_failure
        normalized = verdict("ch3_tracking_sync.yaml", [displacement, "law.normalize_alpha=true"])[2]
        assert normalized.margin.rho == pytest.approx(rhos[1.0], rel=1e-6)
    assert rhos[1.0] < rhos[1.5] < rhos[2.0] < 1.0 < rhos[3.0]


def test_alpha_one_is_outside_the_sampled_loop_and_alpha_half_inside():
    assert not verdict("ch3_tracking_sync.yaml", ["law.gains.alpha=1.0"])[2].margin.stable
    assert verdict("ch3_tracking_sync.yaml")[2].margin.stable


@pytest.mark.parametrize(
    "push",
    [
        "{agent: 2, start: 0.5, end: 0.75, force: [0.0, -5.0, 0.0]}",
        "{agent: 3, start: 1.0, end: 1.25, force: [0.0, 5.0, 0.0]}",
    ],
)
def test_pushes_that_diverge_at_1_ms_are_refused_and_fine_at_half_a_millisecond(push):
    overrides = [f"disturbances=[{push}]", "duration=2.5"]
    _, prepared, report = verdict("ch5_four_arms_disturbed_sync.yaml", overrides)
    assert "is not finite" in prepared.check.reference_failure and not report.proven
    _, prepared, report = verdict("ch5_four_arms_disturbed_sync.yaml", overrides + ["dt=0.0005"])
    assert prepared.check.reference_failure is None and report.proven, report.violations()


def test_the_first_live_tuning_gains_fail_with_late_commands_the_shipped_ones_do_not():
    """The first live-tuning gains at 250 Hz (k_p 0.6, k_e 0.005, the book's K_H, K_C, Delta and a
    tanh width of 1 rad/s, a large velocity gain K_N / width during motion) go unstable with one
    step of command delay; the shipped ones at 100 Hz stand one (and neighbour data 4 old)."""
    old = {
        "k_p": 0.6,
        "k_e": 0.005,
        "k_h": 3.18e-4,
        "k_c": 3.18e-4,
        "delta_h": 1.59e-4,
        "delta_c": 1.59e-4,
        "robust_width": 1.0,
    }
    overrides = [f"law.gains.{k}={v}" for k, v in old.items()] + ["dt=0.004", "sim.substeps=4"]
    assert verdict("ch3_live_tuning.yaml", overrides + ["check.command_delay_steps=1"])[2].margin.rho > 1.1
    spec, prepared, report = verdict("ch3_live_tuning.yaml")
    assert report.proven and report.delay_limits == (4, 1)


def test_velocity_from_differenced_counts_takes_the_ch3_synchronous_loop_outside_its_stability():
    """With the book's encoder and the velocity differenced over the 0.25 ms period, the book's Ch.3
    gains are past the sampled loop's stability limit (exact velocity: rho 0.845, above); PD with the
    same encoders is inside it (the shipped-scenario test)."""
    report = verdict("ch3_tracking_encoder.yaml")[2]
    assert not report.margin.stable and 1.05 < report.margin.rho < 1.3, report.margin.describe()


def _at_rest(scale: float, offsets=(0.0, 0.0, 0.0), sensor=None):
    """Horizontal Ch.3 axes (x, y, x) held at rest (x^d = 0) with c = (1, 2, 1.33), gains K_P, K_D,
    K_e scaled, started `offsets` (rad) off, measured through `sensor` (every agent): about the rest
    a linear loop (friction at its rest slope while |x'| << v_s, no saturation, no sign term, no
    gravity; an encoder's counts far below the deviations)."""
    raw = yaml.safe_load((SCENARIOS / "ch3_tracking_sync.yaml").read_text())
    raw["agents"][2]["plant"] = "pcb_drill_x"
    raw["plan"] = {
        "kind": "waypoints",
        "profile": {"kind": "cubic"},
        "times": [0.0, 1.0],
        "points": [[0.0, 0.0]] * 3,
        "coupling": [1.0, 2.0, 4.0 / 3.0],
    }
    raw["duration"] = 0.05
    raw["law"]["gains"] = {k: v * scale if k in ("k_p", "k_d", "k_e") else v for k, v in raw["law"]["gains"].items()}
    for agent, offset in zip(raw["agents"], offsets):
        agent["initial"] = {"q": [offset]}
        if sensor is not None:
            agent["sensor"] = sensor
    return validate(raw)


@pytest.mark.parametrize("scale", [1.0, 1.3])
def test_the_linearization_is_the_loop_the_graph_runs(scale):
    """About the rest the Ch.3 loop is linear, and the check's A predicts the run step by step: a run
    started 1 prad off stays A^k x(0) to 1e-5 of its size while that is under 10 nrad (beyond,
    the growing one leaves the linear range: its speed approaches the friction's v_s, then the drive
    limit); it decays with the book's gains and grows with them x 1.3, as rho says."""
    nominal, spec = _at_rest(scale), _at_rest(scale, (1e-12, -0.5e-12, 0.8e-12))
    prepared = check.prepare(nominal)
    laws, point = check.laws_of(nominal), prepared.check.points[0]
    A = closed_loop(laws, nominal.topology, point)
    deviation = run_reference(spec).q - run_reference(nominal).q
    x = np.zeros(A.shape[0])
    x[0::3] = deviation[0]  # per agent [q, v, successor_y]; v(0) = 0 and the law state starts at 0
    predicted = []
    while len(predicted) < deviation.shape[0] and np.abs(x[0::3]).max() < 1e-8:
        predicted.append(x[0::3].copy())
        x = A @ x
    predicted, actual = np.array(predicted), deviation[: len(predicted)]
    assert len(predicted) >= 15
    assert np.abs(predicted - actual).max() < 1e-5 * np.abs(actual).max()
    rho = point_spectrum(laws, nominal.topology, point).max()
    growth = (np.abs(actual[-1]).max() / np.abs(actual[-11]).max()) ** 0.1
    assert (rho > 1.0) == (growth > 1.0) == (scale > 1.0)


@pytest.mark.parametrize("sensor", [{"counts_per_rev": 1e12}, {"counts_per_rev": 1e12, "cutoff_hz": 1000.0}])
def test_the_linearization_with_encoders_is_the_loop_they_measure(sensor):
    """With every axis measured through encoders (counts 6e-12 rad, far below the 10 nrad start), the
    check's A, the estimated velocity v^_k = g (q_k - q_{k-1}) + r v^_{k-1} in it, predicts the run
    to the counts' share of it; the loop linearized with the exact velocity is off by more than 5 %."""
    offsets = (1e-8, -0.5e-8, 0.8e-8)
    nominal, spec = _at_rest(1.0, sensor=sensor), _at_rest(1.0, offsets, sensor)
    laws, point = check.laws_of(nominal), check.prepare(nominal).check.points[0]
    deviation = run_reference(spec).q_true - run_reference(nominal).q_true

    def predicted(point, memory: bool) -> np.ndarray:
        A = closed_loop(laws, nominal.topology, point)
        x = np.zeros(A.shape[0])
        x[0:9:3] = deviation[0]  # per agent [q, v, successor_y], then the encoders' [q_{k-1}, v^_{k-1}]
        if memory:
            x[9::2] = deviation[0]  # at rest before step 0: q_{-1} = q_0, v^_{-1} = 0
        out = []
        for _ in range(deviation.shape[0]):
            out.append(x[0:9:3].copy())
            x = A @ x
        return np.array(out)

    scale = np.abs(deviation).max()
    assert np.abs(predicted(point, True) - deviation).max() < 5e-3 * scale
    exact = dataclasses.replace(point, agents=tuple(dataclasses.replace(a, velocity_estimate=()) for a in point.agents))
    assert np.abs(predicted(exact, False) - deviation).max() > 0.05 * scale


def test_every_run_has_a_finite_divergence_bound_from_its_plan():
    """monitor.error_bound defaults to 10 x the largest |x^d| of the agent's plan (at least 10 units):
    the Ch.3 line's axes move 6.28, 3.14 and 4.71 rad (as the scenario rounds 2 pi); the formation's
    robots reach up to 63.8 m."""
    bounds = [a.monitor.error_bound for a in load(SCENARIOS / "ch3_unequal_sync.yaml").agents]
    assert bounds == pytest.approx([62.8, 31.4, 47.1])
    assert load(SCENARIOS / "ch3_unequal_sync.yaml", ["monitor.error_bound=5"]).agents[0].monitor.error_bound == 5.0
    # 20 Hz with K_r = 400: the formation blows up at once, and the watch names the robot and |e|
    _, prepared, _ = verdict("ch8_realtime_formation.yaml", ["law.gains.k_r=400"])
    assert prepared.check.reference_failure.startswith("agent 1 diverged at step 3: |e| = 7722")
    assert "beyond monitor.error_bound = 637.6" in prepared.check.reference_failure
