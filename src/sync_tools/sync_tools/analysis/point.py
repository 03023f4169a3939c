"""One case analysed in full: orbit, section, regime, both kinds of Lyapunov exponents, spectrum.

`analyze_point(case)` integrates the case by RK4 with the complex-step exponent and a sampled
series, as `integrate.strobe` does for a sweep of one point; then it finds

- the regime (`regimes.classify`) from the section, lambda_1 and the FFT, and a period-n orbit's
  Floquet multipliers (`floquet`) for a stroboscopic section;
- the full spectrum by Benettin/QR on Pinocchio's derivatives (`lyapunov.spectrum`), started from
  the orbit after the transient, over `spectrum_periods` periods, for systems with a Jacobian;
- the per-joint largest exponents of the sampled angles by Rosenstein (`lyapunov.per_joint`);
- optionally the error-controlled check: DOP853 over the transient and the first sampled periods
  at rtol = atol = `check_tolerance`, and the largest difference of its section points from
  RK4's. It is meaningful for a periodic motion; a chaotic one separates by its exponent.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .config import check_case
from .floquet import add_to_evidence
from .integrate import solve_adaptive, strobe
from .lyapunov import Embedding, per_joint, spectrum
from .regimes import classify
from .systems import build_system


@dataclass
class PointResult:
    """One case analysed in full (`analyze_point`).

    case: the checked case. regime: `regimes.classify`'s mapping, with the Floquet evidence.
    section: (P, n_state), stroboscopic or the event points. series: (P * samples, n_state),
    sampled every sample_s seconds. lyapunov_complex_step: lambda_1 (1/s), lyapunov_trace its
    running estimate per period. spectrum: the Benettin/QR exponents (1/s), descending, with
    spectrum_trace. per_joint: the Rosenstein exponents (1/s), with their embedding. check: the
    DOP853 check, if asked for.
    """

    case: dict
    n_joints: int
    regime: dict
    section: np.ndarray
    series: np.ndarray
    sample_s: float
    lyapunov_complex_step: float
    lyapunov_trace: np.ndarray
    spectrum: np.ndarray | None = None
    spectrum_trace: np.ndarray | None = None
    per_joint: np.ndarray | None = None
    embedding: dict = field(default_factory=dict)
    check: dict | None = None

    def summary(self) -> dict:
        """The JSON-ready numbers, arrays as lists."""
        out = {
            "regime": self.regime,
            "lyapunov_complex_step_per_s": self.lyapunov_complex_step,
            "sample_s": self.sample_s,
            "embedding": self.embedding,
            "check": self.check,
        }
        if self.spectrum is not None:
            out["spectrum_per_s"] = self.spectrum.tolist()
        if self.per_joint is not None:
            out["per_joint_rosenstein_per_s"] = self.per_joint.tolist()
        return out


def analyze_point(
    raw_case: dict,
    spectrum_periods: int = 100,
    embedding: Embedding = Embedding(),
    check_tolerance: float | None = None,
    joints_exponents: bool = True,
) -> PointResult:
    """Analyse one case in full (module docstring).

    Parameters
    ----------
    raw_case : dict
        The case as read from YAML, or a checked one as `config.as_plain` gives it; it is checked
        here (`config.check_case`).
    spectrum_periods : int
        Periods of the Benettin/QR spectrum; 0 for none.
    embedding : Embedding
        The delay embedding of the per-joint exponents.
    check_tolerance : float, optional
        rtol = atol of the DOP853 check; None for no check.
    joints_exponents : bool
        Whether to compute the per-joint Rosenstein exponents.

    Returns
    -------
    PointResult
        The orbit, section, regime and exponents.

    Raises
    ------
    ValueError
        A bad field, or an event section crossed fewer than twice.
    """
    case = check_case(raw_case)
    integration, section = case["integration"], case["section"]
    samples = integration["samples_per_period"] or 16
    system = build_system([case])
    n = system.n
    event = None
    if section["kind"] == "event":
        event = (n + section["joint"] - 1, 1 if section["direction"] == "up" else -1)
    run = strobe(
        system,
        system.initial_state(),
        integration["steps_per_period"],
        integration["transient_periods"],
        integration["sampled_periods"],
        tangent=True,
        event=event,
        max_events=8 * integration["sampled_periods"] if event else 0,
        samples=samples,
    )
    period = float(system.period[0])
    points = run.points[0]
    if event:
        count = min(int(run.event_counts[0]), run.events.shape[1])
        if count < 2:
            raise ValueError(
                f"section: joint {section['joint']}'s rate crossed 0 {section['direction']}wards "
                f"{count} time(s) in {integration['sampled_periods']} sampled windows; "
                "no section to read (pick another joint or direction, or a stroboscopic section)"
            )
        points = run.events[0, :count]
    series = run.series[0]
    regime = classify(points[:, : 2 * n], run.lyapunov[0], period, n, series[:, 0], samples)
    if not event:
        end = (integration["transient_periods"] + integration["sampled_periods"]) * period
        add_to_evidence([case], [regime], run.points[:, -1], np.array([end]), integration["steps_per_period"])
    result = PointResult(
        case=case,
        n_joints=n,
        regime=regime,
        section=points,
        series=series,
        sample_s=period / samples,
        lyapunov_complex_step=float(run.lyapunov[0]),
        lyapunov_trace=run.lyapunov_trace[0],
    )
    if hasattr(system, "jacobian") and spectrum_periods:
        sampled = integration["sampled_periods"] > 0
        x_start = run.points[0, 0] if sampled else system.initial_state()[0]
        t_start = (integration["transient_periods"] + 1) * period if sampled else 0.0
        spec = spectrum(system, 0, x_start, integration["steps_per_period"], 0, spectrum_periods, t0=t_start)
        result.spectrum, result.spectrum_trace = spec.exponents, spec.trace
    if joints_exponents:
        result.per_joint = per_joint(series[:, :n], result.sample_s, embedding)
        result.embedding = {**asdict(embedding), "sample_s": result.sample_s, "method": "nolds.lyap_r, fit poly"}
    if check_tolerance:
        result.check = _adaptive_check(system, case, check_tolerance, run.points[0])
    return result


def _adaptive_check(system, case, tolerance: float, rk4_points: np.ndarray) -> dict:
    """DOP853 over the transient and up to 10 sampled periods, and its largest difference from RK4's section."""
    integration = case["integration"]
    period = float(system.period[0])
    transient = integration["transient_periods"]
    compare = min(10, integration["sampled_periods"])
    times = period * np.arange(transient + 1, transient + compare + 1)
    states, evaluations = solve_adaptive(
        lambda t, x: system.rhs_point(0, t, x),
        system.initial_state()[0],
        (0.0, times[-1]),
        times,
        rtol=tolerance,
        atol=tolerance,
    )
    difference = float(np.max(np.abs(states - rk4_points[:compare])))
    return {
        "method": "DOP853",
        "rtol": tolerance,
        "atol": tolerance,
        "evaluations": evaluations,
        "periods_compared": compare,
        "max_section_difference": difference,
    }
