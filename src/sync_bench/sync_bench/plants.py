"""Benchmark: microseconds of `PlantSet.step` per control period, for arms, axes and mobile robots.

    python -m sync_bench.plants [--steps K]

One run on one machine: compare the rows with each other, as absolute numbers depend on load. The
arms are the book's Ch.5 simulation arms, planar_2link at a 1 ms period. The axes are the Ch.3
test bed, pcb_drill x, y, z repeated at a 0.25 ms period, RK4 with the scenarios' default 4
substeps. The mobile robots are the Ch.8 ones, pioneer_p3dx and pioneer_point_mass at 50 ms.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from sync_control.core.fields import Field
from sync_sim.plants import PlantSet, resolve_plant
from sync_tools.options import add_option

ARM = {"kind": "arm", "plant": {"urdf": "planar_2link"}, "initial": {"q": [2.0944, -0.5236], "v": [0.5, -0.3]}}
ARM_SETTINGS = (("rk4", 1), ("rk4", 2), ("rk4", 4), ("semi_implicit_euler", 4))
AXIS_COUNTS = (3, 6, 20, 50, 100)
MOBILE_COUNTS = (3, 20)
STEPS = Field("control periods per row", "integer", "", 1, default=2000)


def us_per_step(entries: list[dict], integrator: str, substeps: int, dt: float, steps: int) -> float:
    """Microseconds of one `PlantSet.step` of the plants `entries`, averaged over `steps` periods of dt."""
    plants = PlantSet([resolve_plant(e) for e in entries], [], integrator, substeps)
    efforts = [np.full(p.n_effort, 0.01) for p in plants.plants]
    t0 = time.perf_counter()
    for k in range(steps):
        plants.step(k * dt, dt, efforts)
    return (time.perf_counter() - t0) / steps * 1e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_option(parser, STEPS, "--steps", metavar="K")
    args = parser.parse_args(argv)

    def row(name: str, entries: list[dict], integrator: str, substeps: int, dt: float) -> None:
        us = us_per_step(entries, integrator, substeps, dt, args.steps)
        print(f"{name:<24s} {integrator:<20s} {substeps:8d} {us:9.1f}")

    print(f"{'plants':<24s} {'integrator':<20s} {'substeps':>8s} {'us/step':>9s}")
    for integrator, substeps in ARM_SETTINGS:
        row("4 x planar_2link", [ARM] * 4, integrator, substeps, 1e-3)
    for n in AXIS_COUNTS:
        row(
            f"{n} x pcb_drill",
            [{"kind": "axis", "plant": f"pcb_drill_{'xyz'[i % 3]}"} for i in range(n)],
            "rk4",
            4,
            2.5e-4,
        )
    for preset in ("pioneer_p3dx", "pioneer_point_mass"):
        for n in MOBILE_COUNTS:
            row(f"{n} x {preset}", [{"kind": "mobile", "plant": preset}] * n, "rk4", 4, 0.05)
    return 0


if __name__ == "__main__":
    sys.exit(main())
