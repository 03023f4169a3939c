"""PlantSet's stacked integration (axes and mobile robots of one class in one integrator call)
against the per-plant loop it replaced, under feedback, saturation, effort pulses and faults.

The loop is kept here as the oracle (`LoopPlantSet`): every plant integrated alone through its
model's own `acceleration`. Mobile robots, arms and axes without Coulomb friction match it bit for
bit; axes with Coulomb friction to round-off, as numpy's vectorized tanh and the C library's
differ by an ulp in about a third of the arguments.
"""

import math
from dataclasses import asdict

import numpy as np
import pytest

from sync_sim.plants import AXIS_PRESETS, PlantSet, build_disturbances, resolve_disturbances, resolve_plant
from sync_sim.plants.disturbances import disturbance_at, efficiency_at

AXIS_STEPS = 2000
AXIS_DT = 2.5e-4  # the Ch.3 test bed's 4 kHz loop
# PD gains per preset (effort per state unit, and per state unit/s): the book's Ch.3 gains on the
# motor-angle axes, a damped 10 Hz loop on the Ch.4 table's carriage metres.
PD = {"motor_rad": (2069.0, 1.114), "carriage_m": (2000.0, 40.0)}


class LoopPlantSet(PlantSet):
    """PlantSet as it stepped before stacking: one integrator call per plant, with its model's
    scalar `acceleration`, and eta, d, forces and the saturation per agent."""

    def step(self, t, dt, efforts):
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            model = plant.model
            eta = efficiency_at(self.faults, i + 1, t) if self.faults else 1.0
            d = disturbance_at(self.pulses, i + 1, t, model.n_effort) if self.pulses else 0.0
            forces = [(frame_id, np.array(p.force)) for p, frame_id in self.forces[i] if p.active(t)]
            if eta != 1.0:
                tau = eta * np.asarray(tau, dtype=float)
            self.applied[i] = np.array(model.applied_effort(tau, d), dtype=float, ndmin=1)
            extra = (forces,) if forces else ()
            self.q[i], self.v[i] = self.integrate(
                lambda tk, q, v, model=model, tau=tau, d=d, extra=extra: model.acceleration(tk, q, v, tau, d, *extra),
                t,
                self.q[i],
                self.v[i],
                dt,
                self.substeps,
            )


def axis_entries(presets, rng):
    return [
        {
            "kind": "axis",
            "plant": name,
            "initial": {
                "q": [rng.normal(scale=0.01 if AXIS_PRESETS[name].position_unit == "carriage_m" else 1.0)],
                "v": [rng.normal()],
            },
        }
        for name in presets
    ]


def both(entries, raw_disturbances, integrator, substeps):
    """The stacked PlantSet and the loop over the same plants and disturbances."""
    out = []
    for cls in (PlantSet, LoopPlantSet):
        plants = [resolve_plant(e) for e in entries]
        out.append(
            cls(plants, build_disturbances(resolve_disturbances(raw_disturbances, plants)), integrator, substeps)
        )
    return out


def axis_efforts(plants, k):
    """PD towards a target that jumps at 0.1 s (a saturating start for the motor axes) plus a
    sinusoid: closed loop, so the two runs' states feed back into their efforts."""
    t = k * AXIS_DT
    out = []
    for i, (plant, q, v) in enumerate(zip(plants.plants, plants.q, plants.v)):
        unit = plant.model.params.position_unit
        k_p, k_d = PD[unit]
        target = (0.05 if unit == "carriage_m" else 6.28) * (i % 3 - 1) * (t >= 0.1)
        out.append(k_p * (target - q) - k_d * v + 0.5 * math.sin(40.0 * t + i))
    return out


def run_axes(stacked, loop, steps=AXIS_STEPS):
    """Both sets stepped side by side; per agent the largest |difference| of q, v, applied over the
    run, and the largest |value| of the loop's."""
    n = len(stacked.plants)
    diff, scale = np.zeros((3, n)), np.zeros((3, n))
    for k in range(steps):
        for s in (stacked, loop):
            s.step(k * AXIS_DT, AXIS_DT, axis_efforts(s, k))
        for row, (a, b) in enumerate(((stacked.q, loop.q), (stacked.v, loop.v), (stacked.applied, loop.applied))):
            for i in range(n):
                assert a[i].shape == b[i].shape == (1,)
                diff[row, i] = max(diff[row, i], abs(a[i][0] - b[i][0]))
                scale[row, i] = max(scale[row, i], abs(b[i][0]))
    return diff, scale


AXIS_DISTURBANCES = [
    {"agent": 3, "start": 0.09, "end": 0.13, "amplitude": 1.0},  # the book's Fig 3.11 pulse
    {"agent": 5, "start": 0.2, "end": 0.3, "amplitude": -4.0},
    {"agent": 2, "start": 0.15, "efficiency": 0.3},  # a weak drive from 0.15 s on
    {"agent": 5, "start": 0.25, "end": 0.4, "efficiency": 0.5},  # overlaps agent 5's pulse
    {"agent": 7, "start": 0.05, "end": 0.35, "efficiency": 0.0},  # a dead drive, then back
]


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit_euler"])
def test_stacked_axes_equal_the_per_plant_loop_to_round_off(integrator):
    presets = ["pcb_drill_x", "pcb_drill_y", "pcb_drill_z", "cnc_table_x", "cnc_table_y"] * 2
    entries = axis_entries(presets, np.random.default_rng(0))
    stacked, loop = both(entries, AXIS_DISTURBANCES, integrator, 4)
    assert len(stacked._stacks) == 1 and not stacked._alone  # one integrator call for all ten
    diff, scale = run_axes(stacked, loop)
    assert np.all(scale > 0)
    assert np.all(diff <= 1e-12 * scale), (diff / scale).max()


def test_stacked_axes_without_coulomb_friction_equal_the_loop_bit_for_bit():
    # F_c = 0 takes tanh out of x'' (0 tanh(.) adds +-0), so every other operation must match exactly.
    entries = axis_entries(["pcb_drill_x", "pcb_drill_z", "cnc_table_y"] * 2, np.random.default_rng(1))
    for e in entries:
        e["plant"] = {**asdict(AXIS_PRESETS[e["plant"]]), "coulomb_Nm": 0.0}
    stacked, loop = both(entries, AXIS_DISTURBANCES[:3], "rk4", 4)
    diff, _ = run_axes(stacked, loop)
    assert np.all(diff == 0.0)


def mixed_entries():
    arm = {"kind": "arm", "plant": {"urdf": "planar_2link"}, "initial": {"q": [2.0944, -0.5236], "v": [0.5, -0.3]}}
    return [
        {"kind": "axis", "plant": "pcb_drill_x", "initial": {"q": [0.2], "v": [1.0]}},
        {"kind": "mobile", "plant": "pioneer_p3dx", "initial": {"q": [0.1, -0.2, 0.8]}},
        arm,
        {
            "kind": "mobile",
            "plant": {"model": "point_mass", "mass_kg": 2.0, "yaw_inertia_kgm2": 0.1, "effort_limit": [3.0, 3.0, 0.5]},
        },
        {"kind": "axis", "plant": "cnc_table_y"},
        {
            "kind": "mobile",
            "plant": {
                "model": "diff_drive",
                "mass_kg": 5.0,
                "yaw_inertia_kgm2": 0.2,
                "wheel_radius_m": 0.05,
                "half_track_m": 0.2,
                "effort_limit": 0.4,
            },
            "initial": {"q": [1.0, 2.0, -2.5], "v": [0.3 * math.cos(-2.5), 0.3 * math.sin(-2.5), 0.1]},
        },
        arm,
        {"kind": "mobile", "plant": "pioneer_point_mass", "initial": {"v": [0.2, -0.1, 0.3]}},
        {"kind": "axis", "plant": "pcb_drill_z"},
    ]


MIXED_DISTURBANCES = [
    {"agent": 2, "start": 0.3, "end": 0.6, "amplitude": [0.2, -0.1]},
    {"agent": 4, "start": 0.1, "end": 0.5, "amplitude": 2.0},  # into the saturation
    {"agent": 6, "start": 0.2, "efficiency": 0.4},
    {"agent": 3, "start": 0.5, "end": 0.75, "force": [5.0, -3.0, 0.0]},  # a push on an arm
    {"agent": 7, "start": 0.2, "end": 0.7, "efficiency": 0.7},
    {"agent": 9, "start": 0.1, "end": 0.2, "amplitude": 1.0},
    {"agent": 1, "start": 0.0, "efficiency": 0.9},
]


def mixed_efforts(plants, t):
    out = []
    for i, (plant, q, v) in enumerate(zip(plants.plants, plants.q, plants.v)):
        phase = np.arange(plant.n_effort) + i
        if plant.spec.kind == "axis":
            k_p, k_d = PD[plant.model.params.position_unit]
            out.append(k_p * (0.01 - q) - k_d * v)
        else:  # open loop, as the mobile robots and the arms only need to move
            out.append(0.5 * np.sin(3.0 * t + phase) + (0.1 * np.cos(q[: plant.n_effort]) if i % 2 else 0.0))
    return out


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit_euler"])
def test_a_mixed_set_steps_each_kind_in_its_stack_and_the_arms_alone(integrator):
    stacked, loop = both(mixed_entries(), MIXED_DISTURBANCES, integrator, 4)
    stacks = {type(batch).__name__: rows for rows, batch, _, _ in stacked._stacks}
    assert stacks == {"AxisBatch": [0, 4, 8], "DiffDriveBatch": [1, 5], "PointMassBatch": [3, 7]}
    assert stacked._alone == [2, 6]
    dt = 1e-3
    worst = 0.0
    for k in range(1000):
        for s in (stacked, loop):
            s.step(k * dt, dt, mixed_efforts(s, k * dt))
        for i, plant in enumerate(stacked.plants):
            for a, b in ((stacked.q[i], loop.q[i]), (stacked.v[i], loop.v[i]), (stacked.applied[i], loop.applied[i])):
                assert a.shape == b.shape
                if plant.spec.kind == "axis":
                    worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0))))
                else:
                    assert np.array_equal(a, b), (k, i)
    assert worst <= 1e-12
    assert stacked.diverged(999) is None


def test_a_kept_state_is_not_overwritten_and_a_rebound_state_is_stepped_from():
    stacked, loop = both(mixed_entries(), [], "rk4", 2)
    kept = list(stacked.q)
    before = [q.copy() for q in kept]
    efforts = mixed_efforts(stacked, 0.0)
    stacked.step(0.0, 1e-3, efforts)
    assert all(np.array_equal(a, b) for a, b in zip(kept, before))
    for s in (stacked, loop):
        s.q[1] = np.array([5.0, 5.0, 0.3])  # one agent of a stack moved by hand
        s.v = [np.zeros_like(v) for v in s.v]  # and every velocity rebound
    loop.q[:] = [q.copy() for q in stacked.q]
    for s in (stacked, loop):
        s.step(1e-3, 1e-3, efforts)
    assert all(np.array_equal(a, b) for a, b in zip(stacked.q[1:4], loop.q[1:4]))
    assert stacked.q[0] == pytest.approx(loop.q[0], rel=1e-14)
