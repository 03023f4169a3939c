"""Report of recorded runs: per-agent metrics, ratios between runs, JSON, and PNG plots.

    python -m sync_tools.report BAG [BAG ...] [--json] [--band B | --band-percent P]
                                [--no-plots] [--measured] [--animate]

Per agent i: peak and RMS of the tracking error e_i and of the synchronization error
eps_i = w_i - w_{i+1} (2.9), and the settling times of both (`settling_time`). eps_i is recomputed
from the recorded w of both neighbours, as an observer would; the agents' own `SyncError.eps` lags
one step. A row `all` sums up the ring as the README's tables do: peak = max over agents, RMS = mean
of the agents' RMS, settling = the last agent's. With several bags, each bag's metrics are also
shown as ratios to the first bag's, the reference; a ratio of values at round-off is undefined
(`ratios`). Plots go to <bag>/plots/ (`sync_tools.plots`).

The errors are those of the plants' true state, recomputed from the recorded true state for an
agent that measured through a sensor (`runs.score_true_state`); `--measured` scores the e and w the
controllers published instead. Tables show errors in mrad for rad and mm for m, other units as they
are; JSON has them in state units. Bad input: one error line naming the bag, exit 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sync_control.core.fields import Field

from .options import add_option
from .runs import BagRun, Run, display_unit, load_bag

BAND_PERCENT = Field("settling band, of each agent's peak", "number", "%", 0.01, 50.0, default=2.0)
BAND = Field("absolute settling band, instead of --band-percent", "number", "state units", 1e-12, 1e6)
DEFAULT_BAND_PERCENT = BAND_PERCENT.default
# A signal that still leaves its band in this last share of the run is not called settled.
SETTLE_HOLD_FRACTION = 0.05
# Metric name -> (table heading, kind): "error" in state units, "time" in s.
COLUMNS = {
    "peak_e": ("peak|e|", "error"),
    "rms_e": ("rms e", "error"),
    "final_e": ("|e(T)|", "error"),
    "peak_eps": ("peak|ε|", "error"),
    "rms_eps": ("rms ε", "error"),
    "final_eps": ("|ε(T)|", "error"),
    "settle_e": ("t_s(e) s", "time"),
    "settle_eps": ("t_s(ε) s", "time"),
}
# An error metric below this share of its signal's largest peak, over both runs and every agent,
# is round-off: far below any error a run resolves, far above the 1e-16 rounding of doubles.
ROUNDOFF_REL = 1e-9
# Each error metric and the peak whose scale decides whether it is round-off.
SCALE_OF = {
    "peak_e": "peak_e",
    "rms_e": "peak_e",
    "final_e": "peak_e",
    "peak_eps": "peak_eps",
    "rms_eps": "peak_eps",
    "final_eps": "peak_eps",
}


@dataclass
class Metrics:
    """Per-agent arrays, length n, of one run: errors in state units, settling times in s.

    A settling time is NaN if the agent did not settle within the run.
    """

    peak_e: np.ndarray
    rms_e: np.ndarray
    peak_eps: np.ndarray
    rms_eps: np.ndarray
    final_e: np.ndarray
    final_eps: np.ndarray
    settle_e: np.ndarray
    settle_eps: np.ndarray

    def summary(self) -> dict[str, float]:
        """The ring as one row: peak and final = max over agents, RMS = mean, settling = max.

        Settling is NaN if any agent's is; the final e of an abandoned agent, NaN, is left out.
        """
        return {
            "peak_e": float(np.max(self.peak_e)),
            "rms_e": float(np.mean(self.rms_e)),
            "final_e": float(np.nanmax(self.final_e)),
            "peak_eps": float(np.max(self.peak_eps)),
            "rms_eps": float(np.mean(self.rms_eps)),
            "final_eps": float(np.max(self.final_eps)),
            "settle_e": float(np.max(self.settle_e)),
            "settle_eps": float(np.max(self.settle_eps)),
        }

    def agent(self, i: int) -> dict[str, float]:
        """The COLUMNS metrics of agent i (0-based)."""
        return {name: float(getattr(self, name)[i]) for name in COLUMNS}


def magnitude(x: np.ndarray) -> np.ndarray:
    """|x_i(t)| per step and agent, shape (steps, n); the largest |component| for m-DOF agents."""
    return np.abs(x) if x.ndim == 2 else np.max(np.abs(x), axis=2)


def rms(x: np.ndarray) -> np.ndarray:
    """sqrt(mean x^2) over the steps and DOF of each agent, skipping unrecorded steps."""
    return np.sqrt(np.nanmean((x**2).reshape(x.shape[0], x.shape[1], -1), axis=(0, 2)))


def settling_time(t: np.ndarray, x: np.ndarray, band: np.ndarray) -> np.ndarray:
    """Settling time of each agent: from when on x_i stays within band_i of its final value.

    t_s,i = t[k_i + 1], k_i = max{k : |x_i(t_k) - x_i(T)| > band_i}: the classic definition, about
    the final value, so a friction-held steady-state error |x_i(T)| is reported on its own. t[0] if
    x_i never leaves the band; NaN, not settled, if it leaves it within the last
    SETTLE_HOLD_FRACTION of the run, too late to tell a settled signal from a passing one.
    """
    outside = magnitude(x - x[-1]) > band
    last = x.shape[0] - 1 - np.argmax(outside[::-1], axis=0)
    settle = t[np.minimum(last + 1, x.shape[0] - 1)]
    settle = np.where(settle > t[-1] - SETTLE_HOLD_FRACTION * (t[-1] - t[0]), np.nan, settle)
    return np.where(outside.any(axis=0), settle, t[0])


TOPOLOGY_NAMES = {
    "ring": "closed ring",
    "chain": "open chain",
    "leader_follower": "leader-follower (agent 1 the master)",
}


def metrics(
    run: Run,
    topology: bool | str = True,
    band_percent: float = DEFAULT_BAND_PERCENT,
    band: float | None = None,
    dof: int | None = None,
    measured: bool = False,
) -> Metrics:
    """The metrics of a run, of the plants' true state or of the state the controllers saw.

    Settling bands lie around the final value. An abandoned agent's e counts until its abandonment.

    Parameters
    ----------
    run : Run
        The run: `runs.load_bag(bag).run` or `reference.run_reference(spec)`.
    topology : bool or str
        As `Run.eps` takes it: a `Topology` kind, or True for a closed ring and False for an open chain.
    band_percent : float
        The settling band in % of each agent's own peak: peak |e_i| for t_s(e), peak |eps_i| for t_s(eps).
    band : float, optional
        An absolute settling band in state units, instead of `band_percent`.
    dof : int, optional
        Score the first `dof` DOF only, the coupled ones (`BagRun.coupled_dof`); None for all.
    measured : bool
        Score the state the controllers saw instead of the true one; they differ only with sensors.

    Returns
    -------
    Metrics
        Per agent: peak, RMS and final |e_i| and |eps_i| in state units, settling times in s.
    """
    e, eps = run.e_on_ring(true_state=not measured), run.eps(topology, true_state=not measured)
    if dof is not None:
        e, eps = e[:, :, :dof], eps[:, :, :dof]
    e_mag, eps_mag = magnitude(e), magnitude(eps)
    peak_e, peak_eps = np.nanmax(e_mag, axis=0), np.nanmax(eps_mag, axis=0)
    band_e = peak_e * band_percent / 100.0 if band is None else np.full(run.n, band)
    band_eps = peak_eps * band_percent / 100.0 if band is None else np.full(run.n, band)
    return Metrics(
        peak_e=peak_e,
        rms_e=rms(e),
        peak_eps=peak_eps,
        rms_eps=rms(eps),
        final_e=e_mag[-1],
        final_eps=eps_mag[-1],
        settle_e=settling_time(run.t, e, band_e),
        settle_eps=settling_time(run.t, eps, band_eps),
    )


def ratio(value: float, reference: float, floor: float = 0.0) -> float:
    """value / reference; NaN where it has no meaning.

    That is a zero or unsettled reference, or either value below `floor`: round-off, whose ratio is
    noise, as 1e-12 over 1e-21 is not 1e9 times worse.
    """
    if not (math.isfinite(value) and math.isfinite(reference)) or reference == 0.0:
        return math.nan
    if abs(value) < floor or abs(reference) < floor:
        return math.nan
    return value / reference


def roundoff_floors(m: Metrics, reference: Metrics) -> dict[str, float]:
    """Per error metric, the floor below which its values are round-off.

    The floor is ROUNDOFF_REL times the largest peak of its signal, e or eps, over every agent of both
    runs: the table's scale. Time metrics have no floor.
    """

    def largest(name: str) -> float:
        peaks = np.concatenate([getattr(m, name), getattr(reference, name)])
        return float(np.max(peaks[np.isfinite(peaks)], initial=0.0))

    return {metric: ROUNDOFF_REL * largest(peak) for metric, peak in SCALE_OF.items()}


def ratios(m: Metrics, reference: Metrics) -> dict:
    """Every metric of `m` over the reference's, per agent and for the ring.

    Agents beyond the reference's get NaN. A ratio is NaN, shown "—" and null in JSON, where either
    value of an error metric is below its floor (`roundoff_floors`): ROUNDOFF_REL times the largest
    peak of its signal over every agent of both runs, e for the e columns and eps for the eps ones.
    """
    floors = roundoff_floors(m, reference)
    n_ref = reference.peak_e.size

    def over(values: dict, ref: dict) -> dict:
        return {name: ratio(v, ref[name], floors.get(name, 0.0)) for name, v in values.items()}

    agents = [
        over(m.agent(i), reference.agent(i)) if i < n_ref else dict.fromkeys(COLUMNS, math.nan)
        for i in range(m.peak_e.size)
    ]
    return {"agents": agents, "all": over(m.summary(), reference.summary())}


@dataclass
class Report:
    """One bag's report: its run and context, metrics, and the label that names it in tables."""

    label: str
    bag: BagRun
    metrics: Metrics
    plots: dict[str, Path]
    measured: bool = False  # the metrics score the measured state, not the true one


def scored_text(report: Report) -> str:
    """Which state the errors are of, for a bag with sensors ("" without)."""
    sensed = report.bag.sensed
    if not sensed:
        return ""
    agents = ", ".join(map(str, sensed))
    if report.measured:
        return f"errors as measured (--measured): what the controllers saw through the sensors of agents {agents}"
    return f"errors of the true state; agents {agents} measured through sensors (--measured: the errors they saw)"


def band_text(band_percent: float, band: float | None, unit: str) -> str:
    """The line that defines a table's settling times."""
    if band is not None:
        return f"t_s: last exit from ±{band:g} {unit} around the final value"
    return f"t_s: last exit from ±{band_percent:g} % of the agent's peak around the final value"


def _fmt(value: float, kind: str, factor: float) -> str:
    if not math.isfinite(value):
        return "—" if kind == "time" else "nan"
    return f"{value:.4g}" if kind == "time" else f"{value * factor:.4g}"


def table(report: Report, band_percent: float = DEFAULT_BAND_PERCENT, band: float | None = None) -> str:
    """The per-agent table of one bag, errors in display units (mrad for rad)."""
    b, m = report.bag, report.metrics
    factor, shown = display_unit(b.unit)
    steps = b.run.t.size
    dt = b.run.t[1] - b.run.t[0]
    lines = [
        f"{report.label}  [{b.name}: {b.path}]",
        f"  {b.run.n} agents, {steps} steps over {steps * dt:.4g} s, "
        f"{TOPOLOGY_NAMES.get(b.topology, b.topology)}; errors in {shown}; " + band_text(band_percent, band, b.unit),
    ]
    if scored_text(report):
        lines.append(f"  {scored_text(report)}")
    if b.failure:
        lines.append(f"  RUN FAILED: {b.failure}")
    elif b.outcome == "degraded":
        lines.append(f"  RUN DEGRADED: {b.outcome_reason}")
    if b.unproven:
        lines.append(f"  unproven (started outside its guarantees): {b.unproven}")
    for a, k, back, why in b.readmitted:
        lines.append(f"  agent {a} abandoned from step {k} ({why}), readmitted from step {back}")
    head = f"  {'agent':>5s}" + "".join(f" {h:>10s}" for h, _ in COLUMNS.values())
    lines += [head, "  " + "-" * (len(head) - 2)]
    rows = [(str(i + 1), m.agent(i)) for i in range(b.run.n)] + [("all", m.summary())]
    for name, values in rows:
        lines.append(
            f"  {name:>5s}" + "".join(f" {_fmt(values[k], kind, factor):>10s}" for k, (_, kind) in COLUMNS.items())
        )
    return "\n".join(lines)


def _fmt_ratio(value: float) -> str:
    if not math.isfinite(value):
        return "—"
    return f"{value:.2f}×" if 0.01 <= value < 1000 else f"{value:.3g}×"


def ratio_table(reports: list[Report]) -> str:
    """Each later bag's metrics over the first bag's, per agent and for the ring."""
    reference = reports[0]
    width = max(len(r.label) for r in reports)
    lines = [
        f"Ratios to the reference (the first bag) {reference.label}: each bag's metric / the reference's",
        f"(—: undefined: a zero or unsettled reference, or an error below {ROUNDOFF_REL:g} of the largest peak "
        "of its signal, round-off)",
        f"{'bag':{width}s} {'agent':>5s}" + "".join(f" {h:>10s}" for h, _ in COLUMNS.values()),
    ]
    lines.append("-" * len(lines[-1]))
    for r in reports[1:]:
        rs = ratios(r.metrics, reference.metrics)
        rows = [(str(i + 1), v) for i, v in enumerate(rs["agents"])] + [("all", rs["all"])]
        for name, values in rows:
            cells = "".join(f" {_fmt_ratio(values[k]):>10s}" for k in COLUMNS)
            lines.append(f"{r.label:{width}s} {name:>5s}" + cells)
    return "\n".join(lines)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def document(reports: list[Report], band_percent: float = DEFAULT_BAND_PERCENT, band: float | None = None) -> dict:
    """The JSON report: metrics per bag and agent in state units and s, ratios to the first bag."""

    def clean(values: dict) -> dict:
        return {k: _finite(v) for k, v in values.items()}

    bags = []
    for r in reports:
        b = r.bag
        guard = b.guard_activity()
        bags.append(
            {
                "label": r.label,
                "path": str(b.path),
                "scenario": b.name,
                "unit": b.unit,
                "n": b.run.n,
                "steps": int(b.run.t.size),
                "dt_s": float(b.run.t[1] - b.run.t[0]),
                "closed": b.closed,
                "topology": b.topology,
                "complete": b.complete,
                "agent_messages": b.messages,
                "warnings": b.warnings,
                "failure": b.failure,
                "unproven": b.unproven,
                "sensed": b.sensed,
                "scored": "measured" if r.measured else "true",
                "agents": [{"agent": i + 1, **clean(r.metrics.agent(i))} for i in range(b.run.n)],
                "all": clean(r.metrics.summary()),
                "abandoned": [
                    {"agent": a, "from_step": k, "reason": b.abandon_reasons.get(a, "")}
                    for a, k in sorted(b.run.abandoned.items())
                ],
                "readmitted": [
                    {"agent": a, "from_step": k, "readmitted_at": back, "reason": why}
                    for a, k, back, why in b.readmitted
                ],
                "guard_activity": None
                if guard is None
                else [{"agent": i + 1, "x": float(x), "y": float(y)} for i, (x, y) in enumerate(guard)],
                "contour": contour_peaks(b),
                "platform": platform_peaks(b),
                "plots": {kind: str(path) for kind, path in r.plots.items()},
            }
        )
    out = {
        "reference": reports[0].label,
        "settling": {
            "band_percent": None if band is not None else band_percent,
            "band": band,
            "definition": "first sample time after |x_i - x_i(T)| last exceeds the band "
            "(x_i(T): final value); null if that is within the last "
            f"{SETTLE_HOLD_FRACTION:.0%} of the run",
        },
        "bags": bags,
        "ratios": [],
    }
    for r in reports[1:]:
        rs = ratios(r.metrics, reports[0].metrics)
        out["ratios"].append(
            {
                "bag": r.label,
                "reference": reports[0].label,
                "agents": [{"agent": i + 1, **clean(v)} for i, v in enumerate(rs["agents"])],
                "all": clean(rs["all"]),
            }
        )
    return out


def guard_text(bag) -> str:
    """A Ch.8 formation's c_i guard: on what share of the steps it clamped which robot's c."""
    activity = bag.guard_activity()
    if activity is None:
        return ""
    used = [f"robot {i}: x {100 * x:.1f} %, y {100 * y:.1f} %" for i, (x, y) in enumerate(activity, start=1) if x or y]
    return f"\n  c_i guard (p_min {bag.plan.p_min:g}) clamped c on this share of the steps: " + (
        "; ".join(used) if used else "never"
    )


def contour_peaks(bag) -> dict | None:
    """The exact contour error of a Ch.6 contour run's true state; None for other plans.

    The peak |delta_i| per axis and of |delta|, and how far the book's estimate T e (6.4) came from it.
    """
    errors = bag.contour_errors
    if errors is None:
        return None
    return {
        "peak_delta": np.max(np.abs(errors.exact), axis=0).tolist(),
        "peak_delta_norm": float(np.max(np.linalg.norm(errors.exact, axis=1))),
        "estimate_gap": float(np.max(np.abs(errors.exact - errors.estimate))),
    }


def contour_text(bag) -> str:
    """The contour error's line of a table, empty for other plans."""
    peaks = contour_peaks(bag)
    if peaks is None:
        return ""
    factor, shown = display_unit(bag.unit)
    per_axis = " / ".join(f"{v * factor:.4g}" for v in peaks["peak_delta"])
    return (
        f"\n  contour error δ = c - x (c the nearest contour point; true state), {shown}: peak |δ| "
        f"X / Y / Z {per_axis}, peak ‖δ‖ {peaks['peak_delta_norm'] * factor:.4g}; the book's T e (6.4) "
        f"within {peaks['estimate_gap'] * factor:.3g} of it"
    )


def platform_peaks(bag) -> dict | None:
    """A Ch.7 platform run's Table 7.2 platform rows, from the true state; None for other plans.

    The peak |x_p^d - x_p| and |y_p^d - y_p| in m and |phi^d - phi| in deg, and the smallest serial
    and parallel singularity distances passed.
    """
    errors = bag.platform_errors
    if errors is None:
        return None
    peak = np.max(np.abs(errors.error), axis=0)
    return {
        "peak_x": float(peak[0]),
        "peak_y": float(peak[1]),
        "peak_phi_deg": float(np.degrees(peak[2])),
        "min_singularity": np.min(errors.singularity, axis=0).tolist(),
    }


def platform_text(bag) -> str:
    """The platform pose error's line of a table, empty for other plans."""
    peaks = platform_peaks(bag)
    if peaks is None:
        return ""
    serial, parallel = peaks["min_singularity"]
    return (
        f"\n  platform pose error X_p^d - X_p (forward kinematics of the true sliders): peak |x| "
        f"{peaks['peak_x'] * 1e3:.4g} mm, |y| {peaks['peak_y'] * 1e3:.4g} mm, |phi| {peaks['peak_phi_deg']:.4g} deg; "
        f"singularity distance at least {serial:.3f} (serial), {parallel:.3f} (parallel)"
    )


def labels(paths: list[Path]) -> list[str]:
    """Bag directory names, or the paths as given where two names collide."""
    names = [p.name for p in paths]
    return [p.name if names.count(p.name) == 1 else str(p) for p in paths]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="report.sh", description="Metrics table and plots of recorded graph runs.")
    parser.add_argument(
        "bags",
        nargs="+",
        type=Path,
        help="rosbag2 MCAP directories recorded with launch.sh --record; the first is the reference of the ratios",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document instead of the tables")
    bands = parser.add_mutually_exclusive_group()
    add_option(bands, BAND_PERCENT, "--band-percent", metavar="P")
    add_option(bands, BAND, "--band", metavar="B")
    parser.add_argument("--no-plots", action="store_true", help="do not write <bag>/plots/*.png")
    parser.add_argument(
        "--measured",
        action="store_true",
        help="score the errors the controllers saw through their sensors (default: of the true state)",
    )
    parser.add_argument(
        "--animate",
        action="store_true",
        help="also write <bag>/plots/formation.gif, an animation of a formation run (Ch.8)",
    )
    args = parser.parse_args(argv)
    reports = []
    for label, path in zip(labels(args.bags), args.bags):
        try:
            bag = load_bag(path)
            m = metrics(bag.run, bag.topology, args.band_percent, args.band, bag.coupled_dof, args.measured)
        except (OSError, ValueError, RuntimeError) as err:
            print(f"report: error: {path}: {err}", file=sys.stderr)
            return 1
        for warning in bag.warnings:
            print(f"report: warning: {path}: {warning}", file=sys.stderr)
        reports.append(Report(label, bag, m, {}, args.measured))
    if not args.no_plots:
        from .plots import write_plots  # matplotlib is imported only when plots are wanted

        for r in reports:
            r.plots = write_plots(r.bag, r.bag.path / "plots")
    if args.animate:
        from .plots import animate_formation

        for r in reports:
            try:
                r.plots["animation"] = animate_formation(r.bag, r.bag.path / "plots" / "formation.gif")
            except ValueError as err:
                print(f"report: error: --animate: {r.bag.path}: {err}", file=sys.stderr)
                return 1
    if args.json:
        json.dump(document(reports, args.band_percent, args.band), sys.stdout, indent=2, ensure_ascii=False)
        print()
        return 0
    print(
        "\n\n".join(
            table(r, args.band_percent, args.band) + guard_text(r.bag) + contour_text(r.bag) + platform_text(r.bag)
            for r in reports
        )
    )
    if len(reports) > 1:
        print("\n" + ratio_table(reports))
    for r in reports:
        if r.plots:
            print(f"plots: {', '.join(str(p) for p in r.plots.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
