"""`scripts/analyze.sh`: the nonlinear-dynamics toolkit from the command line.

    analyze.sh cases                       the cases of the assumed configuration
    analyze.sh run CASE --out DIR          one case in full: regime, exponents, spectrum, figures
    analyze.sh sweep CASE --param P --start A --stop B --step S --out DIR
                                           a bifurcation sweep (local pool, or --scheduler ADDRESS)
    analyze.sh plot DIR                    redraw a finished sweep's figures
    analyze.sh bench CASE                  the sweep's speed (the benchmark, `sync_bench.analysis`)

`--config FILE` reads another configuration than scenarios/analysis/paper_assumed.yaml. `--set P=V`
changes one number of the case first: P is a sweepable parameter, V checked against its range.
Errors name the offending option or field and exit 2. Ctrl-C stops a sweep, keeps its finished
chunks, so a rerun of the same command resumes, and exits 130.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

import numpy as np
import yaml

from sync_control.core.fields import Field

from ..options import add_option
from .config import as_plain, check_case, with_value
from .lyapunov import Embedding
from .point import analyze_point
from .sweep import CHUNK, RANGE_FIELDS, WORKERS, SweepPlan, merge, plan_for, run_sweep, versions

DEFAULT_CONFIG = Path(__file__).resolve().parents[4] / "scenarios" / "analysis" / "paper_assumed.yaml"
# The options that take a number (the sweep's range, chunking and workers are the sweep's own fields).
SPECTRUM_PERIODS = Field("periods of the Benettin/QR spectrum, 0 for none", "integer", "", 0, 100000, default=100)
CHECK_TOLERANCE = Field("also integrate by DOP853 at this rtol = atol", "number", "", 0, 1e-3, open_low=True)
EMBEDDING_DIMENSION = Field(
    "Rosenstein's embedding dimension for the per-joint exponents", "integer", "", 2, 50, default=Embedding.dimension
)
EMBEDDING_LAG = Field(
    "Rosenstein's embedding lag for the per-joint exponents", "integer", "samples", 1, 1000, default=Embedding.lag
)
CONNECT_TIMEOUT = Field("how long to try to reach the scheduler", "number", "s", 0, 3600, open_low=True, default=10.0)


def load_cases(path: Path) -> dict:
    """The `cases` mapping of a configuration file."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f"--config: cannot read {path}: {err}") from None
    if not isinstance(data, dict) or not isinstance(data.get("cases"), dict) or not data["cases"]:
        raise ValueError(f"--config: {path} has no `cases` mapping")
    return data["cases"]


def case_of(args) -> dict:
    """The case named by the parsed arguments, with their --set applied."""
    cases = load_cases(args.config)
    if args.case not in cases:
        raise ValueError(f"CASE: {args.case!r} is not a case of {args.config}; one of {', '.join(cases)}")
    case = check_case(cases[args.case], f"cases.{args.case}")
    for item in args.set or []:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or number is None:
            raise ValueError(f"--set: {item!r} is not PARAMETER=NUMBER")
        case = with_value(case, name, number, option="--set")
    return case


def _title(args) -> str:
    """The figures' title: the case and its --set items."""
    return args.case + "".join(f" {s}" for s in args.set or [])


def cmd_cases(args) -> int:
    for name, case in load_cases(args.config).items():
        print(f"{name:16s} {case.get('system', '?'):8s} {case.get('description', '')}")
    return 0


def cmd_run(args) -> int:
    case = case_of(args)
    result = analyze_point(
        as_plain(case),
        spectrum_periods=args.spectrum_periods,
        check_tolerance=args.check_tolerance,
        embedding=Embedding(args.embedding_dimension, args.embedding_lag),
    )
    summary = {
        "case": args.case,
        "set": args.set or [],
        "config": as_plain(case),
        "versions": versions(),
        **result.summary(),
    }
    text = json.dumps(summary, indent=1, default=_finite)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "result.json").write_text(text)
        arrays = {"section": result.section, "series": result.series, "lyapunov_trace": result.lyapunov_trace}
        if result.spectrum_trace is not None:
            arrays["spectrum_trace"] = result.spectrum_trace
        np.savez(args.out / "result.npz", **arrays)
        if not args.no_plots:
            from .plots import point_figures

            point_figures(result, args.out / "plots", _title(args))
    _print_point(result)
    return 0


def _finite(value):
    return None if isinstance(value, float) and not np.isfinite(value) else str(value)


def _print_point(result) -> None:
    r = result.regime
    print(f"regime: {r['regime']}" + (f" (period {r['period']})" if r["period"] else ""))
    if "multipliers" in r:
        print(
            "Floquet multipliers |mu| (of the period-n orbit, largest first): "
            + ", ".join(f"{abs(complex(*m)):.4f}" for m in r["multipliers"])
            + f"; the largest {r['leading_type']}"
        )
    print(f"lambda_1 (complex-step tangent): {result.lyapunov_complex_step:+.4f} 1/s")
    if result.spectrum is not None:
        print(
            "spectrum (Benettin/QR, Pinocchio derivatives): " + ", ".join(f"{x:+.4f}" for x in result.spectrum) + " 1/s"
        )
    if result.per_joint is not None:
        print(
            "per-joint largest (Rosenstein, nolds): "
            + ", ".join(f"q_{j + 1} {x:+.4f}" for j, x in enumerate(result.per_joint))
            + " 1/s"
        )
    if result.check:
        print(
            f"DOP853 check (rtol = atol = {result.check['rtol']:g}): section points differ from RK4 by "
            f"{result.check['max_section_difference']:.3g} over {result.check['periods_compared']} periods"
        )


def cmd_sweep(args) -> int:
    case = case_of(args)
    options = {"policy": args.policy, "tangent": not args.no_exponent}
    if args.chunk:
        options["chunk_size"] = args.chunk
    plan = plan_for(as_plain(case), args.param, args.start, args.stop, args.step, **options)
    if not args.chunk:
        # One chunk per worker: a batch's cost grows slower than its size (numpy's per-call overhead).
        plan = SweepPlan(**{**plan.__dict__, "chunk_size": max(1, -(-len(plan.values) // args.workers))})
    merged = run_sweep(
        plan, args.out, workers=args.workers, scheduler=args.scheduler, connect_timeout_s=args.connect_timeout
    )
    for run in merged["intervals"]:
        ends = ""
        if "leading_modulus" in run:
            ends = "; leading multiplier " + ", ".join(
                f"|mu| {m:.2f} {kind} at {v:.4g}"
                for m, kind, v in zip(run["leading_modulus"], run["leading_type"], (run["from"], run["to"]))
            )
        print(f"{args.param} {run['from']:.4g}..{run['to']:.4g}: {run['regime']} ({run['points']} points{ends})")
    if not args.no_plots:
        _sweep_plots(args.out, plan, merged)
    return 0


def _sweep_plots(out: Path, plan: SweepPlan, merged: dict) -> None:
    from .plots import sweep_figures

    n = len(check_case(plan.case)["initial"]["q"])
    sweep_figures(merged, plan.parameter, n, out / "plots", f"sweep of {plan.parameter}")


def cmd_plot(args) -> int:
    manifest = args.dir / "manifest.json"
    if not manifest.exists():
        raise ValueError(f"DIR: {args.dir} holds no sweep (no manifest.json)")
    plan = SweepPlan.from_json(json.dumps(json.loads(manifest.read_text())["plan"]))
    from .sweep import _load_chunk

    chunks = [_load_chunk(args.dir / "chunks", i) for i in range(len(plan.chunks))]
    missing = [i for i, c in enumerate(chunks) if c is None]
    if missing:
        raise ValueError(f"DIR: chunks {missing} are not finished; rerun the sweep to resume it")
    _sweep_plots(args.dir, plan, merge(plan, chunks))
    return 0


def add_case_arguments(s: argparse.ArgumentParser, plots: bool = True) -> None:
    """The options that name a case: CASE, --config, --set, and --no-plots where figures are drawn."""
    s.add_argument("case", metavar="CASE", help="a case of the configuration (analyze.sh cases)")
    s.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="configuration file (default: %(default)s)")
    s.add_argument("--set", action="append", metavar="P=V", help="set one parameter of the case first")
    if plots:
        s.add_argument("--no-plots", action="store_true", help="write no PNG figures")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="analyze.sh",
        description="Nonlinear dynamics of synchronized manipulators: "
        "Poincare sections, bifurcation sweeps, Lyapunov exponents.",
    )
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("cases", help="list the cases")
    s.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="configuration file (default: %(default)s)")
    s.set_defaults(run=cmd_cases)
    s = sub.add_parser("run", help="one case in full")
    add_case_arguments(s)
    s.add_argument("--out", type=Path, help="write result.json, result.npz and plots/ here")
    add_option(s, SPECTRUM_PERIODS, "--spectrum-periods", metavar="N")
    add_option(s, CHECK_TOLERANCE, "--check-tolerance", metavar="TOL")
    add_option(s, EMBEDDING_DIMENSION, "--embedding-dimension", metavar="M")
    add_option(s, EMBEDDING_LAG, "--embedding-lag", metavar="L")
    s.set_defaults(run=cmd_run)
    s = sub.add_parser("sweep", help="a bifurcation sweep of one parameter")
    add_case_arguments(s)
    s.add_argument("--param", required=True, help="the parameter (e.g. friction.viscous, controller.A.1)")
    for (name, field), metavar in zip(RANGE_FIELDS.items(), "ABS"):
        add_option(s, field, f"--{name}", metavar=metavar)
    s.add_argument("--policy", default="fresh", help="initial conditions: fresh (default) or continuation")
    add_option(s, CHUNK, "--chunk", metavar="N")
    add_option(s, WORKERS, "--workers", metavar="N")
    s.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS (tcp://host:port)")
    add_option(s, CONNECT_TIMEOUT, "--connect-timeout", metavar="S")
    s.add_argument("--no-exponent", action="store_true", help="no tangent (no lambda_1; about 1.4x faster)")
    s.add_argument("--out", type=Path, required=True, help="result directory (a rerun resumes it)")
    s.set_defaults(run=cmd_sweep)
    s = sub.add_parser("plot", help="redraw a finished sweep's figures")
    s.add_argument("dir", type=Path, metavar="DIR", help="the sweep's result directory (its --out)")
    s.set_defaults(run=cmd_plot)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    # A shell without job control starts background commands with SIGINT ignored, and Python then
    # keeps it ignored; Ctrl-C stops a sweep and keeps its chunks however it was started, as launch.sh.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return args.run(args)
    except (ValueError, ConnectionError) as err:
        print(f"analyze: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\nanalyze: stopped; the finished chunks are kept, rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
