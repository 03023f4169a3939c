"""Benchmark, one run: lockstep steps/s of the floor, the graph in each layout and the in-process reference.

Lockstep rings of n Ch.3 axes run on the floor (`sync_bench.floor`, a minimal rclpy ring of the
graph's shape), as the graph in each layout, and in-process. Then come the deadlines of a realtime
ring at 200 Hz, and micro numbers: the sim's plant cost, one agent's law step, and the guarantees'
start and live checks.

Ratios measured in one run on one machine are what to compare; absolute numbers depend on load.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from sync_control.core.fields import Field
from sync_control.core.guarantees import LiveCheck
from sync_control.core.laws import LAWS
from sync_control.core.plans import build_plan
from sync_control.core.signals import AgentState
from sync_control.core.specs import thaw
from sync_tools import check
from sync_tools.domain import DomainError, claim
from sync_tools.options import add_option
from sync_tools.reference import run_reference
from sync_tools.rundir import read_outcome
from sync_tools.scenario import load, validate

from .floor import RING_SIZE
from .plants import ARM, us_per_step

ROOT = Path(__file__).resolve().parents[3]
DEFAULT_NS = (3, 6, 20, 50)
LAYOUTS = ("process", "grouped", "composed")
AGENT_STEPS = 8000  # agent-steps per run (n x steps): 5-15 s a run on 2 cores, from 3 to 50 agents
# The options that take a number (a ring size as the floor's).
RING_SIZES = replace(RING_SIZE, meaning="ring sizes, agents", default=DEFAULT_NS)
STEPS_SCALE = Field(
    f"the factor on every run's step count; 1 gives {AGENT_STEPS} / n steps, a run of 5-15 s here",
    "number",
    "",
    0,
    open_low=True,
    default=1.0,
)
REPEAT = Field(
    "run every lockstep row R times and show the run of median steps/s with the range", "integer", "", 1, default=1
)
# One process per node: the launcher's measured limit is 12 agents' processes per core (24 agents
# on 2 cores ran at 23 steps/s; 100 never reached their first step). --big-process goes up to 50.
PROCESSES_PER_CORE = 12
BIG_PROCESS_MAX = 50
REALTIME_DT = 0.005
REALTIME_STEPS = 2000  # 10 s at 200 Hz
REALTIME_RUNS = ((6, "process"), (20, "composed"), (20, "grouped:10"))
RUN_TIMEOUT_S = 900.0
CHECKED = ("ch3_tracking_sync.yaml", "ch4_cnc_sync.yaml", "ch5_four_arms_sync.yaml")
MISSING = "–"
# (column title, row key, format); CPU and ratio are derived (`derived`).
COLUMNS = (
    ("n", "n", "d"),
    ("what", "what", ""),
    ("steps", "steps", "d"),
    ("steps/s", "steps_per_s", ".0f"),
    ("range", "range", ""),
    ("ratio", "ratio", ".2f"),
    ("CPU us/agent-step", "cpu_us", ".1f"),
    ("step p50 ms", "step_ms_p50", ".3f"),
    ("step p99 ms", "step_ms_p99", ".3f"),
    ("plants %", "plants_pct", ".1f"),
    ("start-up s", "startup_s", ".2f"),
    ("check s", "check_s", ".2f"),
)
REALTIME_COLUMNS = (
    ("n", "n", "d"),
    ("layout", "layout", ""),
    ("steps", "steps", "d"),
    ("missed %", "missed_pct", ".2f"),
    ("late %", "late_pct", ".2f"),
    ("age p50 steps", "age_p50_steps", ".1f"),
    ("age p99 steps", "age_p99_steps", ".1f"),
    ("jitter p50 ms", "jitter_p50_ms", ".3f"),
    ("jitter p99 ms", "jitter_p99_ms", ".3f"),
    ("overruns", "overruns", "d"),
)
FLOOR_FIGURES = ("steps", "steps_per_s", "cpu_s", "step_ms_p50", "step_ms_p99", "startup_s", "run_s")
# Each graph row is compared with the floor of the same hosting: one process per node, or one process.
RATIO_BASE = {"graph process": "floor process", "graph grouped": "floor process", "graph composed": "floor composed"}


class RunFailed(RuntimeError):
    """A run of the bench that gave no figures; the message goes into the row's note."""


def ring_scenario(n: int, steps: int) -> dict:
    """The Ch.3 tracking experiment on a ring of n axes, x, y, z repeated, `steps` steps long."""
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_tracking_sync.yaml").read_text())
    raw["agents"] = [{"kind": "axis", "plant": f"pcb_drill_{'xyz'[i % 3]}"} for i in range(n)]
    raw["plan"]["displacement"] = [6.28] * n
    raw["duration"] = steps * raw["dt"]
    return raw


def realtime_scenario(n: int, steps: int) -> dict:
    """The ring at 200 Hz in realtime, with ch3_live_tuning's law, profile and sim sub-steps.

    The Ch.3 experiment's 4 kHz gains are unstable sampled at 200 Hz, and the start check refuses
    them; ch3_live_tuning's are chosen for a realtime loop with a period of command delay.
    """
    live = yaml.safe_load((ROOT / "scenarios" / "ch3_live_tuning.yaml").read_text())
    raw = ring_scenario(n, steps)
    raw.update(mode="realtime", dt=REALTIME_DT, duration=steps * REALTIME_DT, law=live["law"], sim=live["sim"])
    raw["plan"]["profile"] = live["plan"]["profile"]
    return raw


def four_arms_scenario(steps: int) -> dict:
    """The Ch.5 four arms, `steps` steps long: the micro numbers' arm case."""
    raw = yaml.safe_load((ROOT / "scenarios" / "ch5_four_arms_sync.yaml").read_text())
    raw["duration"] = steps * raw["dt"]
    return raw


def steps_for(n: int, scale: float) -> int:
    """Lockstep steps of every run at n agents: AGENT_STEPS / n in fifties, times --steps-scale."""
    return max(10, round(max(50, round(AGENT_STEPS / n / 50) * 50) * scale))


def process_skip(n: int, big: bool) -> str:
    """Why a one-process-per-node run of n agents is not run here; "" when it is."""
    limit = BIG_PROCESS_MAX if big else PROCESSES_PER_CORE * (os.cpu_count() or 1)
    if n <= limit:
        return ""
    return f"skipped: n > {limit} processes on this machine" + ("" if big else " (--big-process: up to 50)")


def grouped_layout(n: int) -> str:
    """The grouped layout with one group of agents per core."""
    return f"grouped:{math.ceil(n / (os.cpu_count() or 1))}"


def last_error(done: subprocess.CompletedProcess) -> str:
    """The line that says why a child failed: its last line naming an error, else its last line."""
    lines = [line.strip() for line in (done.stderr + done.stdout).splitlines() if line.strip()]
    named = [line for line in lines if "error" in line.lower() or "failed" in line.lower()]
    text = (named or lines or [f"exit {done.returncode}"])[-1]
    return f"failed: {text[:160]}"


def run_child(command: list[str], env: dict | None = None) -> subprocess.CompletedProcess:
    """Run a floor or a launcher to its end; RunFailed past RUN_TIMEOUT_S.

    A child past the timeout is killed, and its own children go with it, as they are started to do.
    """
    try:
        return subprocess.run(command, env=env, capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise RunFailed(f"failed: no end after {RUN_TIMEOUT_S:.0f} s") from None


def run_floor(n: int, layout: str, steps: int) -> dict:
    """The floor's figures, its --json, on a free domain held for the run."""
    try:
        lock = claim("auto", "bench floor")
    except DomainError as err:
        raise RunFailed(f"failed: {err}") from None
    try:
        done = run_child(
            [
                sys.executable,
                "-m",
                "sync_bench.floor",
                "--n",
                str(n),
                "--steps",
                str(steps),
                "--layout",
                layout,
                "--json",
            ],
            env={**os.environ, "ROS_DOMAIN_ID": str(lock.domain)},
        )
    finally:
        lock.release()
    if done.returncode != 0:
        raise RunFailed(last_error(done))
    found = json.loads(done.stdout.splitlines()[-1])
    return {k: found[k] for k in FLOOR_FIGURES}


def run_graph(raw: dict, layout: str, overrides: tuple[str, ...] = ()) -> dict:
    """The launcher's outcome.yaml of one run of `raw` in `layout`; RunFailed if the run failed."""
    with tempfile.TemporaryDirectory(prefix="bench-") as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(raw))
        run_dir = Path(tmp) / "run"
        sets = [word for override in overrides for word in ("--set", override)]
        done = run_child(
            [
                sys.executable,
                "-m",
                "sync_tools.launch",
                str(path),
                "--layout",
                layout,
                "--run-dir",
                str(run_dir),
                "--domain",
                "auto",
                *sets,
            ]
        )
        if done.returncode != 0:
            raise RunFailed(last_error(done))
        return read_outcome(run_dir) or {}


def graph_figures(outcome: dict) -> dict:
    """A graph row's figures from the launcher's `timing`; absent keys stay absent, shown as –."""
    timing = outcome.get("timing") or {}
    figures = {
        k: timing[k]
        for k in ("steps", "steps_per_s", "cpu_s", "step_ms_p50", "step_ms_p99", "check_s", "run_s", "sim_share")
        if k in timing
    }
    if "first_step_s" in timing:
        figures["startup_s"] = timing["first_step_s"]
    return figures


def reference_figures(raw: dict) -> dict:
    """Steps/s and CPU seconds of the in-process reference run of `raw`."""
    spec = validate(raw)
    t0, c0 = time.perf_counter(), time.process_time()
    run_reference(spec)
    return {
        "steps": spec.steps,
        "steps_per_s": spec.steps / (time.perf_counter() - t0),
        "cpu_s": time.process_time() - c0,
    }


def make_row(n: int, what: str, steps: int, figures: dict | None = None, note: str = "") -> dict:
    """One table row: the figures the run gave, and a note."""
    return {"n": n, "what": what, "steps": steps, **(figures or {}), "note": note}


def derived(row: dict, rows: list[dict]) -> dict:
    """The row with its CPU per agent-step (us) and its ratio to the floor of the same n and hosting.

    The floor is among the rows measured before it; a figure that is missing leaves its derived one
    out.
    """
    out = dict(row)
    if row.get("cpu_s") is not None and row.get("steps"):
        out["cpu_us"] = row["cpu_s"] * 1e6 / (row["n"] * row["steps"])
    if row.get("sim_share") is not None:
        out["plants_pct"] = 100.0 * row["sim_share"]  # the sim's integration, of the run's wall time
    base_what = RATIO_BASE.get(row["what"].split(":")[0])
    base = next((r for r in rows if r["n"] == row["n"] and r["what"] == base_what), None)
    if base and base.get("steps_per_s") and row.get("steps_per_s") is not None:
        out["ratio"] = row["steps_per_s"] / base["steps_per_s"]
    return out


def cell(value, spec: str) -> str:
    """A value formatted, or – when the run did not give it."""
    if value is None:
        return MISSING
    if spec == "d":
        return str(int(value))
    return format(value, spec)


def format_line(values: list[str], columns) -> str:
    """Cells in columns: text left-aligned, numbers right-aligned under their titles."""
    return "  ".join(
        value.ljust(18) if spec == "" else value.rjust(max(len(title), 6))
        for value, (title, _key, spec) in zip(values, columns)
    )


def header(columns) -> str:
    """The title line of a table."""
    return format_line([title for title, _key, _spec in columns], columns)


def format_row(row: dict, columns=COLUMNS) -> str:
    """One line of a table: its cells, then its note, why a run was skipped or failed."""
    line = format_line([cell(row.get(key), spec) for _title, key, spec in columns], columns)
    return line + (f"  {row['note']}" if row.get("note") else "")


def machine() -> dict:
    """What the numbers were measured on: cores, CPU model, Python, the date and the load."""
    try:
        model = next(
            (
                line.split(":", 1)[1].strip()
                for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")
            ),
            platform.processor(),
        )
    except OSError:
        model = platform.processor()
    return {
        "cores": os.cpu_count(),
        "cpu": model or "unknown CPU",
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "load_1min": os.getloadavg()[0],
    }


def machine_line(m: dict) -> str:
    """The line naming the machine (`machine`)."""
    return (
        f"bench: {m['date']}, {m['cores']} cores ({m['cpu']}), Python {m['python']}, "
        f"load {m['load_1min']:.2f} at the start"
    )


def lockstep_rows(n: int, args: argparse.Namespace):
    """Run and yield the rows of n agents: the floors, the graph in each layout, the reference."""
    steps = steps_for(n, args.steps_scale)
    skip = process_skip(n, args.big_process)
    for layout in ("process", "composed"):
        yield measured(
            n,
            f"floor {layout}",
            steps,
            lambda layout=layout: run_floor(n, layout, steps),
            skip if layout == "process" else "",
            args.repeat,
        )
    raw = ring_scenario(n, steps)
    for layout in args.layouts:
        launched = grouped_layout(n) if layout == "grouped" else layout
        yield measured(
            n,
            f"graph {launched}",
            steps,
            lambda launched=launched: graph_figures(run_graph(raw, launched)),
            skip if layout == "process" else "",
            args.repeat,
        )
    yield measured(n, "reference", steps, lambda: reference_figures(raw), repeat=args.repeat)


def measured(n: int, what: str, steps: int, run, skip: str = "", repeat: int = 1) -> dict:
    """A row from `run()`'s figures, run `repeat` times: the run of median steps/s, with the range.

    A skipped or failed run is a row with its note.
    """
    if skip:
        return make_row(n, what, steps, note=skip)
    try:
        runs = sorted((run() for _ in range(repeat)), key=lambda f: f.get("steps_per_s", 0.0))
    except RunFailed as err:
        return make_row(n, what, steps, note=str(err))
    figures = dict(runs[len(runs) // 2])
    if repeat > 1 and all("steps_per_s" in f for f in runs):
        figures["range"] = f"{runs[0]['steps_per_s']:.0f}-{runs[-1]['steps_per_s']:.0f}"
    return make_row(n, what, steps, figures)


def realtime_row(n: int, layout: str, steps: int) -> dict:
    """The deadline figures of the 200 Hz ring, the sim's hold set out of reach."""
    row = {"n": n, "layout": layout, "steps": steps, "note": ""}
    try:
        outcome = run_graph(realtime_scenario(n, steps), layout, ("faults.hold_after_s=600",))
    except RunFailed as err:
        return {**row, "note": str(err)}
    deadlines = (outcome.get("timing") or {}).get("deadlines") or outcome.get("deadlines") or {}
    row.update(
        {
            k: deadlines[k]
            for k in ("age_p50_steps", "age_p99_steps", "jitter_p50_ms", "jitter_p99_ms", "overruns")
            if k in deadlines
        }
    )
    for key in ("missed", "late"):
        if f"{key}_fraction" in deadlines:
            row[f"{key}_pct"] = deadlines[f"{key}_fraction"] * 100
    return row


def law_step_us(raw: dict, repeats: int = 2000) -> float:
    """Microseconds of agent 1's signal + effort + update at its start, best of 5."""
    spec = validate(raw)
    law = check.laws_of(spec)[0]
    d = spec.agents[0]
    desired = build_plan(thaw(spec.planner.plan), list(spec.planner.start)).desired(1, 0.1)
    own = AgentState(q=np.array(spec.sim.plants[0].q0) + 1e-3, v=np.full(d.n_dof, 0.01))
    state = law.initial_state()
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats):
            x = AgentState(q=own.q, v=own.v)  # a new state object each step, as in a run
            sig = law.signal(state, x, desired)
            law.update(state, law.effort(state, x, desired, sig, sig, sig))
        best = min(best, (time.perf_counter() - t0) / repeats)
    return best * 1e6


def check_seconds(name: str) -> tuple[float, float]:
    """Seconds of a shipped scenario's start check, prepare + evaluate, and of a live check of one gain change."""
    spec = load(ROOT / "scenarios" / name)
    t0 = time.perf_counter()
    prepared = check.prepare(spec)
    check.evaluate(spec, prepared.check)
    start = time.perf_counter() - t0
    ring = LiveCheck(spec.agents, prepared.check, spec.topology)
    ring.report()
    gain = LAWS[spec.agents[0].law].parameters[0].name
    t0 = time.perf_counter()
    ring.refusal(1, {gain: float(np.max(spec.agents[0].gains[gain])) * 1.01})
    return start, time.perf_counter() - t0


def micro() -> dict:
    """The sim's plant cost for four arms, one law step, and the guarantees' checks."""
    arms = four_arms_scenario(2000)
    sim = arms.get("sim") or {}
    integrator, substeps = sim.get("integrator", "rk4"), sim.get("substeps", 4)
    return {
        "plant_us": us_per_step([ARM] * 4, integrator, substeps, arms["dt"], 2000),
        "integrator": integrator,
        "substeps": substeps,
        "law_step_us": {
            "(3.26)": law_step_us(ring_scenario(3, 10)),
            "adaptive Cartesian 2-link": law_step_us(four_arms_scenario(10)),
        },
        "checks": {name: dict(zip(("start_s", "live_s"), check_seconds(name))) for name in CHECKED},
    }


def micro_lines(m: dict) -> list[str]:
    """The micro numbers (`micro`) as printed lines."""
    laws = m["law_step_us"]
    lines = [
        f"sim plant cost, four arms ({m['integrator']} x {m['substeps']}): {m['plant_us']:.0f} us/step",
        "one agent's law step (signal + effort + update): "
        + ", ".join(f"{name} {us:.0f} us" for name, us in laws.items()),
    ]
    lines += [
        f"guarantees, {name}: start check {c['start_s']:.2f} s, live check of one gain change {c['live_s']:.2f} s"
        for name, c in m["checks"].items()
    ]
    return lines


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The options, checked before any run starts: one error line, exit 2."""
    parser = argparse.ArgumentParser(
        prog="bench.sh",
        description=__doc__.split("\n\n")[0],
        epilog="Each run takes a free ROS domain (the launcher's --domain auto; the floor's the same way). "
        "About 8 minutes with the defaults on 2 cores. Benchmarks are not tests: nothing is asserted.",
    )
    add_option(parser, RING_SIZES, "--n", nargs="+", metavar="N")
    parser.add_argument(
        "--layouts",
        choices=LAYOUTS,
        nargs="+",
        default=list(LAYOUTS),
        metavar="LAYOUT",
        help="the graph's layouts: process (one process per node), grouped (K = ceil(n / cores) "
        "agents per process), composed (one process); default all three",
    )
    add_option(parser, STEPS_SCALE, "--steps-scale", metavar="F")
    add_option(parser, REPEAT, "--repeat", metavar="R")
    parser.add_argument("--json", metavar="PATH", type=Path, help="also write every table as JSON to PATH")
    parser.add_argument(
        "--no-realtime",
        action="store_true",
        help="leave out the realtime rows (the ring at 200 Hz: 6 agents in process, 20 composed)",
    )
    parser.add_argument(
        "--no-micro", action="store_true", help="leave out the micro numbers (plant cost, law step, guarantee checks)"
    )
    parser.add_argument(
        "--big-process",
        action="store_true",
        help=f"run the one-process-per-node rows up to n = {BIG_PROCESS_MAX} (default: up to "
        f"{PROCESSES_PER_CORE} per core, the launcher's limit)",
    )
    args = parser.parse_args(argv)
    if args.json is not None and not args.json.parent.is_dir():
        parser.error(f"--json {args.json}: no directory {args.json.parent} to write it in")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    report = {"machine": machine(), "rows": [], "realtime": [], "micro": None}
    print(machine_line(report["machine"]))
    print(header(COLUMNS), flush=True)
    for n in args.n:
        for row in lockstep_rows(n, args):
            row = derived(row, report["rows"])
            report["rows"].append(row)
            print(format_row(row), flush=True)
    if not args.no_realtime:
        print(f"\nrealtime, the ring at {1 / REALTIME_DT:.0f} Hz:")
        print(header(REALTIME_COLUMNS), flush=True)
        for n, layout in REALTIME_RUNS:
            row = realtime_row(n, layout, max(10, round(REALTIME_STEPS * args.steps_scale)))
            report["realtime"].append(row)
            print(format_row(row, REALTIME_COLUMNS), flush=True)
    if not args.no_micro:
        report["micro"] = micro()
        print()
        print("\n".join(micro_lines(report["micro"])))
    if args.json is not None:
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
