"""Benchmark: microseconds of `PlantSet.step` per control period, four 2-link arms vs three axes.

    python -m sync_sim.bench_plants [--steps N]

One run on one machine; compare the rows with each other (absolute numbers depend on load). The
arms are the book's Ch.5 simulation arms (planar_2link, 1 ms period); the axes the Ch.3 test bed
(0.25 ms period).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from .plants import PlantSet, resolve_plant

ARM = {"kind": "arm", "plant": {"urdf": "planar_2link"}, "initial": {"q": [2.0944, -0.5236], "v": [0.5, -0.3]}}
SETTINGS = (("rk4", 1), ("rk4", 2), ("rk4", 4), ("semi_implicit_euler", 4))


def us_per_step(entries: list[dict], integrator: str, substeps: int, dt: float, steps: int) -> float:
    plants = PlantSet([resolve_plant(e) for e in entries], [], integrator, substeps)
    efforts = [np.full(p.n_dof, 0.01) for p in plants.plants]
    t0 = time.perf_counter()
    for k in range(steps):
        plants.step(k * dt, dt, efforts)
    return (time.perf_counter() - t0) / steps * 1e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="control periods per row (>= 1)")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: need an integer >= 1, got {args.steps}")
    axes = [{"kind": "axis", "plant": f"pcb_drill_{a}"} for a in "xyz"]
    print(f"{'plants':<16s} {'integrator':<20s} {'substeps':>8s} {'us/step':>9s}")
    for integrator, substeps in SETTINGS:
        us = us_per_step([ARM] * 4, integrator, substeps, 1e-3, args.steps)
        print(f"{'4 x planar_2link':<16s} {integrator:<20s} {substeps:8d} {us:9.1f}")
    us = us_per_step(axes, "rk4", 4, 2.5e-4, args.steps)
    print(f"{'3 x pcb_drill':<16s} {'rk4':<20s} {4:8d} {us:9.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
