"""The P-R-R planar parallel manipulator of the book's Ch.7: geometry and kinematics.

Three chains carry a platform with pose X_p = (x_p, y_p, phi) (m, m, rad). Each chain is an
actuated prismatic joint, the slider B_i on a straight guide, and two passive revolute joints, at
B_i and at the platform's attachment point C_i. Chain i's guide starts at its home A_i and runs
along the unit vector u_i = (cos alpha_i, sin alpha_i); the slider is at B_i = A_i + rho_i u_i,
rho_i (m) being the joint coordinate q_i. The platform carries C_i at b_i in its own frame:
C_i = p + R(phi) b_i.

Inverse kinematics, |C_i(X_p) - B_i(rho_i)| = l_i, in closed form: with r_i = C_i - A_i,

    rho_i = r_i . u_i + sigma_i sqrt(l_i^2 - |r_i|^2 + (r_i . u_i)^2),

sigma_i = +-1 the chain's branch, the side of the foot of C_i the slider runs on; a negative
radicand means C_i is out of the link's reach, outside the workspace. Velocity relation (7.1),
with the link d_i = C_i - B_i:

    d_i . (C_i' - rho_i' u_i) = 0   =>   q' = J_p X_p',   J_p = B^-1 A,
    A = rows [d_i^T, d_i^T E R(phi) b_i],   B = diag(d_i . u_i),   E = rotation by +90 deg.

Singularities: d_i . u_i = 0, the link across its guide, is the serial singularity at the edge of
the workspace, where B is singular; det A = 0, the three links' lines meeting in one point or
parallel, is the parallel singularity, where the platform gains a free motion.
`singularity_distance` reports both as numbers in [0, 1], 1 far from either. Forward kinematics
is Newton's method on the three constraints from a nearby pose, so the assembly mode of a run is
the one it started in.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .fields import REQUIRED, Field, Fields, read_fields
from .jet import Jet

_E_T = np.array([[0.0, 1.0], [-1.0, 0.0]])  # E^T, E the rotation by +90 deg: (E v)^T = v^T E^T

CHAIN_FIELDS: Fields = {
    "home": Field(
        "the guide's home A_i, where rho_i = 0: [x, y]", "numbers", "m", -10.0, 10.0, size=2, default=REQUIRED
    ),
    "angle_deg": Field("the guide's direction alpha_i to the X axis", "number", "deg", -360.0, 360.0, default=REQUIRED),
    "link": Field("the passive link's length l_i", "number", "m", 0.0, 10.0, open_low=True, default=REQUIRED),
    "attach": Field(
        "the platform's attachment point b_i in the platform frame: [x, y]",
        "numbers",
        "m",
        -10.0,
        10.0,
        size=2,
        default=REQUIRED,
    ),
    "branch": Field("sigma_i, the inverse kinematics' branch", "choice", choices=(1, -1), default=REQUIRED),
}
MECHANISM_FIELDS: Fields = {
    "chains": Field("the chains, each a mapping of the chain fields (below)", "list", size=3, default=REQUIRED)
}


@dataclass(frozen=True)
class Chain:
    """One P-R-R chain: home A_i (m), direction alpha_i (rad), link l_i (m), attachment b_i (m), branch sigma_i."""

    home: tuple[float, float]
    angle_rad: float
    link_m: float
    attach: tuple[float, float]
    branch: int

    @property
    def u(self) -> np.ndarray:
        return np.array([math.cos(self.angle_rad), math.sin(self.angle_rad)])


@dataclass(frozen=True)
class PRRGeometry:
    """The three chains of a P-R-R manipulator (module docstring)."""

    chains: tuple[Chain, Chain, Chain]

    @classmethod
    def from_config(cls, config, where: str) -> PRRGeometry:
        """The geometry of a mapping {chains: [3 x {home, angle_deg, link, attach, branch}]}.

        Parameters
        ----------
        config : Mapping
            The mapping (`MECHANISM_FIELDS`, `CHAIN_FIELDS`).
        where : str
            Its place in the scenario, such as "plan.mechanism", for the messages.

        Returns
        -------
        PRRGeometry
            The three chains.

        Raises
        ------
        ValueError
            Naming `where`.<field>.
        """
        raw = read_fields(config, MECHANISM_FIELDS, where, owner="a P-R-R mechanism")["chains"]
        chains = []
        for i, c in enumerate(raw):
            c = read_fields(c, CHAIN_FIELDS, f"{where}.chains.{i}", owner="a chain")
            chains.append(
                Chain(
                    tuple(c["home"].tolist()),
                    math.radians(c["angle_deg"]),
                    c["link"],
                    tuple(c["attach"].tolist()),
                    int(c["branch"]),
                )
            )
        return cls(tuple(chains))

    def config(self) -> dict:
        """The mapping `from_config` takes back.

        Returns
        -------
        dict
            {chains: [...]}, angles in degrees.
        """
        return {
            "chains": [
                {
                    "home": list(c.home),
                    "angle_deg": math.degrees(c.angle_rad),
                    "link": c.link_m,
                    "attach": list(c.attach),
                    "branch": c.branch,
                }
                for c in self.chains
            ]
        }

    def __post_init__(self) -> None:
        # The chains' numbers as (3, 2) and (3,) arrays: the forward kinematics runs at every stage of the sim.
        object.__setattr__(self, "_home", np.array([c.home for c in self.chains]))
        object.__setattr__(self, "_u", np.array([c.u for c in self.chains]))
        object.__setattr__(self, "_attach", np.array([c.attach for c in self.chains]))
        object.__setattr__(self, "_length2", np.array([c.link_m**2 for c in self.chains]))

    def _turned(self, phi: float) -> tuple[np.ndarray, np.ndarray]:
        """(R(phi) b_i, E R(phi) b_i) as (3, 2) arrays."""
        cos, sin = math.cos(phi), math.sin(phi)
        turned = self._attach @ np.array([[cos, sin], [-sin, cos]])
        return turned, turned @ _E_T

    def attachments(self, pose) -> np.ndarray:
        """The platform's attachment points C_i at a pose.

        Parameters
        ----------
        pose : sequence of float
            The platform's pose (x, y, phi) (m, m, rad).

        Returns
        -------
        numpy.ndarray
            C_i (m), 3 x 2.
        """
        return self._turned(pose[2])[0] + (pose[0], pose[1])

    def sliders(self, rho) -> np.ndarray:
        """The sliders' positions B_i = A_i + rho_i u_i.

        Parameters
        ----------
        rho : sequence of float
            The sliders' joint coordinates rho_i (m), (3,).

        Returns
        -------
        numpy.ndarray
            B_i (m), 3 x 2.
        """
        return self._home + np.asarray(rho, dtype=float)[:, None] * self._u

    def reach(self, pose) -> np.ndarray:
        """Per chain, l_i^2 minus the squared distance of C_i from its guide's line, < 0 out of reach.

        Parameters
        ----------
        pose : sequence of float
            The platform's pose (x, y, phi) (m, m, rad).

        Returns
        -------
        numpy.ndarray
            The radicands of the inverse kinematics (m^2), (3,).
        """
        r = self.attachments(pose) - self._home
        across = r[:, 0] * self._u[:, 1] - r[:, 1] * self._u[:, 0]
        return self._length2 - across * across

    def inverse(self, pose) -> np.ndarray:
        """The inverse kinematics: the sliders' rho_i at a pose, on each chain's branch.

        Parameters
        ----------
        pose : sequence of float
            The platform's pose (x, y, phi) (m, m, rad).

        Returns
        -------
        numpy.ndarray
            rho_i (m), (3,).

        Raises
        ------
        ValueError
            Some C_i is out of its link's reach: the pose is outside the workspace.
        """
        radicand = self.reach(pose)
        if np.any(radicand < 0.0):
            i = int(np.argmin(radicand))
            raise ValueError(
                f"pose {_pose_text(pose)} is outside the workspace: chain {i + 1}'s attachment is "
                f"{math.sqrt(self.chains[i].link_m ** 2 - radicand[i]) * 1e3:.1f} mm from its guide, "
                f"its link {self.chains[i].link_m * 1e3:.1f} mm long"
            )
        return np.array(
            [
                (point - c.home) @ c.u + c.branch * math.sqrt(rad)
                for c, point, rad in zip(self.chains, self.attachments(pose), radicand)
            ]
        )

    def inverse_jets(self, pose: Sequence[Jet]) -> list[Jet]:
        """The inverse kinematics on Jets: rho_i as series of the path parameter.

        Parameters
        ----------
        pose : sequence of Jet
            x, y, phi as Jets of the path parameter; every radicand must be > 0 along them.

        Returns
        -------
        list of Jet
            rho_i (m), one per chain.
        """
        x, y, phi = pose
        sin, cos = phi.sin_cos()
        out = []
        for c in self.chains:
            rx = x + cos * c.attach[0] - sin * c.attach[1] - c.home[0]
            ry = y + sin * c.attach[0] + cos * c.attach[1] - c.home[1]
            ux, uy = c.u
            along = rx * ux + ry * uy
            across = rx * uy - ry * ux
            out.append(along + (-(across * across) + c.link_m**2).sqrt() * c.branch)
        return out

    def _matrices(self, pose, rho) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, diag of B, the links d_i) of (7.1) at pose and rho (module docstring)."""
        turned, arm = self._turned(pose[2])
        links = turned + (pose[0], pose[1]) - self.sliders(rho)
        a = np.column_stack((links, np.einsum("ij,ij->i", links, arm)))
        return a, np.einsum("ij,ij->i", links, self._u), links

    def jacobian(self, pose, rho) -> np.ndarray:
        """J_p of (7.1), q' = J_p X_p'.

        Parameters
        ----------
        pose : sequence of float
            The platform's pose (x, y, phi) (m, m, rad).
        rho : sequence of float
            The sliders' joint coordinates rho_i (m), (3,).

        Returns
        -------
        numpy.ndarray
            J_p, 3 x 3: m/s per (m/s, m/s, rad/s).
        """
        a, b, _ = self._matrices(pose, rho)
        return a / b[:, None]

    def singularity_distance(self, pose, rho) -> tuple[float, float]:
        """The distances from the serial and the parallel singularity, each in [0, 1], 1 far from it.

        Serial: min_i |d_i . u_i| / l_i, 0 with a link across its guide. Parallel: the smallest
        singular value of A with each row scaled to unit force and the moment arms taken over the
        platform's size, divided by sqrt(3); 0 with the links' lines concurrent or parallel.

        Parameters
        ----------
        pose : sequence of float
            The platform's pose (x, y, phi) (m, m, rad).
        rho : sequence of float
            The sliders' joint coordinates rho_i (m), (3,).

        Returns
        -------
        tuple of float
            (serial, parallel).
        """
        a, b, _ = self._matrices(pose, rho)
        links = np.array([c.link_m for c in self.chains])
        size = max(math.hypot(*c.attach) for c in self.chains) or 1.0
        scaled = a / links[:, None] * np.array([1.0, 1.0, 1.0 / size])
        return float(np.min(np.abs(b) / links)), float(np.linalg.svd(scaled, compute_uv=False)[-1] / math.sqrt(3.0))

    def forward(self, rho, guess, tol: float = 1e-13, iterations: int = 30) -> np.ndarray:
        """The forward kinematics: the pose with inverse(pose) = rho nearest `guess`, in its assembly mode.

        Newton's method on |C_i - B_i|^2 - l_i^2 = 0, gradient 2 A, in plain floats: it runs at
        every integrator stage.

        Parameters
        ----------
        rho : sequence of float
            The sliders' joint coordinates rho_i (m), (3,).
        guess : sequence of float
            A nearby pose (x, y, phi) (m, m, rad), such as the previous one.
        tol : float
            Convergence when every |C_i - B_i|^2 - l_i^2 is within tol times the largest l_i^2.
        iterations : int
            The most Newton steps.

        Returns
        -------
        numpy.ndarray
            The pose (x, y, phi), (3,).

        Raises
        ------
        ValueError
            Newton does not converge, or lands with a chain on its other branch: the mechanism
            passed a serial singularity.
        """
        x, y, phi = (float(v) for v in guess)
        chains = [
            (c.home[0] + r * c.u[0], c.home[1] + r * c.u[1], c.attach[0], c.attach[1], c.link_m**2)
            for c, r in zip(self.chains, (float(v) for v in rho))
        ]
        scale = tol * max(c[4] for c in chains)
        for _ in range(iterations):
            cos, sin = math.cos(phi), math.sin(phi)
            rows, f, links = [], [], []
            for sx, sy, bx, by, length2 in chains:
                tx, ty = cos * bx - sin * by, sin * bx + cos * by
                dx, dy = x + tx - sx, y + ty - sy
                f.append(dx * dx + dy * dy - length2)
                rows.append((2.0 * dx, 2.0 * dy, 2.0 * (dy * tx - dx * ty)))
                links.append((dx, dy))
            if max(abs(v) for v in f) <= scale:
                break
            step = solve3(rows, f)
            x, y, phi = x - step[0], y - step[1], phi - step[2]
        else:
            raise ValueError(
                f"forward kinematics of rho = {np.round(np.asarray(rho) * 1e3, 3).tolist()} mm did not "
                f"converge from {_pose_text(guess)} (the mechanism cannot close there)"
            )
        # d_i . u_i = -sigma_i sqrt(...) on the pose's branch (module docstring)
        if any((dx * ux + dy * uy) * c.branch > 0.0 for c, (dx, dy), (ux, uy) in zip(self.chains, links, self._u)):
            raise ValueError(
                f"forward kinematics of rho = {np.round(np.asarray(rho) * 1e3, 3).tolist()} mm left the "
                f"assembly mode (a chain changed branch): the mechanism passed a serial singularity"
            )
        return np.array([x, y, phi])


def solve3(rows, f) -> tuple[float, float, float]:
    """x with rows x = f, 3 x 3, by Cramer's rule in floats.

    Parameters
    ----------
    rows : sequence of sequence of float
        The matrix, row by row.
    f : sequence of float
        The right-hand side, (3,).

    Returns
    -------
    tuple of float
        x.

    Raises
    ------
    ZeroDivisionError
        The matrix is singular.
    """
    (a, b, c), (d, e, g), (h, i, j) = rows
    co = (e * j - g * i, g * h - d * j, d * i - e * h)
    det = a * co[0] + b * co[1] + c * co[2]
    f0, f1, f2 = f
    return (
        (f0 * co[0] + f1 * (c * i - b * j) + f2 * (b * g - c * e)) / det,
        (f0 * co[1] + f1 * (a * j - c * h) + f2 * (c * d - a * g)) / det,
        (f0 * co[2] + f1 * (b * h - a * i) + f2 * (a * e - b * d)) / det,
    )


def _pose_text(pose) -> str:
    x, y, phi = pose
    return f"({x * 1e3:.1f} mm, {y * 1e3:.1f} mm, {math.degrees(phi):.1f} deg)"


def ch7_geometry() -> PRRGeometry:
    """A P-R-R manipulator like the book's Ch.7 one, which gives no geometry (README "Chapter 7").

    The three guides are the sides of an equilateral triangle of inradius 160 mm around the task's
    centre (32.5, 37.5) mm, each a THK KR33 rail of 400 mm with 300 mm stroke, directions 0, 120
    and 240 deg, homes at the rails' starts. The links are 180 mm. The platform is an equilateral
    plate whose joints lie 40 mm from its centre, turned so that at phi = 43.3 deg, the task's mean,
    each faces its guide. Every chain is on branch -1, each link trailing its slider: a rotationally
    symmetric "turbine" layout whose link lines do not meet at the task's centre.

    Returns
    -------
    PRRGeometry
        The geometry, the preset "ch7_prr".
    """
    centre = np.array([0.0325, 0.0375])
    inradius, half_rail, link, radius = 0.160, 0.200, 0.180, 0.040
    chains = []
    for k in range(3):
        alpha = math.radians(120.0 * k)
        normal = alpha - math.pi / 2  # outward, from the centre to the guide
        foot = centre + inradius * np.array([math.cos(normal), math.sin(normal)])
        home = foot - half_rail * np.array([math.cos(alpha), math.sin(alpha)])
        facing = normal - math.radians(43.3)
        chains.append(
            Chain(
                tuple(home.round(6).tolist()),
                alpha,
                link,
                tuple((radius * np.array([math.cos(facing), math.sin(facing)])).round(6).tolist()),
                -1,
            )
        )
    return PRRGeometry(tuple(chains))


GEOMETRY_PRESETS = {"ch7_prr": ch7_geometry}


def resolve_geometry(raw, where: str) -> PRRGeometry:
    """The geometry of a preset name or of a mapping {chains}.

    Parameters
    ----------
    raw : str or Mapping
        A key of `GEOMETRY_PRESETS`, or a mapping for `PRRGeometry.from_config`.
    where : str
        Its place in the scenario, such as "plan.mechanism", for the messages.

    Returns
    -------
    PRRGeometry
        The geometry.

    Raises
    ------
    ValueError
        Naming `where`: an unknown preset or a bad mapping.
    """
    if isinstance(raw, str):
        if raw not in GEOMETRY_PRESETS:
            raise ValueError(f"{where}: unknown mechanism {raw!r}; presets: {', '.join(GEOMETRY_PRESETS)}")
        return GEOMETRY_PRESETS[raw]()
    if not isinstance(raw, Mapping):
        raise ValueError(f"{where}: a preset name ({', '.join(GEOMETRY_PRESETS)}) or a mapping {{chains}}, got {raw!r}")
    return PRRGeometry.from_config(dict(raw), where)
