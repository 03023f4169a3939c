"""Benchmark, one run: lockstep steps/s of the graph and of the in-process reference for rings of
n = 3 and 6 Ch.3 axes and for the four Ch.5 arms, the sim's plant cost per step, one agent's law
step (signal, effort, update) and the guarantees' start check and live check.

Ratios measured in one run on one machine are what to compare; absolute numbers depend on load.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from sync_sim.bench_plants import ARM, us_per_step

from sync_control.core.guarantees import RingCheck
from sync_control.core.laws import LAWS
from sync_control.core.plan import build_plan
from sync_control.core.signals import AgentState
from sync_control.core.specs import thaw

from . import check
from .reference import run_reference
from .scenario import load, validate

ROOT = Path(__file__).resolve().parents[3]


def ring_scenario(n: int, steps: int) -> dict:
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_tracking_sync.yaml").read_text())
    raw["agents"] = [{"kind": "axis", "plant": f"pcb_drill_{'xyz'[i % 3]}"} for i in range(n)]
    raw["plan"]["displacement"] = [6.28] * n
    raw["duration"] = steps * raw["dt"]
    return raw


def four_arms_scenario(steps: int) -> dict:
    raw = yaml.safe_load((ROOT / "scenarios" / "ch5_four_arms_sync.yaml").read_text())
    raw["duration"] = steps * raw["dt"]
    return raw


def graph_rate(raw: dict) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(raw))
        done = subprocess.run([sys.executable, "-m", "sync_tools.launch", str(path)], capture_output=True, text=True)
    found = re.search(r"\((\d+) steps/s\)", done.stderr + done.stdout)
    if done.returncode != 0 or not found:
        raise SystemExit(f"bench: graph run failed:\n{done.stderr[-2000:]}")
    return float(found.group(1))


def reference_rate(raw: dict) -> float:
    scenario = validate(raw)
    t0 = time.perf_counter()
    run_reference(scenario)
    return scenario.steps / (time.perf_counter() - t0)


def law_step_us(raw: dict, repeats: int = 2000) -> float:
    """Microseconds of agent 1's signal + effort + update at its start (best of 5)."""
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
    """(start check: prepare + evaluate, s; live check of one gain change, s) of a shipped scenario."""
    spec = load(ROOT / "scenarios" / name)
    t0 = time.perf_counter()
    prepared = check.prepare(spec)
    check.evaluate(spec, prepared.check)
    start = time.perf_counter() - t0
    ring = RingCheck(spec.agents, prepared.check, spec.topology)
    ring.report()
    gain = LAWS[spec.agents[0].law].parameters[0].name
    t0 = time.perf_counter()
    ring.refusal(1, {gain: float(np.max(spec.agents[0].gains[gain])) * 1.01})
    return start, time.perf_counter() - t0


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """No options: the parser gives --help and refuses anything else before any run starts."""
    parser = argparse.ArgumentParser(prog="bench.sh", description=__doc__.split("\n\n")[0],
                                     epilog="Uses ROS_DOMAIN_ID (bench.sh: 77 unless set); about a minute and a half.")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    parse_args(argv)
    steps = 3000
    rows = []
    for n in (3, 6):
        raw = ring_scenario(n, steps)
        rows.append((f"{n} axes", graph_rate(raw), reference_rate(raw)))
    arms = four_arms_scenario(2000)
    rows.append(("4 arms", graph_rate(arms), reference_rate(arms)))
    print(f"{'agents':>8s} {'graph steps/s':>14s} {'reference steps/s':>18s} {'graph/reference':>16s}")
    for name, graph, ref in rows:
        print(f"{name:>8s} {graph:14.0f} {ref:18.0f} {graph / ref:16.3f}")
    print(f"graph n=6 / n=3: {rows[1][1] / rows[0][1]:.2f}   (yardstick, minimal ring, EventsExecutor: 450/890 = 0.51)")
    sim = arms.get("sim") or {}
    cost = us_per_step([ARM] * 4, sim.get("integrator", "rk4"), sim.get("substeps", 4), arms["dt"], 2000)
    print(f"sim plant cost, four arms ({sim.get('integrator', 'rk4')} x {sim.get('substeps', 4)}): {cost:.0f} us/step")
    print(f"one agent's law step (signal + effort + update): (3.26) {law_step_us(ring_scenario(3, 10)):.0f} us, "
          f"adaptive Cartesian 2-link {law_step_us(four_arms_scenario(10)):.0f} us")
    for name in ("ch3_tracking_sync.yaml", "ch4_cnc_sync.yaml", "ch5_four_arms_sync.yaml"):
        start, live = check_seconds(name)
        print(f"guarantees, {name}: start check {start:.2f} s, live check of one gain change {live:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
