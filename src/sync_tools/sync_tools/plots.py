"""PNG figures of a recorded run, one file per figure kind, for `report`.

`FIGURES` maps a kind to a function `(BagRun) -> Figure | None` (None: the kind does not apply to
this run, e.g. a contour plot of a one-DOF ring). Later systems add kinds with `@figure("contour")`
without touching the table code. Time is in s; errors in the scenario's state unit, or in its
thousandths when they stay below one (`runs.display_unit`); every figure names the scenario and law and has a legend per agent.
Figures are built on matplotlib's object API with the Agg canvas: no pyplot state, no display.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .runs import BagRun, display_unit

FigureFunction = Callable[[BagRun], "Figure | None"]
FIGURES: dict[str, FigureFunction] = {}
WIDTH_IN, HEIGHT_IN, DPI = 7.0, 4.0, 150


def figure(kind: str) -> Callable[[FigureFunction], FigureFunction]:
    """Register a figure function under `kind` (its file is <plots dir>/<kind>.png)."""
    def register(function: FigureFunction) -> FigureFunction:
        FIGURES[kind] = function
        return function
    return register


def _title(bag: BagRun, what: str) -> str:
    """'<scenario>: <what>' over a line naming the law (with α if it has one) and the bag."""
    law = (bag.scenario or {}).get("law") or {}
    alpha = (law.get("gains") or {}).get("alpha")
    law_text = f"law {law.get('name', 'unknown')}"
    if isinstance(alpha, (int, float)):
        law_text += f", α = {alpha:g}"
    return f"{bag.name}: {what}\n{law_text}; bag {bag.path.name}"


def _new(bag: BagRun, what: str, rows: int = 1) -> tuple[Figure, list]:
    fig = Figure(figsize=(WIDTH_IN, HEIGHT_IN if rows == 1 else 1.2 + 1.6 * rows), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0].tolist()
    fig.suptitle(_title(bag, what), fontsize=10)
    axes[-1].set_xlabel("time t (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, axes


def _shade_disturbances(bag: BagRun, ax) -> None:
    """Grey spans over the scenario's disturbance windows, labelled with the agent they act on."""
    for d in (bag.scenario or {}).get("disturbances") or []:
        if isinstance(d, dict) and isinstance(d.get("start"), (int, float)) and isinstance(d.get("end"), (int, float)):
            ax.axvspan(d["start"], d["end"], color="0.85", zorder=0, label=f"disturbance on agent {d.get('agent', '?')}")


def _components(x: np.ndarray) -> np.ndarray:
    """(steps, n, m) whatever the DOF count, so one loop draws one- and many-DOF agents."""
    return x[:, :, None] if x.ndim == 2 else x


def _per_agent_lines(bag: BagRun, ax, x: np.ndarray, factor: float) -> None:
    xs = _components(x)
    m = xs.shape[2]
    for i in range(xs.shape[1]):
        for j in range(m):
            ax.plot(bag.run.t, xs[:, i, j] * factor, color=f"C{i}", lw=1.0,
                    ls=("-", "--", ":", "-.")[j % 4], label=f"agent {i + 1}" + (f", DOF {j + 1}" if m > 1 else ""))


def _actual_label(i: int, measured: bool) -> str:
    return f"agent {i}: actual $x_{{{i}}}$" + ("" if measured else f" $= x_{{d,{i}}} - e_{{{i}}}$")


@figure("tracking")
def tracking(bag: BagRun) -> Figure | None:
    """Desired x_d and actual position per agent, one panel each (actual = x_d - e if no state)."""
    run = bag.run
    if np.isnan(run.x_d).all():
        return None
    measured = not np.isnan(run.q).all() and run.q.shape == run.x_d.shape
    actual = run.q if measured else run.x_d - run.e
    fig, axes = _new(bag, "desired vs actual position", rows=run.n)
    xd, xa = _components(run.x_d), _components(actual)
    for i, ax in enumerate(axes):
        for j in range(xd.shape[2]):
            # The actual line is wide and under the dashed desired one, so both stay visible
            # where they coincide to within a line width (they do, at mrad errors).
            ax.plot(run.t, xa[:, i, j], color=f"C{i}", lw=2.4,
                    label=_actual_label(i + 1, measured) if j == 0 else None)
            ax.plot(run.t, xd[:, i, j], color="k", lw=1.0, ls="--",
                    label=f"agent {i + 1}: desired $x_{{d,{i + 1}}}$" if j == 0 else None)
        ax.set_ylabel(f"$x_{{{i + 1}}}$ ({bag.unit})")
        ax.legend(loc="lower right", fontsize=8)
    return fig


@figure("errors")
def errors(bag: BagRun) -> Figure:
    """Tracking errors e_i of every agent."""
    factor, shown = display_unit(bag.unit, np.nanmax(np.abs(bag.run.e)))
    fig, (ax,) = _new(bag, "tracking errors $e_i = x_{d,i} - x_i$")
    _shade_disturbances(bag, ax)
    _per_agent_lines(bag, ax, bag.run.e, factor)
    ax.set_ylabel(f"$e_i$ ({shown})")
    ax.legend(fontsize=8)
    return fig


@figure("sync_errors")
def sync_errors(bag: BagRun) -> Figure:
    """Synchronization errors eps_i = w_i - w_{i+1} (2.9) from the recorded w of both neighbours."""
    eps = bag.run.eps(bag.closed)
    factor, shown = display_unit(bag.unit, np.nanmax(np.abs(eps)))
    ring = "closed ring" if bag.closed else "open chain, $\\varepsilon_n := 0$"
    fig, (ax,) = _new(bag, f"synchronization errors $\\varepsilon_i = w_i - w_{{i+1}}$ ({ring})")
    _shade_disturbances(bag, ax)
    _per_agent_lines(bag, ax, eps, factor)
    ax.set_ylabel(f"$\\varepsilon_i$ ({shown})")
    ax.legend(fontsize=8)
    return fig


def write_plots(bag: BagRun, directory: Path, kinds: list[str] | None = None) -> dict[str, Path]:
    """Write <directory>/<kind>.png for each registered kind (or `kinds`) that applies; their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    written = {}
    for kind in kinds or list(FIGURES):
        fig = FIGURES[kind](bag)
        if fig is not None:
            path = directory / f"{kind}.png"
            fig.savefig(path)
            written[kind] = path
    return written
