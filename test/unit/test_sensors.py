"""Encoders (sync_sim.plants.sensors): counts floored, velocity by differenced counts, the optional
low-pass, the scenario's sensor field refused with a reason, and the true state left alone."""

import math
import subprocess
import sys

import numpy as np
import pytest

from support import SCENARIOS
from sync_sim.plants import AXIS_PRESETS, Encoder, EncoderSpec, MotionAxis, PlantSet, resolve_encoder, resolve_plant
from sync_sim.plants.arm import Manipulator, read_urdf
from sync_tools.reference import run_reference
from sync_tools.scenario import ScenarioError, load

DT = 0.00025
COUNTS_PER_RAD = 10_000 / (2.0 * math.pi)  # the book's Ch.3 encoder on a motor_rad axis


def encoder(q0=0.0, v0=0.0, cutoff_hz=None, n=COUNTS_PER_RAD) -> Encoder:
    return Encoder(EncoderSpec((n,), cutoff_hz), [q0], [v0], DT)


def test_position_is_floored_to_counts_from_the_start_in_both_directions():
    enc = encoder(q0=0.3)
    quantum = 1.0 / COUNTS_PER_RAD
    for q in (
        0.3 + 0.4 * quantum,
        0.3 + 1.0001 * quantum,
        0.3 + 7.9 * quantum,
        0.3 - 0.2 * quantum,
        0.3 - 3.5 * quantum,
    ):
        enc.read(np.array([q]))
        counts = math.floor((q - 0.3) * COUNTS_PER_RAD)
        assert enc.counts[0] == counts and enc.q[0] == 0.3 + counts / COUNTS_PER_RAD
        # A truncating counter reads 0 to 1 count below the true position, whichever way it moved.
        assert 0.0 <= q - enc.q[0] < quantum * (1 + 1e-9)


def test_the_first_measurement_is_the_initial_state():
    enc = encoder(q0=1.25, v0=-0.5, cutoff_hz=300.0)
    assert enc.q.tolist() == [1.25] and enc.v.tolist() == [-0.5]


def test_velocity_is_the_difference_of_counts_over_the_period():
    enc = encoder()
    v_true, quantum_rate = 16.0, 1.0 / (COUNTS_PER_RAD * DT)  # 2.5 rad/s per count at 4 kHz
    readings = []
    for k in range(1, 401):
        previous = enc.counts.copy()
        enc.read(np.array([v_true * k * DT]))
        assert enc.v[0] == (enc.counts[0] - previous[0]) * quantum_rate
        readings.append(enc.v[0])
    readings = np.array(readings)
    # Every reading is a whole number of counts per period, and they average to the true speed.
    assert np.allclose(readings / quantum_rate, np.round(readings / quantum_rate), atol=1e-9)
    assert set(np.round(readings / quantum_rate)) == {6.0, 7.0}  # 16 rad/s = 6.37 counts per period
    assert abs(readings.mean() - v_true) < quantum_rate / 400


def test_the_low_pass_is_a_first_order_lag_at_its_cutoff():
    cutoff = 200.0
    a = 1.0 - math.exp(-2.0 * math.pi * cutoff * DT)
    filtered, plain = encoder(cutoff_hz=cutoff), encoder()
    expected = 0.0
    for k in range(1, 200):
        q = np.array([30.0 * k * DT])
        filtered.read(q)
        plain.read(q)
        expected += a * (plain.v[0] - expected)
        assert filtered.v[0] == pytest.approx(expected, rel=1e-12)
    # After 199 periods (~8 time constants) it has settled on the mean speed of the counts.
    assert filtered.v[0] == pytest.approx(30.0, rel=0.05)
    assert EncoderSpec((1.0,), cutoff).velocity_estimate(DT) == (a / DT, 1.0 - a)
    assert EncoderSpec((1.0,)).velocity_estimate(DT) == (1.0 / DT, 0.0)


def test_resolutions_follow_the_plant_geometry():
    drill, table = MotionAxis(AXIS_PRESETS["pcb_drill_x"]), MotionAxis(AXIS_PRESETS["cnc_table_x"])
    assert resolve_encoder({"counts_per_rev": 10000}, drill, DT, "s").counts_per_unit == (10000 / (2 * math.pi),)
    # A motor encoder over a 10 mm lead: 1 um of carriage per count; a 1 um linear scale alike.
    assert resolve_encoder({"counts_per_rev": 10000}, table, 1e-3, "s").counts_per_unit == (1e6,)
    assert resolve_encoder({"counts_per_m": 1e6}, table, 1e-3, "s").counts_per_unit == (1e6,)
    arm = Manipulator(read_urdf("crs_a460_3dof"))
    spec = resolve_encoder({"counts_per_rev": [4000, 4000, 2000], "cutoff_hz": 100.0}, arm, 1e-3, "s")
    assert spec.counts_per_unit == pytest.approx([4000 / (2 * math.pi)] * 2 + [2000 / (2 * math.pi)])
    assert spec.cutoff_hz == 100.0 and resolve_encoder(None, arm, 1e-3, "s") is None


@pytest.mark.parametrize(
    "sensor, message",
    [
        (
            "{counts_per_rev: 0}",
            "agents.0.sensor.counts_per_rev: 0 outside the allowed range (0, 1e12] counts/rev",
        ),
        (
            "{counts_per_rev: -10000}",
            "agents.0.sensor.counts_per_rev: -10000 outside the allowed range (0, 1e12] counts/rev",
        ),
        ("{counts_per_rev: .nan}", "agents.0.sensor.counts_per_rev: expected a finite number, got nan"),
        ("{counts_per_rev: .inf}", "agents.0.sensor.counts_per_rev: expected a finite number, got inf"),
        ("{counts_per_rev: true}", "agents.0.sensor.counts_per_rev: expected a finite number, got True"),
        ("{counts_per_rev: '10000'}", "agents.0.sensor.counts_per_rev: expected a finite number, got '10000'"),
        ("{counts_per_rev: [100, 100]}", "agents.0.sensor.counts_per_rev: need 1 number (one per DOF), got [100, 100]"),
        (
            "{counts_per_m: 1.0e13}",
            "agents.0.sensor.counts_per_m: 10000000000000.0 outside the allowed range (0, 1e12] counts/m",
        ),
        ("{counts_per_rev: 100, counts_per_m: 100}", "agents.0.sensor: give exactly one of counts_per_rev"),
        (
            "{cutoff_hz: 100.0}",
            "agents.0.sensor: give exactly one of counts_per_rev (a rotary encoder) and "
            "counts_per_m (a linear scale), got neither",
        ),
        (
            "{counts_per_rev: 100, cutoff_hz: 2000.0}",
            "agents.0.sensor.cutoff_hz: 2000.0 outside the allowed range (0, 1/(2 dt) = 2000) Hz",
        ),
        (
            "{counts_per_rev: 100, cutoff_hz: 0.0}",
            "agents.0.sensor.cutoff_hz: 0.0 outside the allowed range (0, 1/(2 dt) = 2000) Hz",
        ),
        (
            "{counts_per_rev: 100, lines: 2500}",
            "agents.0.sensor.lines: unknown field for sensor; allowed: counts_per_rev, counts_per_m, cutoff_hz",
        ),
        ("10000", "agents.0.sensor: expected a mapping of counts_per_rev, counts_per_m, cutoff_hz"),
    ],
)
def test_a_bad_sensor_is_refused_naming_the_field_and_what_is_allowed(sensor, message):
    with pytest.raises(ScenarioError) as err:
        load(SCENARIOS / "ch3_tracking_sync.yaml", [f"agents.0.sensor={sensor}"])
    assert message in str(err.value)


def test_a_mobile_robot_takes_no_encoder():
    with pytest.raises(ScenarioError, match=r"agents.1.sensor: this plant has no encoder model"):
        load(SCENARIOS / "ch8_triangle_sync.yaml", ["agents.1.sensor={counts_per_rev: 1000}"])


def test_the_launcher_refuses_a_zero_resolution_with_exit_2_before_anything_starts():
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "sync_tools.launch",
            str(SCENARIOS / "ch3_tracking_encoder.yaml"),
            "--set",
            "agents.2.sensor.counts_per_rev=0",
            "--check",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert "agents.2.sensor.counts_per_rev: 0 outside the allowed range (0, 1e12] counts/rev" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_the_format_lists_the_sensor_fields():
    from sync_tools.schema import describe

    text = describe()
    section = text[text.index("agents[i].sensor") :]
    assert all(name in section.split("\n\n")[0] for name in ("counts_per_rev", "counts_per_m", "cutoff_hz"))


def test_encoders_do_not_touch_the_true_state():
    entries = [{"kind": "axis", "plant": name} for name in ("pcb_drill_x", "pcb_drill_y", "pcb_drill_z")]
    plants = [resolve_plant(e) for e in entries]
    bare = PlantSet(plants, [], "rk4", 4)
    sensed = PlantSet(plants, [], "rk4", 4, [encoder(), None, encoder(cutoff_hz=500.0)])
    rng = np.random.default_rng(3)
    for k in range(300):
        efforts = [np.array([x]) for x in rng.uniform(-5.0, 5.0, 3)]
        for p in (bare, sensed):
            p.step(k * DT, DT, efforts)
        assert all(np.array_equal(a, b) for a, b in zip(bare.q + bare.v, sensed.q + sensed.v)), k
        # The unsensed agent is measured as its true state; the others one count or less below it.
        assert sensed.measured(1)[0] is sensed.q[1] and sensed.measured(1)[1] is sensed.v[1]
        for i in (0, 2):
            assert 0.0 <= sensed.q[i][0] - sensed.measured(i)[0][0] < 1.0 / COUNTS_PER_RAD * (1 + 1e-9)


def test_the_reference_scores_the_true_state_and_keeps_the_measured_one():
    spec = load(SCENARIOS / "ch3_tracking_encoder.yaml", ["duration=0.05"])
    run = run_reference(spec)
    quantum = 2.0 * math.pi / 10_000
    below = run.q_true - run.q
    assert np.all(below >= 0.0) and np.all(below < quantum * (1 + 1e-9)) and below.max() > 0.5 * quantum
    assert np.array_equal(run.e, run.x_d - run.q) and np.array_equal(run.e_true, run.x_d - run.q_true)
    assert np.array_equal(run.w_true, run.c * run.e_true)
    bare = run_reference(load(SCENARIOS / "ch3_tracking_sync.yaml", ["duration=0.05"]))
    assert bare.q_true is bare.q and bare.e_true is bare.e and bare.w_true is bare.w
