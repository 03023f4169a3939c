"""PNG figures of a recorded run, one file per figure kind, for `report`.

`FIGURES` maps a kind to a function `(BagRun) -> Figure | None`, None where the kind does not apply
to the run, as a contour plot to a one-DOF ring. A new kind registers with `@figure("contour")`.
Time is in s; errors are in the scenario's state unit, or in its thousandths when they stay below
one (`runs.display_unit`). Every figure names the scenario and law and has a legend per agent.
Figures are built on matplotlib's object API with the Agg canvas: no pyplot state, no display.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sync_control.core.plans.formation import FormationPlan

from .runs import BagRun, display_unit

FigureFunction = Callable[[BagRun], "Figure | None"]
FIGURES: dict[str, FigureFunction] = {}
WIDTH_IN, HEIGHT_IN, DPI = 7.0, 4.0, 150
HUES = colormaps["hsv"]


def figure(kind: str) -> Callable[[FigureFunction], FigureFunction]:
    """Register a figure function under `kind`; its file is <plots dir>/<kind>.png."""

    def register(function: FigureFunction) -> FigureFunction:
        FIGURES[kind] = function
        return function

    return register


def _title(bag: BagRun, what: str) -> str:
    """'<scenario>: <what>' over a line naming the law, with its α if it has one, and the bag."""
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
            ax.axvspan(
                d["start"], d["end"], color="0.85", zorder=0, label=f"disturbance on agent {d.get('agent', '?')}"
            )


def _components(x: np.ndarray) -> np.ndarray:
    """(steps, n, m) whatever the DOF count, so one loop draws one- and many-DOF agents."""
    return x[:, :, None] if x.ndim == 2 else x


def _per_agent_lines(bag: BagRun, ax, x: np.ndarray, factor: float) -> None:
    xs = _components(x)
    m = xs.shape[2]
    for i in range(xs.shape[1]):
        for j in range(m):
            ax.plot(
                bag.run.t,
                xs[:, i, j] * factor,
                color=f"C{i}",
                lw=1.0,
                ls=("-", "--", ":", "-.")[j % 4],
                label=f"agent {i + 1}" + (f", DOF {j + 1}" if m > 1 else ""),
            )


def _true_state_note(bag: BagRun) -> str:
    """What a run with sensors plots: the plants' true state, as the report scores it."""
    return ", true state" if bag.sensed else ""


def _actual_label(i: int, measured: bool) -> str:
    return f"agent {i}: actual $x_{{{i}}}$" + ("" if measured else f" $= x_{{d,{i}}} - e_{{{i}}}$")


@figure("tracking")
def tracking(bag: BagRun) -> Figure | None:
    """Desired x_d and actual position per agent, one panel each; actual = x_d - e without a state."""
    run = bag.run
    if np.isnan(run.x_d).all() or bag.coupled_dof is not None:
        return None
    measured = not np.isnan(run.q).all() and run.q.shape == run.x_d.shape
    actual = run.q if measured else run.x_d - run.e
    fig, axes = _new(bag, "desired vs actual position", rows=run.n)
    xd, xa = _components(run.x_d), _components(actual)
    for i, ax in enumerate(axes):
        for j in range(xd.shape[2]):
            # The actual line is wide and under the dashed desired one, so both stay visible
            # where they coincide to within a line width (they do, at mrad errors).
            ax.plot(run.t, xa[:, i, j], color=f"C{i}", lw=2.4, label=_actual_label(i + 1, measured) if j == 0 else None)
            ax.plot(
                run.t,
                xd[:, i, j],
                color="k",
                lw=1.0,
                ls="--",
                label=f"agent {i + 1}: desired $x_{{d,{i + 1}}}$" if j == 0 else None,
            )
        ax.set_ylabel(f"$x_{{{i + 1}}}$ ({bag.unit})")
        ax.legend(loc="lower right", fontsize=8)
    return fig


@figure("errors")
def errors(bag: BagRun) -> Figure | None:
    """Tracking errors e_i of every agent's true state; formations have `formation_errors`."""
    if bag.coupled_dof is not None:
        return None
    factor, shown = display_unit(bag.unit, np.nanmax(np.abs(bag.run.e_true)))
    fig, (ax,) = _new(bag, "tracking errors $e_i = x_{d,i} - x_i$" + _true_state_note(bag))
    _shade_disturbances(bag, ax)
    _per_agent_lines(bag, ax, bag.run.e_true, factor)
    ax.set_ylabel(f"$e_i$ ({shown})")
    ax.legend(fontsize=8)
    return fig


@figure("sync_errors")
def sync_errors(bag: BagRun) -> Figure | None:
    """Synchronization errors eps_i = w_i - w_{i+1} (2.9) of the true state.

    Computed from the recorded w of both neighbours; formations have `formation_errors`.
    """
    if bag.coupled_dof is not None:
        return None
    eps = bag.run.eps(bag.topology, true_state=True)
    factor, shown = display_unit(bag.unit, np.nanmax(np.abs(eps)))
    ring = "closed ring" if bag.closed else "open chain, $\\varepsilon_n := 0$"
    fig, (ax,) = _new(
        bag, f"synchronization errors $\\varepsilon_i = w_i - w_{{i+1}}$ ({ring})" + _true_state_note(bag)
    )
    _shade_disturbances(bag, ax)
    _per_agent_lines(bag, ax, eps, factor)
    ax.set_ylabel(f"$\\varepsilon_i$ ({shown})")
    ax.legend(fontsize=8)
    return fig


def _formation_plan(bag: BagRun) -> FormationPlan | None:
    """The formation plan of a Ch.8 run of mobile robots, None for other runs."""
    return bag.plan if isinstance(bag.plan, FormationPlan) else None


def _positions(bag: BagRun) -> np.ndarray:
    """Every robot's x, y per step (steps, n, 2): measured, or x_d - e without recorded states."""
    run = bag.run
    q = run.q if not np.isnan(run.q).all() else run.x_d - run.e
    return q[:, :, :2]


def _robot_color(i: int, n: int):
    """Robot i's colour of n, i 0-based: distinct hues, up to 20 then repeating, none grey.

    Grey marks an abandoned robot.
    """
    return HUES((i % 20) / (min(n, 20) + 1))


SNAPSHOTS = 4  # instants at which the formation figure draws the shape and the robots on it


def _draw_formation(ax, bag: BagRun, plan, k: int, trail_from: int = 0) -> None:
    """Paths up to step k, the shape at t_k with the robots' targets on it, and the robots at t_k.

    An abandoned robot is grey with a cross from its step on.
    """
    run, xy = bag.run, _positions(bag)
    t = run.t[k]
    outline = plan.outline(t)
    ax.plot(outline[:, 0], outline[:, 1], color="0.6", lw=0.8, ls="--")
    for i in range(run.n):
        gone = run.abandoned.get(i + 1)
        color = "0.5" if gone is not None and gone <= k else _robot_color(i, run.n)
        ax.plot(xy[trail_from : k + 1, i, 0], xy[trail_from : k + 1, i, 1], color=color, lw=0.8)
        target = plan.desired(i + 1, t).x
        ax.plot(*target[:2], marker="o", ms=3, mfc="none", color="k")
        ax.plot(*xy[k, i], marker="x" if color == "0.5" else ".", ms=6, color=color)


# The contour figure magnifies the tool's contour error until its peak is this share of the contour's extent.
CONTOUR_ERROR_SHARE = 0.08


@figure("contour")
def contour(bag: BagRun) -> Figure | None:
    """Ch.6: the desired machine path in 3-D, dashed, and the tool path, its contour error magnified.

    The tool path is drawn as c - M delta, delta = c - x exact, c the nearest contour point and the
    magnification M in the title.
    """
    errors = bag.contour_errors
    if errors is None:
        return None
    run = bag.run
    factor, shown = display_unit(bag.unit)
    path = run.x_d * factor
    nearest = (run.x_d - run.e_true + errors.exact) * factor
    peak = float(np.max(np.linalg.norm(errors.exact, axis=1)))
    gain = CONTOUR_ERROR_SHARE * float(np.max(np.ptp(path, axis=0))) / (peak * factor) if peak > 0 else 1.0
    tool = nearest - gain * errors.exact * factor
    fig = Figure(figsize=(WIDTH_IN, WIDTH_IN * 0.8), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    ax.plot(*path.T, color="k", ls="--", lw=1.0, label="desired contour $x_d$")
    ax.plot(*tool.T, color="C3", lw=1.2, label=f"tool path, contour error x {gain:.3g}")
    for j, name in enumerate("XYZ"):
        getattr(ax, f"set_{'xyz'[j]}label")(f"{name} ({shown})")
    ax.legend(fontsize=8)
    peak_text = f"{peak * 1e6:.3g} µm" if bag.unit == "m" else f"{peak:.3g} {bag.unit}"
    fig.suptitle(_title(bag, f"contour, peak |δ| {peak_text}"), fontsize=9)
    return fig


@figure("contour_errors")
def contour_errors(bag: BagRun) -> Figure | None:
    """Ch.6: the contour error delta per axis along the run, exact and estimated.

    The exact one solid, the book's estimate T e of (6.4)-(6.6) dashed.
    """
    errors = bag.contour_errors
    if errors is None:
        return None
    factor, shown = display_unit(bag.unit, float(np.max(np.abs(errors.exact))))
    fig, (ax,) = _new(bag, "contour error $\\delta = c - x$ per axis: exact (solid), $T e$ of (6.4) (dashed)")
    for j, name in enumerate("XYZ"):
        ax.plot(bag.run.t, errors.exact[:, j] * factor, color=f"C{j}", lw=1.4, label=f"$\\delta_{name}$ exact")
        ax.plot(
            bag.run.t,
            errors.estimate[:, j] * factor,
            color="k",
            lw=0.8,
            ls="--",
            label="$T e$ (6.4)" if j == 0 else None,
        )
    ax.set_ylabel(f"$\\delta$ ({shown})")
    ax.legend(fontsize=8, ncol=2)
    return fig


# The platform figure magnifies the pose error until its peak is this share of the path's extent.
PLATFORM_ERROR_SHARE = 0.08


@figure("platform")
def platform(bag: BagRun) -> Figure | None:
    """Ch.7: the platform's desired path in the plane and the path of its true pose.

    The desired path is dashed, with its poses' vertices; the true pose, by forward kinematics of
    the true sliders, has its error magnified by the M in the legend.
    """
    errors = bag.platform_errors
    if errors is None:
        return None
    desired, error = errors.desired[:, :2] * 1e3, errors.error[:, :2] * 1e3
    peak = float(np.max(np.linalg.norm(error, axis=1)))
    gain = PLATFORM_ERROR_SHARE * float(np.max(np.ptp(desired, axis=0))) / peak if peak > 0 else 1.0
    fig = Figure(figsize=(WIDTH_IN, WIDTH_IN * 0.8), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot(*desired.T, color="k", ls="--", lw=1.0, label="desired platform path $X_p^d$")
    ax.plot(*(desired - gain * error).T, color="C3", lw=1.2, label=f"platform path, error x {gain:.3g}")
    vertices = bag.plan.poses[:, :2] * 1e3
    ax.plot(*vertices.T, ls="none", marker="o", mfc="none", color="k", ms=5, label="poses of the plan")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(_title(bag, f"platform path, peak |X_p^d - X_p| {peak * 1e3:.3g} µm"), fontsize=9)
    return fig


@figure("platform_errors")
def platform_errors(bag: BagRun) -> Figure | None:
    """Ch.7: the platform's pose error X_p^d - X_p along the run, as Table 7.2's platform rows.

    x and y are in the run's length unit, phi in deg.
    """
    errors = bag.platform_errors
    if errors is None:
        return None
    fig, (top, bottom) = _new(bag, "platform pose error $X_p^d - X_p$ (forward kinematics of the true sliders)", rows=2)
    factor, shown = display_unit("m", float(np.max(np.abs(errors.error[:, :2]))))
    for j, name in enumerate("xy"):
        top.plot(bag.run.t, errors.error[:, j] * factor, color=f"C{j}", lw=1.2, label=f"${name}_p$")
    top.set_ylabel(f"position ({shown})")
    top.legend(fontsize=8)
    bottom.plot(bag.run.t, np.degrees(errors.error[:, 2]), color="C2", lw=1.2, label="$\\phi$")
    bottom.set_ylabel("orientation (deg)")
    bottom.legend(fontsize=8)
    return fig


@figure("formation")
def formation(bag: BagRun) -> Figure | None:
    """XY paths of every robot, and the shape at several instants with the targets and robots on it.

    The shape is dashed, the targets circles, the robots dots; an abandoned robot is grey with a
    cross.
    """
    plan = _formation_plan(bag)
    if plan is None:
        return None
    fig = Figure(figsize=(WIDTH_IN, WIDTH_IN), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    steps = bag.run.t.size
    instants = np.linspace(0, steps - 1, SNAPSHOTS).round().astype(int)
    for k in instants:
        _draw_formation(ax, bag, plan, int(k))
    gone = ", ".join(
        f"robot {a} abandoned at {bag.run.t[min(k, steps - 1)]:.3f} s" for a, k in bag.run.abandoned.items()
    )
    fig.suptitle(
        _title(
            bag,
            "formation: XY paths, shape at t = "
            + ", ".join(f"{bag.run.t[k]:.2f}" for k in instants)
            + " s"
            + (f"; {gone}" if gone else ""),
        ),
        fontsize=9,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    return fig


@figure("formation_errors")
def formation_errors(bag: BagRun) -> Figure | None:
    """e and eps of every robot for x and y, two scalar rings, as the ring had them.

    An abandoned robot's e is drawn up to its abandonment, which is marked; its w = 0 in its
    neighbours' eps after.
    """
    if bag.coupled_dof is None:
        return None
    run = bag.run
    e, eps = run.e_on_ring(), run.eps(bag.topology)
    fig, axes = _new(bag, "formation errors: $e$ and $\\varepsilon = w_i - w_{i+1}$ for x and y", rows=4)
    for ax, (name, x, j) in zip(
        axes, (("e_x", e, 0), ("e_y", e, 1), ("\\varepsilon_x", eps, 0), ("\\varepsilon_y", eps, 1))
    ):
        for i in range(run.n):
            ax.plot(run.t, x[:, i, j], color=_robot_color(i, run.n), lw=0.8, label=f"robot {i + 1}")
        for a, k in run.abandoned.items():
            ax.axvline(run.t[min(k, run.t.size - 1)], color="k", ls=":", lw=1.0, label=f"robot {a} abandoned")
        ax.set_ylabel(f"${name}$ (m)")
    axes[0].legend(fontsize=6, ncol=7, loc="upper right")
    return fig


@figure("wheel_torques")
def wheel_torques(bag: BagRun) -> Figure | None:
    """The wheel torques tau_l, tau_r of every differential-drive robot, Appendix (8.47)-(8.48)."""
    spec = bag.spec
    if spec is None or not any(p.kind == "mobile" and p.config.get("model") == "diff_drive" for p in spec.sim.plants):
        return None
    run = bag.run
    fig, axes = _new(bag, "wheel torques (N m)", rows=2)
    for i, plant in enumerate(spec.sim.plants):
        if plant.config.get("model") == "diff_drive":
            for ax, j in zip(axes, (0, 1)):
                ax.plot(run.t, run.tau[:, i, j], color=_robot_color(i, run.n), lw=0.8, label=f"robot {i + 1}")
    axes[0].set_ylabel("$\\tau_l$ (N m)")
    axes[1].set_ylabel("$\\tau_r$ (N m)")
    axes[0].legend(fontsize=7, ncol=5)
    return fig


def animate_formation(bag: BagRun, path: Path, frame_s: float = 0.05, trail_s: float = 1.0) -> Path:
    """Write a GIF of the formation to `path`: `formation`'s drawing, one frame per frame_s of sim time.

    Trails are trail_s long. ValueError if the run is not a formation of mobile robots.
    """
    from PIL import Image  # Pillow comes with matplotlib; only the animation needs it

    plan = _formation_plan(bag)
    if plan is None:
        raise ValueError("not a formation run of mobile robots (plan kind formation); nothing to animate")
    run, xy = bag.run, _positions(bag)
    dt = float(run.t[1] - run.t[0])
    every, trail = max(1, round(frame_s / dt)), max(1, round(trail_s / dt))
    lo, hi = np.nanmin(xy, axis=(0, 1)), np.nanmax(xy, axis=(0, 1))
    pad = 0.05 * float(np.max(hi - lo)) + 1e-3
    frames = []
    for k in range(0, run.t.size, every):
        fig = Figure(figsize=(5.0, 5.0), dpi=80, layout="constrained")
        canvas = FigureCanvasAgg(fig)
        ax = fig.subplots()
        _draw_formation(ax, bag, plan, k, max(0, k - trail))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_title(f"{bag.name}  t = {run.t[k]:.2f} s", fontsize=9)
        canvas.draw()
        frames.append(Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba()).convert("P"))
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=round(1000 * frame_s), loop=0)
    return path


def write_plots(bag: BagRun, directory: Path, kinds: list[str] | None = None) -> dict[str, Path]:
    """Write <directory>/<kind>.png for each registered kind, or each of `kinds`, that applies.

    Returns {kind: path} of the files written.
    """
    directory.mkdir(parents=True, exist_ok=True)
    written = {}
    for kind in kinds or list(FIGURES):
        fig = FIGURES[kind](bag)
        if fig is not None:
            path = directory / f"{kind}.png"
            fig.savefig(path)
            written[kind] = path
    return written
