"""Book Ch.5 (seeds/book-ch4-5.md §4): the CRS arms' synchronized run and the four arms' model-based
one through the real graph in lockstep, asserted from their bags; the four arms' synchronized runs
(pushed and not) and the independent baselines in process.

Experiment (Sec 5.4, Figs 5.5-5.8): two CRS A460 arms in joint space, adaptive synchronization
against independent adaptive control. Simulation (Sec 5.5, Figs 5.10-5.17, claims C7-C10): four
planar 2-link arms in Cartesian space, with and without a push on arm 1 from 0.5 to 0.75 s. The
ablations (beta = 0 with K_eps kept) run in-process too: the graph equals the reference bit for bit
(test_the_graph_equals_the_reference). Last, the proof's Lyapunov function (4.14) along a graph run
of the model-based law (4.12).
"""

import numpy as np
import pinocchio as pin
import pytest

from support import SCENARIOS, record_runs
from sync_control.core.laws.manipulator import lyapunov_function
from sync_control.core.tasks import CartesianSpace
from sync_control.core.urdf import robot_model
from sync_control.ros.convert import desired_from_msg, stamp_ns
from sync_tools.bag.reader import decode, read_messages
from sync_tools.reference import run_reference
from sync_tools.rundir import RUN_SPEC_FILE, recorded_run_dir
from sync_tools.runs import run_from_bag
from sync_tools.scenario import RunSpec, load

GRAPH_RUNS = {"crs_sync": 215, "four_arms_model_based": 221}
IN_PROCESS = (
    "crs_independent",
    "four_arms_sync",
    "four_arms_independent",
    "four_arms_disturbed_sync",
    "four_arms_disturbed_independent",
)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    return record_runs(
        tmp_path_factory.mktemp("ch5"),
        {name: (SCENARIOS / f"ch5_{name}.yaml", [], domain) for name, domain in GRAPH_RUNS.items()},
    )


@pytest.fixture(scope="module")
def runs(bags):
    return {
        **{name: run_from_bag(bag) for name, bag in bags.items()},
        **{name: run_reference(load(SCENARIOS / f"ch5_{name}.yaml")) for name in IN_PROCESS},
    }


def peak_eps(run):
    """Peak |eps_i| per agent (max over time and DOF), in the task's units times c."""
    return np.max(np.abs(run.eps()), axis=(0, 2))


def peak_e(run):
    """Peak |e_i| per agent and DOF."""
    return np.max(np.abs(run.e), axis=0)


def test_the_graph_equals_the_reference(runs):
    reference = run_reference(load(SCENARIOS / "ch5_four_arms_model_based.yaml"))
    assert np.array_equal(runs["four_arms_model_based"].tau, reference.tau)
    assert np.array_equal(runs["four_arms_model_based"].e, reference.e)


# --- Sec 5.4: two CRS A460 arms -----------------------------------------------------------------


def test_crs_synchronization_errors_are_several_times_smaller(runs):
    """Figs 5.5 vs 5.8: joint sync errors about 5x smaller with synchronization (C5)."""
    sync = np.max(np.abs(runs["crs_sync"].eps()), axis=(0, 1))
    independent = np.max(np.abs(runs["crs_independent"].eps()), axis=(0, 1))
    assert np.all(sync <= independent), (np.degrees(sync), np.degrees(independent))
    assert independent.max() / sync.max() >= 5.0, (np.degrees(sync), np.degrees(independent))


def test_crs_tracking_is_similar(runs):
    """Figs 5.6 vs 5.7: each joint's peak tracking error within 25 % between the two laws."""
    assert np.allclose(peak_e(runs["crs_sync"]), peak_e(runs["crs_independent"]), rtol=0.25, atol=np.radians(0.05))


def test_crs_ablation_keeps_most_of_the_independent_error():
    """beta = 0 with K_eps = 10 kept: the peak sync error stays within 20 % of independent control."""
    ablation, independent = (
        np.max(np.abs(run_reference(load(SCENARIOS / f"ch5_crs_{n}.yaml")).eps())) for n in ("ablation", "independent")
    )
    assert ablation == pytest.approx(independent, rel=0.2)


# --- Sec 5.5: four planar arms ------------------------------------------------------------------


def test_four_arm_tracking_is_similar_and_converges(runs):
    """C7 (Figs 5.10, 5.12): peaks of a few mm to about 10 mm in both, converging by 5 s."""
    for name in ("four_arms_sync", "four_arms_independent"):
        run = runs[name]
        peak = np.linalg.norm(run.e, axis=2).max(axis=0)
        assert np.all((2e-3 < peak) & (peak < 20e-3)), (name, peak)
        assert np.linalg.norm(run.e[-1], axis=1).max() < 0.05 * peak.max()
    ratio = np.linalg.norm(runs["four_arms_sync"].e, axis=2).max(axis=0) / np.linalg.norm(
        runs["four_arms_independent"].e, axis=2
    ).max(axis=0)
    assert np.all((0.75 < ratio) & (ratio < 1.33)), ratio


def test_four_arm_synchronization_errors_are_about_four_times_smaller(runs):
    """C8 (Figs 5.11 vs 5.13): the largest eps at least 4x smaller under synchronization."""
    sync, independent = peak_eps(runs["four_arms_sync"]), peak_eps(runs["four_arms_independent"])
    assert independent.max() / sync.max() >= 4.0, (sync, independent)


def test_four_arm_ablation_shows_most_of_the_gain_is_beta(runs):
    """beta = 0 with K_eps kept: better than independent, but the beta coupling gives the rest."""
    ablation = peak_eps(run_reference(load(SCENARIOS / "ch5_four_arms_ablation.yaml"))).max()
    sync, independent = peak_eps(runs["four_arms_sync"]).max(), peak_eps(runs["four_arms_independent"]).max()
    assert sync < 0.5 * ablation and ablation < independent


def test_a_push_on_arm_1_moves_every_arm_only_under_synchronization(runs):
    """C9-C10 (Figs 5.14-5.17): with coupling all four arms answer the push on arm 1; without it
    arms 2-4 run exactly as undisturbed while arm 1 deviates, and eps_1, eps_4 grow large."""

    def response(name):
        return np.linalg.norm(runs[f"four_arms_disturbed_{name}"].e - runs[f"four_arms_{name}"].e, axis=2).max(axis=0)

    sync, independent = response("sync"), response("independent")
    assert np.all(sync[1:] > 0.1 * sync[0]), sync
    assert independent[0] > 0.0 and np.all(independent[1:] == 0.0), independent
    eps_sync, eps_independent = (
        peak_eps(runs["four_arms_disturbed_sync"]),
        peak_eps(runs["four_arms_disturbed_independent"]),
    )
    assert eps_independent[0] > 10 * eps_sync[0] and eps_independent[3] > 10 * eps_sync[3]
    assert independent[0] > 2.0 * sync.max()


# --- Lyapunov function of the model-based law -----------------------------------------------------


def lyapunov_along(bag):
    """V(t_k) of (4.14) from a recorded run: joint states, desired motion and the published w."""
    s = RunSpec.read(recorded_run_dir(bag) / RUN_SPEC_FILE)
    gains = s.agents[0].gains
    beta, lam, k_eps = gains["beta"], gains["lam"], gains["k_eps"]
    tasks = []
    for agent in s.agents:
        model, config = robot_model(agent.robot_description), agent.model
        tasks.append(
            (model, model.createData(), CartesianSpace(model, config["frame"], config["axes"], config["base"]))
        )
    by_topic = {}
    for topic, type_name, _t, raw in read_messages(bag):
        if topic.endswith(("/state", "/desired", "/sync_error")):
            by_topic.setdefault(topic, []).append(decode(type_name, raw))
    n, steps, dt = s.n, s.steps, 1e-9 * s.dt_ns

    def per_step(topic, fields):
        out = np.full((steps, n, len(fields), 2), np.nan)
        for i in range(1, n + 1):
            for m in by_topic[f"/agent_{i}/{topic}"]:
                k = m.step if topic == "sync_error" else stamp_ns(m.header.stamp) // s.dt_ns
                # a DesiredState holds a block of steps from its stamp on
                samples = desired_from_msg(m, 2) if topic == "desired" else [m]
                for j, sample in enumerate(samples):
                    if k + j < steps:
                        out[k + j, i - 1] = [getattr(sample, f) for f in fields]
        return out

    q, v = np.moveaxis(per_step("state", ("position", "velocity")), 2, 0)
    x_dot_d, c = np.moveaxis(per_step("desired", ("x_dot", "c")), 2, 0)
    w = per_step("sync_error", ("w",))[:, :, 0]
    eps, d_eps = s.topology.eps_all(w), s.topology.laplacian_all(w)
    integral = np.concatenate([np.zeros((1, n, 2)), np.cumsum(dt * d_eps, axis=0)[:-1]])
    values = []
    for k in range(steps):
        inertia, slide = [], []
        for i, (model, data, task) in enumerate(tasks):
            point = task.update(q[k, i], v[k, i])
            x_dot, j_inv = point.x_dot, point.inverse
            inertia.append(j_inv.T @ pin.crba(model, data, q[k, i]) @ j_inv)
            big_e = w[k, i] + beta * integral[k, i]
            r = c[k, i] * (x_dot_d[k, i] - x_dot) + beta * d_eps[k, i] + lam * big_e
            slide.append(r / c[k, i])
        values.append(lyapunov_function(np.array(inertia), np.array(slide), eps[k], integral[k], beta, lam, k_eps))
    return np.array(values)


def test_the_lyapunov_function_of_the_model_based_law_does_not_increase(bags):
    """(4.14)-(4.21): V' <= 0. Sampled at 1 kHz with the effort held over each period, V may rise
    by the discretization error only: no step's rise exceeds 1e-6 of V(0) (measured: none rises)."""
    v = lyapunov_along(bags["four_arms_model_based"])
    assert np.diff(v).max() <= 1e-6 * v[0], (np.diff(v).max(), v[0])
    assert v[-1] < 0.1 * v[0], (v[0], v[-1])
