"""The nonlinear-dynamics toolkit (sync_tools.analysis) in this process: sections, exponents,
classification, bad input. Short integrations: these test the machinery; the paper's claims are in
test/reproduction/test_paper.py, the sweeps' processes (pool, Ctrl-C, cluster) in
test_sweep_processes.py."""

import time

import numpy as np
import pytest
import yaml

from support import SCENARIOS
from support import analysis_case as short
from sync_tools.analysis import cli
from sync_tools.analysis.config import as_plain, check_case, with_value
from sync_tools.analysis.floquet import monodromy, multipliers
from sync_tools.analysis.integrate import strobe
from sync_tools.analysis.lyapunov import spectrum
from sync_tools.analysis.point import analyze_point
from sync_tools.analysis.regimes import classify, period_of
from sync_tools.analysis.sweep import plan_for, run_sweep, sweep_values
from sync_tools.analysis.systems import build_system

pytestmark = pytest.mark.inprocess  # no ROS graph (conftest)

CASES = yaml.safe_load((SCENARIOS / "analysis" / "paper_assumed.yaml").read_text())["cases"]


def test_bad_sweep_input_gets_one_clear_error():
    for args, match in (
        ((0.0, 0.0, 0.01), "empty"),
        ((1.0, 0.0, 0.01), "inverted"),
        ((0.0, 1.0, 0.0), r"--step: 0.0 outside the allowed range \(0, inf\)"),
        ((0.0, 1.0, 0.3), "whole steps"),
    ):
        with pytest.raises(ValueError, match=match):
            sweep_values(*args)
    assert len(sweep_values(0.0, 4.15, 0.01)) == 416
    case = check_case(short())
    with pytest.raises(ValueError, match="not a parameter of this case; one of friction.viscous"):
        with_value(case, "friction.viscosity", 1.0)
    with pytest.raises(
        ValueError, match=r"--param friction.viscous: -1.0 outside the allowed range \[0, 100\] N m s/rad"
    ):
        with_value(case, "friction.viscous", -1.0)
    raw = short()
    raw["friction"] = dict(raw["friction"], smoothing=0.0)
    with pytest.raises(ValueError, match=r"friction.smoothing: 0.0 outside the allowed range \(0, 10\] rad/s"):
        check_case(raw)
    with pytest.raises(ValueError, match="cases.x.system"):
        check_case({**short(), "system": "pid"}, "cases.x")


def test_cli_errors_exit_2_naming_the_option(capsys):
    assert (
        cli.main(
            [
                "sweep",
                "opcl_swing",
                "--param",
                "friction.viscous",
                "--start",
                "1",
                "--stop",
                "1",
                "--step",
                "0.1",
                "--out",
                "/nonexistent/x",
            ]
        )
        == 2
    )
    assert "--stop: the range [1.0, 1.0] is empty" in capsys.readouterr().err
    assert cli.main(["run", "no_such_case"]) == 2
    assert "CASE: 'no_such_case' is not a case" in capsys.readouterr().err
    assert cli.main(["run", "opcl_swing", "--set", "friction.viscous=x"]) == 2
    assert "--set: 'friction.viscous=x' is not PARAMETER=NUMBER" in capsys.readouterr().err
    assert cli.main(["run", "opcl_swing", "--set", "integration.steps=3"]) == 2
    assert "--set: 'integration.steps' is not a parameter of this case" in capsys.readouterr().err
    assert cli.main(["run", "opcl_swing", "--set", "friction.viscous=-1"]) == 2
    assert "--set friction.viscous: -1.0 outside the allowed range [0, 100] N m s/rad" in capsys.readouterr().err


def test_a_section_event_that_never_occurs_says_so():
    """Joint 2 of the neuron arm never crosses q'_2 = 0 downwards if the oscillator is silent (no
    tonic drive is allowed, so silence it by a huge inhibition of nothing: torque 0)."""
    raw = short("neuron_swing", 2, 2, 32)
    raw["controller"] = dict(raw["controller"], torque=0.0)
    raw["initial"] = {"q": [0.0, 0.0], "v": [0.0, 0.0]}
    with pytest.raises(ValueError, match="crossed 0 upwards 0 time"):
        analyze_point(raw, spectrum_periods=0, joints_exponents=False)


def test_an_unreachable_scheduler_is_one_clear_error_and_no_hang(tmp_path):
    plan = plan_for(short(), "friction.viscous", 0.0, 0.1, 0.1)
    started = time.monotonic()
    with pytest.raises(ConnectionError, match="no Dask scheduler answered at 'tcp://127.0.0.1:9'"):
        run_sweep(plan, tmp_path / "out", scheduler="tcp://127.0.0.1:9", connect_timeout_s=2.0, progress=False)
    assert time.monotonic() - started < 30


def test_continuation_restarts_a_rotation_where_it_left_off(tmp_path):
    """Continuation hands each point the previous point's final state. The rotation's angle has
    turned with its goal by then, so the state is restarted less the goal's whole turns
    (`restarted`): from it, one period at t = 0 reproduces one period at t = 12 T, and the
    continued sweep's first point is the fresh one's, its second from the first's end."""
    case = with_value(check_case(short("opcl_rotation", transient=8, sampled=4, steps=64)), "friction.viscous", 3.0)
    system = build_system([case])
    period = float(system.period[0])
    end = strobe(system, system.initial_state(), 64, 8, 4).points[:, -1]
    again = strobe(system, system.restarted(end, np.array([12 * period])), 64, 0, 1).points[:, 0]
    again = system.restarted(again, np.array([period]))[0]
    onward = strobe(system, end, 64, 0, 1, period=period)  # t from 0 again, with the turned angle: wrong
    later = system.restarted(strobe(system, system.initial_state(), 64, 9, 4).points[:, -1], np.array([13 * period]))[0]
    np.testing.assert_allclose(again, later, atol=1e-9)
    assert np.max(np.abs(onward.points[0, 0] - later)) > 1.0  # the unrestarted state is far off
    merged = {}
    for policy in ("fresh", "continuation"):
        plan = plan_for(as_plain(case), "friction.viscous", 3.0, 3.01, 0.01, policy=policy, tangent=False)
        merged[policy] = run_sweep(plan, tmp_path / policy, progress=False)
    np.testing.assert_array_equal(merged["continuation"]["points"][0], merged["fresh"]["points"][0])
    first_end = system.restarted(merged["continuation"]["points"][0, -1:], np.array([12 * period]))
    second = build_system([with_value(case, "friction.viscous", 3.01)])
    np.testing.assert_array_equal(merged["continuation"]["points"][1], strobe(second, first_end, 64, 8, 4).points[0])


def test_a_point_does_not_depend_on_its_batch():
    """Fresh points are independent: the same value integrated alone, in a batch of 2 and of 5 gives
    the same bits (larger batches may differ at round-off: README "The same numbers everywhere")."""
    case = check_case(short(transient=3, sampled=3))
    values = [0.0, 0.37, 1.0, 2.2, 4.15]
    runs = {}
    for batch in ([0.37], [0.0, 0.37], values):
        system = build_system([with_value(case, "friction.viscous", v) for v in batch])
        runs[len(batch)] = strobe(system, system.initial_state(), 64, 3, 3, tangent=True).points[batch.index(0.37)]
    assert np.array_equal(runs[1], runs[2]) and np.array_equal(runs[1], runs[5])


def test_the_spectrum_sums_to_the_mean_divergence_and_its_top_matches_the_tangent():
    """Benettin/QR on Pinocchio's derivatives: sum lambda_i = time average of tr J along the orbit
    (Liouville; 1 % here over 20 periods, friction smoothed over 0.5 rad/s so that 128 samples a period
    resolve tr J), and lambda_1 agrees in sign with the complex-step tangent."""
    case = with_value(check_case(short(transient=0, sampled=1, steps=128)), "friction.viscous", 2.0)
    case = with_value(case, "friction.smoothing", 0.5)
    system = build_system([case])
    x0 = system.initial_state()[0]
    spec = spectrum(system, 0, x0, 128, 0, 20)
    h = float(system.period[0]) / 128
    traces = []
    run = strobe(system, system.initial_state(), 128, 0, 20, samples=128)
    for k, state in enumerate(run.series[0]):
        traces.append(np.trace(system.jacobian(0, k * h, state)))
    assert spec.exponents.sum() == pytest.approx(np.mean(traces), rel=0.01)
    tangent = strobe(system, system.initial_state(), 128, 0, 20, tangent=True).lyapunov[0]
    assert spec.exponents[0] < 0 and tangent < 0


def test_the_spectrum_of_the_chaotic_rotation_is_finite_and_sums_to_its_mean_divergence():
    """The giant rotation (F_v = 1, chaotic) at the assumed smoothing 0.05: every exponent finite
    (re-orthonormalized 16 times a period: once a period lost the damped directions to round-off),
    and the sum within 2 % of the mean tr J over the same 9 periods. The window starts at 21 T
    with its own time: the rotation's goal turns with t, so a state must not be restarted at t = 0."""
    case = with_value(check_case(short("opcl_rotation", transient=20, sampled=10, steps=256)), "friction.viscous", 1.0)
    system = build_system([case])
    period = float(system.period[0])
    run = strobe(system, system.initial_state(), 256, 20, 10, samples=256)
    spec = spectrum(system, 0, run.points[0, 0], 256, 0, 9, t0=21 * period)
    h = period / 256
    traces = [np.trace(system.jacobian(0, (21 * 256 + k) * h, state)) for k, state in enumerate(run.series[0, 256:])]
    assert np.all(np.isfinite(spec.exponents)), spec.exponents
    assert spec.exponents[0] > 0
    assert spec.exponents.sum() == pytest.approx(np.mean(traces), rel=0.02)


def test_the_monodromy_is_the_flows_derivative_and_its_largest_multiplier_gives_lambda_1():
    """floquet: the complex-step monodromy over one period of the period-1 swing (F_v = 2) equals
    central differences of the RK4 flow (to 1e-6), and ln |mu_1| / T equals the complex-step
    lambda_1 of the same orbit (to 2 %): two routes to one number."""
    case = with_value(check_case(short(transient=30, sampled=40, steps=128)), "friction.viscous", 2.0)
    system = build_system([case])
    run = strobe(system, system.initial_state(), 128, 30, 40, tangent=True)
    period = float(system.period[0])
    x = run.points[0, -1]
    matrix = monodromy([case], x[None], np.array([70 * period]), 128, 1)[0]
    step = 1e-6
    m = len(x)
    starts = np.concatenate((x + step * np.eye(m), x - step * np.eye(m)))
    copies = build_system([case] * (2 * m))
    ends = strobe(copies, starts, 128, 0, 1).points[:, 0]  # the swing's goal repeats: t = 0 is t = 70 T
    differences = (ends[:m] - ends[m:]).T / (2 * step)
    np.testing.assert_allclose(matrix, differences, atol=1e-6)
    mu = multipliers([case], x[None], np.array([70 * period]), 128, [1])[0]
    assert np.log(abs(mu[0])) / period == pytest.approx(run.lyapunov[0], rel=0.02)


def test_the_adaptive_integrator_agrees_with_rk4_on_a_periodic_orbit():
    """DOP853 at rtol = atol = 1e-10 against RK4 at T/256 on a period-1 point (F_v = 4): section
    points within 1e-5 after the transient (2.4e-6 measured: RK4's error at h = 7.8 ms)."""
    raw = short(transient=25, sampled=3, steps=256)
    raw["friction"] = dict(raw["friction"], viscous=4.0)
    result = analyze_point(raw, spectrum_periods=0, joints_exponents=False, check_tolerance=1e-10)
    assert result.regime["regime"] == "period-1"
    assert result.check["max_section_difference"] < 1e-5, result.check


def test_classification_rules():
    rng = np.random.default_rng(0)
    two = np.tile([[0.1, 0.2, 0.3, 0.4], [0.5, 0.6, 0.7, 0.8]], (20, 1))
    assert period_of(two, 2) == 2 and classify(two, -0.2, 2.0, 2)["regime"] == "period-n"
    turns = two + np.array([2 * np.pi, -4 * np.pi, 0, 0])  # whole turns of the angles do not count
    assert period_of(np.vstack((two[:1], turns[1:2], two[2:])), 2) == 2
    angle = 2 * np.pi * 0.6180339887 * np.arange(200)  # an irrational rotation: a closed curve
    torus = np.stack((0.1 * np.cos(angle), 0.1 * np.sin(angle), np.cos(angle), np.sin(angle)), axis=1)
    assert classify(torus, 0.001, 2.0, 2)["regime"] == "quasi-periodic"
    creeping = np.vstack([two[k % 2] + (0.01 * 0.98**k) * np.ones(4) for k in range(200)])  # a flip's slow approach
    found = classify(creeping, 0.001, 2.0, 2)
    assert (found["regime"], found["approaching"]) == ("unsettled", 2), found
    clusters = np.vstack([two[k % 2] + 1e-4 * rng.standard_normal(4) for k in range(200)])  # 2 clusters, not a curve
    assert classify(clusters, 0.001, 2.0, 2)["regime"] == "unsettled"
    assert classify(rng.uniform(-3, 3, (200, 4)), 0.5, 2.0, 2)["regime"] == "chaotic"
