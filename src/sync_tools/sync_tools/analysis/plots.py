"""PNG figures of the analysis: time histories, phase portraits, Poincare maps, bifurcation diagrams.

Also the exponents' convergence. Figures use matplotlib's object API on the Agg canvas, no pyplot state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .regimes import REGIMES, wrapped

COLOURS = {
    "period-1": "tab:blue",
    "period-n": "tab:green",
    "quasi-periodic": "tab:orange",
    "chaotic": "tab:red",
    "unsettled": "tab:gray",
    "no-section": "black",
}


def _save(fig: Figure, path: Path) -> Path:
    """Write `fig` to `path` as PNG; the path."""
    FigureCanvasAgg(fig)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    return path


def point_figures(result, out: Path, title: str) -> list[Path]:
    """Write the figures of one point: time_history, phase, poincare and exponents.

    Parameters
    ----------
    result : point.PointResult
        The analysed point.
    out : Path
        The directory of the PNG files, created if need be.
    title : str
        The figures' title.

    Returns
    -------
    list of Path
        The files written.
    """
    out.mkdir(parents=True, exist_ok=True)
    n = result.n_joints
    t = np.arange(len(result.series)) * result.sample_s
    paths = []
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    for j in range(n):
        ax.plot(t, result.series[:, j], lw=0.8, label=f"q_{j + 1}")
    ax.set(xlabel="time in the sampled window (s)", ylabel="joint angle (rad)", title=f"{title}: time history")
    ax.legend()
    paths.append(_save(fig, out / "time_history.png"))
    fig = Figure(figsize=(4 * n, 4))
    for j in range(n):
        ax = fig.add_subplot(1, n, j + 1)
        q = wrapped(result.series[:, j : j + 1], 1)[:, 0]
        ax.plot(q, result.series[:, n + j], ",", color="tab:blue")
        ax.set(xlabel=f"q_{j + 1} (rad, wrapped)", ylabel=f"q'_{j + 1} (rad/s)", title=f"phase portrait, joint {j + 1}")
    paths.append(_save(fig, out / "phase.png"))
    fig = Figure(figsize=(4 * n, 4))
    section = wrapped(result.section, n)
    for j in range(n):
        ax = fig.add_subplot(1, n, j + 1)
        ax.plot(section[:, j], section[:, n + j], ".", ms=3, color=COLOURS.get(result.regime["regime"], "k"))
        ax.set(
            xlabel=f"q_{j + 1} (rad)",
            ylabel=f"q'_{j + 1} (rad/s)",
            title=f"Poincare map, joint {j + 1}: {result.regime['regime']}",
        )
    paths.append(_save(fig, out / "poincare.png"))
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    periods = np.arange(1, len(result.lyapunov_trace) + 1)
    ax.plot(periods, result.lyapunov_trace, label="lambda_1, complex-step tangent")
    if result.spectrum_trace is not None:
        for i in range(result.spectrum_trace.shape[1]):
            ax.plot(
                np.arange(1, len(result.spectrum_trace) + 1),
                result.spectrum_trace[:, i],
                "--",
                lw=0.8,
                label=f"lambda_{i + 1}, Benettin/QR",
            )
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(xlabel="periods averaged", ylabel="exponent (1/s)", title=f"{title}: exponent convergence")
    ax.legend(fontsize=7)
    paths.append(_save(fig, out / "exponents.png"))
    return paths


def sweep_figures(merged: dict, parameter: str, n_joints: int, out: Path, title: str) -> list[Path]:
    """Write the figures of a sweep: bifurcation and, with exponents, lyapunov.

    bifurcation: each joint's section angle against the parameter, coloured by regime. lyapunov:
    lambda_1 against the parameter.

    Parameters
    ----------
    merged : dict
        The merged sweep (`sweep.merge`).
    parameter : str
        The swept parameter's dotted path, the x axis's label.
    n_joints : int
        The arm's joints.
    out : Path
        The directory of the PNG files, created if need be.
    title : str
        The figures' title.

    Returns
    -------
    list of Path
        The files written.
    """
    out.mkdir(parents=True, exist_ok=True)
    values = merged["values"]
    regimes = [r["regime"] for r in merged["regimes"]]
    section = merged["events"] if "events" in merged else merged["points"]
    fig = Figure(figsize=(8, 3.2 * n_joints))
    for j in range(n_joints):
        ax = fig.add_subplot(n_joints, 1, j + 1)
        for regime in REGIMES + ("no-section",):
            idx = [i for i, r in enumerate(regimes) if r == regime]
            if not idx:
                continue
            q = wrapped(section[idx][..., j : j + 1], 1)[..., 0]
            ax.plot(np.repeat(values[idx], q.shape[1]), q.ravel(), ",", color=COLOURS[regime])
            ax.plot([], [], ".", color=COLOURS[regime], label=regime)
        ax.set(xlabel=parameter, ylabel=f"q_{j + 1} on the section (rad)")
        if j == 0:
            ax.set_title(f"{title}: bifurcation diagram")
            ax.legend(fontsize=7, loc="upper right")
    paths = [_save(fig, out / "bifurcation.png")]
    if "lyapunov" in merged:
        fig = Figure(figsize=(8, 3.2))
        ax = fig.add_subplot()
        ax.plot(values, merged["lyapunov"], lw=0.8, color="k")
        ax.axhline(0.0, color="tab:red", lw=0.5)
        ax.set(xlabel=parameter, ylabel="lambda_1 (1/s)", title=f"{title}: largest Lyapunov exponent")
        paths.append(_save(fig, out / "lyapunov.png"))
    return paths
