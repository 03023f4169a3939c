"""`analyze.sh bench`, python -m sync_bench.analysis: a sweep's speed, batched against the plain loop.

In one run, on the same case and the same RK4 steps:

- batched: all `points` values of the sweep parameter as one batch of `core.planar` dynamics, once
  without and once with the complex-step exponent;
- plain: `plain_points` of them one after another, each a system of one point on Pinocchio
  (`systems.*.rhs_point`), without the exponent, as Pinocchio's ABA takes no complex numbers:
  what a sweep costs written the obvious way;
- the sweep engine end to end (`sweep.run_sweep`), chunks on the local pool, and with
  `--scheduler` on a Dask cluster too.

Each figure is point-periods per second, a point integrated over one goal period. The ratio is
batched over plain, and the projections say what the 416-point, 400-period sweep would take.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sync_control.core.fields import Field
from sync_tools.analysis.cli import add_case_arguments, case_of
from sync_tools.analysis.config import as_plain, check_case, with_value
from sync_tools.analysis.integrate import strobe
from sync_tools.analysis.sweep import WORKERS, SweepPlan, run_sweep
from sync_tools.analysis.systems import build_system
from sync_tools.options import add_option

FULL_POINTS, FULL_PERIODS = 416, 400
# The options that take a number.
POINTS = Field("batched points", "integer", "", 2, 100000, default=FULL_POINTS)
PLAIN_POINTS = Field("points of the plain loop", "integer", "", 1, 1000, default=4)
PERIODS = Field("periods per point", "integer", "", 1, 1000, default=4)


def _timed(function) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def bench(
    case: dict,
    points: int = 416,
    plain_points: int = 4,
    periods: int = 4,
    workers: int = 2,
    scheduler: str | None = None,
) -> dict:
    """The figures above as a mapping, for F_v over the paper's [0, 4.15].

    Parameters
    ----------
    case : dict
        The case, as read from YAML or as `config.as_plain` gives it.
    points : int
        Points of the batched runs and of the engine's sweep.
    plain_points : int
        Points of the plain per-point loop.
    periods : int
        Goal periods integrated per point.
    workers : int
        Local processes of the engine run.
    scheduler : str, optional
        A Dask scheduler's address, to time the engine on its cluster too.

    Returns
    -------
    dict
        Point-periods per second of every run, the ratio batched over plain, and the projected
        seconds of the full sweep on one core.
    """
    case = check_case(case)
    parameter = "friction.viscous"
    steps = case["integration"]["steps_per_period"]
    values = np.linspace(0.0, 4.15, points)
    cases = [with_value(case, parameter, float(v)) for v in values]
    batch = build_system(cases)
    out = {"case_steps_per_period": steps, "periods": periods, "points": points, "plain_points": plain_points}
    seconds = _timed(lambda: strobe(batch, batch.initial_state(), steps, 0, periods))
    out["batched_point_periods_per_s"] = points * periods / seconds
    seconds = _timed(lambda: strobe(batch, batch.initial_state(), steps, 0, periods, tangent=True))
    out["batched_with_exponent_point_periods_per_s"] = points * periods / seconds
    plain = [build_system([c], dynamics="pinocchio") for c in cases[:plain_points]]
    seconds = _timed(lambda: [strobe(s, s.initial_state(), steps, 0, periods) for s in plain])
    out["plain_point_periods_per_s"] = plain_points * periods / seconds
    out["ratio_batched_over_plain"] = out["batched_point_periods_per_s"] / out["plain_point_periods_per_s"]
    work = FULL_POINTS * FULL_PERIODS
    out["projected_full_sweep_s"] = {
        "plain_one_core": work / out["plain_point_periods_per_s"],
        "batched_one_core": work / out["batched_point_periods_per_s"],
        "batched_with_exponent_one_core": work / out["batched_with_exponent_point_periods_per_s"],
    }
    raw = as_plain(case)
    raw["integration"] = dict(raw["integration"], transient_periods=0, sampled_periods=periods)
    plan = SweepPlan(
        case=raw, parameter=parameter, values=tuple(float(v) for v in values), chunk_size=-(-points // workers)
    )
    with tempfile.TemporaryDirectory() as tmp:
        seconds = _timed(lambda: run_sweep(plan, Path(tmp) / "local", workers=workers, progress=False))
        out["engine_local_point_periods_per_s"] = points * periods / seconds
        out["engine_local_workers"] = workers
        if scheduler:
            seconds = _timed(lambda: run_sweep(plan, Path(tmp) / "cluster", scheduler=scheduler, progress=False))
            out["engine_cluster_point_periods_per_s"] = points * periods / seconds
    return out


def report(figures: dict) -> str:
    """The figures as the lines `analyze.sh bench` prints."""
    lines = [
        f"{figures['points']} points (batched) and {figures['plain_points']} (plain), {figures['periods']} periods "
        f"of {figures['case_steps_per_period']} RK4 steps each; point-periods per second:",
        f"  plain per-point loop on Pinocchio      {figures['plain_point_periods_per_s']:10.1f}",
        f"  batched (core.planar)                  {figures['batched_point_periods_per_s']:10.1f}"
        f"   {figures['ratio_batched_over_plain']:.0f}x the plain loop",
        f"  batched, with the exponent             {figures['batched_with_exponent_point_periods_per_s']:10.1f}",
        f"  sweep engine, local pool of {figures['engine_local_workers']}          "
        f"{figures['engine_local_point_periods_per_s']:10.1f}   (with the exponent)",
    ]
    if "engine_cluster_point_periods_per_s" in figures:
        lines.append(f"  sweep engine, Dask cluster             {figures['engine_cluster_point_periods_per_s']:10.1f}")
    p = figures["projected_full_sweep_s"]
    lines.append(
        f"the {FULL_POINTS}-point, {FULL_PERIODS}-period sweep on one core: plain {p['plain_one_core'] / 3600:.1f} h, "
        f"batched {p['batched_one_core'] / 60:.1f} min, "
        f"with the exponent {p['batched_with_exponent_one_core'] / 60:.1f} min"
    )
    return "\n".join(lines)


def parser() -> argparse.ArgumentParser:
    """The options of `analyze.sh bench`."""
    p = argparse.ArgumentParser(
        prog="analyze.sh bench",
        description="The F_v sweep's speed: batched against the plain per-point Pinocchio loop.",
    )
    add_case_arguments(p, plots=False)
    add_option(p, POINTS, "--points", metavar="N")
    add_option(p, PLAIN_POINTS, "--plain-points", metavar="N")
    add_option(p, PERIODS, "--periods", metavar="N")
    add_option(p, replace(WORKERS, meaning="local processes of the engine run"), "--workers", metavar="N")
    p.add_argument("--scheduler", metavar="ADDRESS", help="also time the engine on this Dask scheduler")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        figures = bench(
            as_plain(case_of(args)),
            points=args.points,
            plain_points=args.plain_points,
            periods=args.periods,
            workers=args.workers,
            scheduler=args.scheduler,
        )
    except (ValueError, ConnectionError) as err:
        print(f"analyze: error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(figures, indent=1) if args.json else report(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
