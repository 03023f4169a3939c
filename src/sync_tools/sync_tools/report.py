"""Metrics of a run (peak and RMS tracking and synchronization errors per agent) and tables.

    python -m sync_tools.report BAG [BAG ...]

prints one table row per bag and agent. Errors are in the agents' state units (rad for the Ch.3
axes); eps_i is recomputed from the recorded w_i of the neighbours, as an observer would.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .runs import Run, run_from_bag


@dataclass
class Metrics:
    """Per-agent arrays (length n) of one run."""

    peak_e: np.ndarray
    rms_e: np.ndarray
    peak_eps: np.ndarray
    rms_eps: np.ndarray
    final_e: np.ndarray
    final_eps: np.ndarray


def metrics(run: Run, closed: bool = True) -> Metrics:
    eps = run.eps(closed)
    return Metrics(peak_e=np.abs(run.e).max(axis=0), rms_e=np.sqrt(np.mean(run.e ** 2, axis=0)),
                   peak_eps=np.abs(eps).max(axis=0), rms_eps=np.sqrt(np.mean(eps ** 2, axis=0)),
                   final_e=np.abs(run.e[-1]), final_eps=np.abs(eps[-1]))


def table(named: dict[str, Metrics], unit: str = "rad") -> str:
    """A plain-text table: one row per run and agent, errors in `unit`."""
    head = f"{'run':28s} {'agent':>5s} {'peak|e|':>10s} {'rms e':>10s} {'peak|eps|':>10s} {'rms eps':>10s}"
    lines = [head + f"   ({unit})", "-" * len(head)]
    for name, m in named.items():
        for i in range(m.peak_e.size):
            lines.append(f"{name:28s} {i + 1:5d} {m.peak_e[i]:10.3e} {m.rms_e[i]:10.3e} "
                         f"{m.peak_eps[i]:10.3e} {m.rms_eps[i]:10.3e}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="report", description="Metrics table of recorded graph runs.")
    parser.add_argument("bags", nargs="+", help="rosbag2 MCAP directories recorded with launch.sh --record")
    args = parser.parse_args(argv)
    named = {}
    for bag in args.bags:
        try:
            named[Path(bag).name] = metrics(run_from_bag(bag))
        except (OSError, ValueError) as err:
            print(f"report: error: {bag}: {err}", file=sys.stderr)
            return 2
    print(table(named))
    return 0


if __name__ == "__main__":
    sys.exit(main())
