"""Serial manipulators as plants: Pinocchio models built from URDF (book Ch.5, (5.1)).

Each arm obeys, in joint coordinates q (rad for revolute joints, m for prismatic ones),

    M(q) q'' + C(q, q') q' + g(q) + F_v q' + F_c tanh(q' / v_s) = sat(tau + d(t)) + J_v(q)^T f_ext(t),

the book's (5.1) H(q) q'' + C(q, q') q' + F(q, q') = tau with F split into gravity g(q), viscous
friction F_v = diag(viscous) and Coulomb friction F_c = diag(coulomb), smoothed over the velocity
width v_s by tanh so that the right-hand side stays Lipschitz. With a `static` level F_s != F_c
the Coulomb term becomes Stribeck's [F_c + (F_s - F_c) exp(-(q'/v_st)^2)] tanh(q'/v_s)
(`friction.StribeckFriction`, the nonlinear-dynamics paper's joints). tau is the controller's
joint torque, d an injected joint-torque offset (an `EffortPulse`), sat() the drives' per-joint
torque limit, unlimited by default, and f_ext a force on a frame of the arm in world-aligned axes.
J_v is the linear rows of that frame's LOCAL_WORLD_ALIGNED Jacobian: by virtual work,
f . dp = (J_v^T f) . dq.

q'' comes from the articulated-body algorithm (`pinocchio.aba`; Featherstone, *Rigid Body Dynamics
Algorithms*, 2008, Table 7.1) with the friction and external torques folded into its torque argument:

    q'' = ABA(q, q', sat(tau + d) - F_v q' - F_c tanh(q'/v_s) + J_v^T f).

A payload is a rigid body, of mass m with its centre of mass at `offset` in a named frame and its
rotational inertia about that centre in the frame's axes, added to the inertia of the link
carrying the frame. It is a plant property: the URDF published as robot_description is the arm
without it, so an adaptive controller has something to learn.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from sync_control.core.fields import REQUIRED, Field, Fields, check_fields, read_fields
from sync_control.core.regressors import fit_theta
from sync_control.core.urdf import robot_model

from .axis import STANDARD_GRAVITY_M_S2
from .base import register_plant_kind
from .friction import FRICTION_FIELDS, StribeckFriction

URDF_PACKAGE = "sync_sim"
URDF_DIR = "urdf"
DEFAULT_GRAVITY = (0.0, 0.0, -STANDARD_GRAVITY_M_S2)

ARM_SOURCE: Fields = {
    "urdf": Field("a shipped URDF's name (planar_2link, crs_a460_3dof) or a .urdf file's path; or model", "text"),
    "model": Field(
        "an arm of uniform rods in the x-y plane, from lengths and masses; or urdf", "choice", choices=("planar_arm",)
    ),
    "lengths": Field("with model planar_arm: each link's length", "numbers", "m", 0.0, open_low=True),
    "masses": Field("with model planar_arm: each link's mass", "numbers", "kg", 0.0, open_low=True, size="link"),
}


def _per_joint(field: Field) -> Field:
    """A friction parameter of `friction.FRICTION_FIELDS` as an arm takes it: one for all joints, or one per joint."""
    return replace(field, size="joint", one_for_all=True)


ARM_OPTIONS: Fields = {
    "gravity": Field(
        "the gravity vector [gx, gy, gz]; true: 9.80665 m/s^2 along -z, false: none",
        "numbers",
        "m/s^2",
        size=3,
        default=True,
    ),
    "viscous": _per_joint(FRICTION_FIELDS["viscous"]),
    "coulomb": _per_joint(FRICTION_FIELDS["coulomb"]),
    "coulomb_velocity": replace(FRICTION_FIELDS["smoothing"], kind="number"),
    "static": _per_joint(FRICTION_FIELDS["static"]),
    "stribeck_velocity": replace(FRICTION_FIELDS["stribeck_velocity"], kind="number"),
    "torque_limit": Field(
        "drive torque limit",
        "numbers",
        "N m",
        0.0,
        math.inf,
        open_low=True,
        default=math.inf,
        size="joint",
        one_for_all=True,
    ),
    "payload": Field("a rigid body the arm carries, not in the URDF the controller gets (below)", "mapping"),
    "ee_frame": Field("the frame force disturbances push by default", "text", default="tool"),
}
PAYLOAD_FIELDS: Fields = {
    "mass": Field("mass", "number", "kg", 0.0, open_low=True, default=REQUIRED),
    "frame": Field("the frame it is fixed to (on a moving link)", "text", default="tool"),
    "offset": Field("its centre of mass in that frame, [x, y, z]", "numbers", "m", size=3, default=0),
    "inertia": Field(
        "(ixx, iyy, izz, ixy, ixz, iyz) about its centre, in the frame's axes", "numbers", "kg m^2", size=6, default=0
    ),
}


def shipped_urdfs() -> list[str]:
    """Names (without .urdf) of the URDF files installed with the package."""
    folder = resources.files(URDF_PACKAGE) / URDF_DIR
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".urdf"))


def read_urdf(name_or_path: str) -> str:
    """The XML of a shipped URDF (by name, e.g. 'planar_2link') or of a .urdf file (by path).

    A relative path is taken from the current working directory.
    """
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ValueError(
            f"urdf: a shipped URDF name ({', '.join(shipped_urdfs())}) or a path to a .urdf file, got {name_or_path!r}"
        )
    shipped = resources.files(URDF_PACKAGE) / URDF_DIR / f"{name_or_path}.urdf"
    if shipped.is_file():
        return shipped.read_text()
    path = Path(name_or_path)
    # A regular file only: reading a device or a pipe (/dev/zero, /dev/stdin) might never end.
    problem = "no such regular file"
    if path.is_file():
        try:
            return path.read_text()
        except (OSError, UnicodeDecodeError) as err:
            problem = err.__class__.__name__
    raise ValueError(
        f"urdf: {name_or_path!r} is neither a shipped URDF ({', '.join(shipped_urdfs())}) "
        f"nor a readable file ({problem})"
    )


@contextmanager
def _stderr_to(file):
    """The process's fd 2, where C++ libraries write, redirected to `file` inside the block."""
    sys.stderr.flush()
    saved = os.dup(2)
    os.dup2(file.fileno(), 2)
    try:
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def check_urdf(xml: str) -> None:
    """ValueError with the reason on one line unless Pinocchio builds a model of the URDF `xml`.

    The XML is checked first, for being well-formed with a <robot> root, then parsed with the
    C-level stderr (fd 2) captured, whose first error message becomes the reason. For reading a
    scenario only, in one thread: another thread's writes to fd 2 meanwhile would be captured too.
    The model parsed here is cached for the plant (`robot_model`).
    """
    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as err:
        raise ValueError(f"not well-formed XML ({err})") from None
    if root.tag != "robot":
        raise ValueError(f"the root element is <{root.tag}>; a URDF's is <robot>")
    with tempfile.TemporaryFile() as captured:
        try:
            with _stderr_to(captured):
                robot_model(xml)
        except ValueError:
            captured.seek(0)
            printed = captured.read().decode(errors="replace").splitlines()
            reasons = [line.split("Error:", 1)[1].strip() for line in printed if "Error:" in line]
            raise ValueError(
                f"not a valid URDF ({reasons[0] if reasons else 'Pinocchio builds no model of it'})"
            ) from None


def _check_name(value, name: str) -> str:
    if not isinstance(value, str) or not value.replace("_", "").isalnum():
        raise ValueError(f"{name}: need a name of letters, digits and '_', got {value!r}")
    return value


def planar_arm_urdf(
    lengths: Sequence[float], masses: Sequence[float], name: str = "planar_arm", tool_frame: str = "tool"
) -> str:
    """URDF of a planar serial arm of uniform thin rods, all joints revolute about z.

    Link j is a rod of length l_j and mass m_j along its x axis, centre of mass at l_j / 2, inertia
    about the centre diag(0, m_j l_j^2 / 12, m_j l_j^2 / 12) (thin rod), so about its joint
    m_j l_j^2 / 3 as the book's (5.34) uses. Joint j+1 sits at the tip of link j; a fixed frame
    `tool_frame` marks the tip of the last link. The arm moves in the x-y plane, so the default
    gravity along -z does no work; a gravity vector in the plane gives the vertical-plane arm. The
    plant ignores the joint limits, which URDF requires on revolute joints; its torque limit is a
    plant option.
    """
    links = np.atleast_1d(ARM_SOURCE["lengths"].check_array(lengths, "lengths"))
    if links.ndim != 1 or not links.size:
        raise ValueError(f"lengths: need one or more numbers, got {lengths!r}")
    # Python floats: their repr is what the URDF's text (and its comment) shows.
    masses = ARM_SOURCE["masses"].check_array(masses, "masses", {"link": links.size}).tolist()
    lengths = links.tolist()
    _check_name(name, "name")
    _check_name(tool_frame, "tool_frame")
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- Generated by sync_sim.plants.arm.planar_arm_urdf(lengths={lengths}, masses={masses}, "
        f"name={name!r}, tool_frame={tool_frame!r}). -->",
        f'<robot name="{name}">',
        '  <link name="base_link"/>',
    ]
    parent, x_joint = "base_link", 0.0
    for j, (l, m) in enumerate(zip(lengths, masses), start=1):
        i_perp = m * l * l / 12.0
        lines += [
            f'  <joint name="joint_{j}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link_{j}"/>',
            f'    <origin xyz="{x_joint!r} 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            '    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="100"/>',
            "  </joint>",
            f'  <link name="link_{j}">',
            "    <inertial>",
            f'      <origin xyz="{l / 2.0!r} 0 0" rpy="0 0 0"/>',
            f'      <mass value="{m!r}"/>',
            f'      <inertia ixx="0" ixy="0" ixz="0" iyy="{i_perp!r}" iyz="0" izz="{i_perp!r}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="{l / 2.0!r} 0 0" rpy="0 1.5707963267948966 0"/>',
            f'      <geometry><cylinder radius="0.015" length="{l!r}"/></geometry>',
            "    </visual>",
            "  </link>",
        ]
        parent, x_joint = f"link_{j}", l
    lines += [
        f'  <joint name="{tool_frame}_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{tool_frame}"/>',
        f'    <origin xyz="{x_joint!r} 0 0" rpy="0 0 0"/>',
        "  </joint>",
        f'  <link name="{tool_frame}"/>',
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def _rotational_inertia(six) -> np.ndarray:
    """The symmetric 3x3 matrix of (ixx, iyy, izz, ixy, ixz, iyz), URDF's order."""
    ixx, iyy, izz, ixy, ixz, iyz = six
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class Payload:
    """A rigid body carried by the arm: mass (kg) with its centre at `offset` (m) in `frame`.

    inertia is (ixx, iyy, izz, ixy, ixz, iyz) in kg m^2 about the centre of mass, in the frame's
    axes; all zero makes a point mass. The fields are `PAYLOAD_FIELDS`, None taking the default; a
    value outside them is a ValueError naming payload.<field>, as is an inertia no real body has.
    """

    mass: float
    frame: str | None = None
    offset: Sequence[float] | None = None
    inertia: Sequence[float] | None = None

    def __post_init__(self) -> None:
        values = read_fields(asdict(self), PAYLOAD_FIELDS, "payload")
        inertia = values["inertia"].tolist()
        principal = np.linalg.eigvalsh(_rotational_inertia(inertia))
        tol = 1e-12 * max(1.0, float(np.abs(principal).max()))
        # A real body: positive semi-definite, and each principal moment at most the sum of the others.
        if principal[0] < -tol or principal[2] > principal[0] + principal[1] + tol:
            raise ValueError(
                f"payload.inertia: (ixx, iyy, izz, ixy, ixz, iyz) is not the inertia of a real "
                f"body (principal moments {principal.tolist()}), got {inertia!r}"
            )
        object.__setattr__(self, "mass", values["mass"])
        object.__setattr__(self, "frame", values["frame"])
        object.__setattr__(self, "offset", tuple(values["offset"].tolist()))
        object.__setattr__(self, "inertia", tuple(inertia))

    def spatial_inertia(self) -> pin.Inertia:
        """The payload's spatial inertia expressed in its frame."""
        return pin.Inertia(self.mass, np.array(self.offset), _rotational_inertia(self.inertia))


class Manipulator:
    """A fixed-base serial arm as a plant: q, v one entry per joint, effort the joint torques in N m or N.

    The keyword arguments are the scenario's plant fields, `ARM_OPTIONS`, the unset ones at their
    defaults; a bad one is a ValueError naming it. payload is a `Payload`; ee_frame is the
    end-effector frame that force disturbances act on by default.
    """

    def __init__(self, urdf_xml: str, *, payload: Payload | None = None, **options):
        try:
            # Its own copy: gravity and a payload change the model.
            model = pin.Model(robot_model(urdf_xml))
        except ValueError as err:
            raise ValueError(f"urdf: {err}") from None
        if model.nv < 1 or model.nq != model.nv:
            raise ValueError(
                f"urdf: robot {model.name!r} needs revolute or prismatic joints only "
                f"(nq = {model.nq}, nv = {model.nv}; continuous and floating joints are not supported)"
            )
        self.robot_description = urdf_xml
        self.model = model
        self.n_dof = model.nv
        self.n_effort = model.nv  # one drive per joint
        self.joints = tuple(model.names[1:])
        self.unit = "rad"
        gravity = options.get("gravity")
        if gravity is None:
            gravity = ARM_OPTIONS["gravity"].default
        if isinstance(gravity, bool):
            # true and false name the usual vectors; any other value is read as [gx, gy, gz].
            gravity = DEFAULT_GRAVITY if gravity else (0.0, 0.0, 0.0)
        values = read_fields({**options, "gravity": gravity}, ARM_OPTIONS, "", {"joint": self.n_dof}, "kind arm")
        model.gravity = pin.Motion(values["gravity"], np.zeros(3))
        self.viscous, self.coulomb = values["viscous"], values["coulomb"]
        self.coulomb_velocity = values["coulomb_velocity"]
        # Stribeck's break-away peak (friction.StribeckFriction, smoothing = coulomb_velocity): only
        # where a static level above or below Coulomb's is given, so Coulomb-only arms keep their numbers.
        self.static = self.coulomb.copy() if values["static"] is None else values["static"]
        self.stribeck_velocity = values["stribeck_velocity"]
        self._stribeck = (
            None
            if np.array_equal(self.static, self.coulomb)
            else StribeckFriction.of(
                viscous=0.0,
                coulomb=self.coulomb,
                static=self.static,
                stribeck_velocity=self.stribeck_velocity,
                smoothing=self.coulomb_velocity,
            )
        )
        self.torque_limit = values["torque_limit"]
        self.effort_limit = tuple(self.torque_limit.tolist())
        self.ee_frame = values["ee_frame"]
        self.ee_frame_id = self.frame_id(self.ee_frame, "ee_frame")
        if payload is not None:
            fid = self.frame_id(payload.frame, "payload.frame")
            frame = model.frames[fid]
            if frame.parentJoint == 0:
                raise ValueError(
                    f"payload.frame: {payload.frame!r} is fixed to the base; pick a frame on a moving link"
                )
            model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(
                payload.spatial_inertia()
            )
        self.payload = payload
        self.data = model.createData()
        # Hot-path constants: which terms exist, so absent ones cost nothing.
        self._viscous_on = bool(np.any(self.viscous))
        self._coulomb_on = bool(np.any(self.coulomb))
        self._inv_vs = 1.0 / self.coulomb_velocity
        self._limited = bool(np.any(np.isfinite(self.torque_limit)))
        self._neg_limit = -self.torque_limit

    def config(self) -> dict:
        """The canonical plant fields (every default explicit): what `ArmKind.build` takes back."""
        payload = self.payload
        return {
            "urdf": self.robot_description,
            "gravity": self.model.gravity.linear.tolist(),
            "viscous": self.viscous.tolist(),
            "coulomb": self.coulomb.tolist(),
            "coulomb_velocity": self.coulomb_velocity,
            "static": self.static.tolist(),
            "stribeck_velocity": self.stribeck_velocity,
            "torque_limit": self.torque_limit.tolist(),
            "payload": None
            if payload is None
            else {
                "mass": payload.mass,
                "frame": payload.frame,
                "offset": list(payload.offset),
                "inertia": list(payload.inertia),
            },
            "ee_frame": self.ee_frame,
        }

    def joint_names(self, index: int) -> list[str]:
        """The URDF's joints (the same for every agent index)."""
        return list(self.joints)

    effort_names = joint_names  # one drive per joint

    def frame_id(self, name: str, field: str = "frame") -> int:
        """Pinocchio's index of a frame (link or joint name); ValueError naming `field` if absent."""
        if isinstance(name, str) and self.model.existFrame(name):
            return self.model.getFrameId(name)
        frames = ", ".join(f.name for f in self.model.frames if f.name != "universe")
        raise ValueError(f"{field}: {name!r} is not a frame of {self.model.name!r}; frames: {frames}")

    def applied_effort(self, tau, disturbance=0.0) -> np.ndarray:
        """sat(tau + d) per joint in N m, a new array (interface: `MotionAxis.applied_effort`)."""
        u = np.add(tau, disturbance)
        if self._limited:
            np.minimum(u, self.torque_limit, out=u)
            np.maximum(u, self._neg_limit, out=u)
        return u

    def force_torque(self, q: np.ndarray, frame_id: int, force) -> np.ndarray:
        """J_v(q)^T f: the joint torque of a world-aligned force f (N) applied at the frame's origin."""
        jac = pin.computeFrameJacobian(self.model, self.data, q, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return jac[:3].T @ force

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau, disturbance=0.0, forces=()) -> np.ndarray:
        """q'' from ABA, friction and external torques folded into tau (interface: `MotionAxis.acceleration`).

        tau and disturbance are joint torques, d an array of n_dof or one number. forces, the one
        argument beyond the interface, is a sequence of (frame_id, f) pairs, f a world-aligned
        3-vector in N whose J_v(q)^T f follows q. t is unused: the caller holds tau, d and f over
        the control period.
        """
        u = self.applied_effort(tau, disturbance)
        if self._viscous_on:
            u -= self.viscous * v
        if self._stribeck is not None:
            u -= self._stribeck.torque(v)
        elif self._coulomb_on:
            u -= self.coulomb * np.tanh(v * self._inv_vs)
        for frame_id, force in forces:
            u += self.force_torque(q, frame_id, force)
        return pin.aba(self.model, self.data, q, v, u)

    def acceleration_jacobian(self, t: float, q: np.ndarray, v: np.ndarray, tau, disturbance=0.0, forces=()):
        """(dq''/dq, dq''/dv, dq''/dtau) by Pinocchio's ABA derivatives (`MotionAxis.acceleration_jacobian`).

        The drives are taken unsaturated, friction by its slope at q', and an end-effector force's
        J_v(q)^T f by central differences in q.
        """
        u = np.add(tau, disturbance)
        damping = np.zeros(self.n_dof)
        if self._viscous_on:
            u = u - self.viscous * v
            damping = damping + self.viscous
        if self._stribeck is not None:
            u = u - self._stribeck.torque(v)
            damping = damping + self._stribeck.slope(v)
        elif self._coulomb_on:
            t_v = np.tanh(v * self._inv_vs)
            u = u - self.coulomb * t_v
            damping = damping + self.coulomb * self._inv_vs * (1.0 - t_v * t_v)
        dforce = np.zeros((self.n_dof, self.n_dof))
        for frame_id, force in forces:
            u = u + self.force_torque(q, frame_id, force)
            for j, e in enumerate(np.eye(self.n_dof) * 1e-7):
                dforce[:, j] += (
                    self.force_torque(q + e, frame_id, force) - self.force_torque(q - e, frame_id, force)
                ) / 2e-7
        a_q, a_v, minv = (np.array(x) for x in pin.computeABADerivatives(self.model, self.data, q, v, u))
        return a_q + minv @ dforce, a_v - minv * damping, minv

    def encoder_scale(self) -> dict[str, tuple[float | None, ...]]:
        """Per encoder kind (`sensors.resolve_encoder`), what one state unit of each joint is to it.

        A revolute joint's rad is 1/2 pi revolutions of an encoder on the joint's output
        (counts_per_rev), a prismatic joint's m is 1 m of its scale (counts_per_m); None for the
        other kind.
        """
        prismatic = [joint.shortname().startswith("JointModelP") for joint in self.model.joints[1:]]
        return {
            "counts_per_rev": tuple(None if p else 1.0 / (2.0 * math.pi) for p in prismatic),
            "counts_per_m": tuple(1.0 if p else None for p in prismatic),
        }

    def true_parameters(self, regressor) -> np.ndarray:
        """The arm's theta in `regressor`'s parameters (`PlantSet.true_parameters`), fitted to its model.

        The least-squares fit to its Pinocchio model, payload and gravity included; Coulomb friction
        and the plant's own viscous F_v are not in it.
        """
        return fit_theta(regressor, self.model)[0]

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """M(q) with the payload, symmetrized from the upper triangle crba fills."""
        m = pin.crba(self.model, self.data, q)
        return np.triu(m) + np.triu(m, 1).T

    def bounds(self, q_path: np.ndarray) -> dict:
        """The arm's bounds over q_path (samples, n_dof) (`PlantSet.bounds`): M(q)'s diagonal and F_v.

        `outside` names the terms the controller's URDF does not describe: Coulomb or Stribeck
        friction, a torque limit, the payload. Gravity is in the URDF, so it is not listed.
        """
        diagonal = np.array([np.diag(self.inertia(q)) for q in q_path])
        outside = {}
        if self._coulomb_on or self._stribeck is not None:
            outside["coulomb"] = f"Coulomb friction F_c = {self.coulomb.tolist()} N m" + (
                "" if self._stribeck is None else f", static F_s = {self.static.tolist()} N m (Stribeck)"
            )
        if self._limited:
            outside["limit"] = f"torque limit {self.torque_limit.tolist()} N m"
        if self.payload is not None:
            outside["payload"] = f"payload {self.payload.mass:g} kg on {self.payload.frame} (not in the URDF)"
        return {
            "inertia_min": tuple(diagonal.min(axis=0)),
            "inertia_max": tuple(diagonal.max(axis=0)),
            "viscous_min": tuple(self.viscous),
            "viscous_max": tuple(self.viscous),
            "outside": outside,
        }

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy, 1/2 v^T M(q) v + U(q) (J), with the plant's gravity."""
        return pin.computeKineticEnergy(self.model, self.data, q, v) + pin.computePotentialEnergy(
            self.model, self.data, q
        )


def _arm_urdf(plant: dict, path: str) -> str:
    """The URDF XML of an arm entry: a shipped name or file (`urdf`) or a generated model."""
    if ("urdf" in plant) == ("model" in plant):
        raise ValueError(f"{path}plant: give either urdf (a shipped name or a .urdf path) or model: planar_arm")
    try:
        if "urdf" in plant:
            if "lengths" in plant or "masses" in plant:
                raise ValueError("lengths: only with model: planar_arm")
            return read_urdf(ARM_SOURCE["urdf"].check(plant["urdf"], "urdf"))
        ARM_SOURCE["model"].check(plant["model"], "model")
        if "lengths" not in plant or "masses" not in plant:
            raise ValueError("lengths: model planar_arm needs lengths and masses (one per link)")
        return planar_arm_urdf(plant["lengths"], plant["masses"])
    except ValueError as err:
        raise ValueError(f"{path}plant.{err}") from None


@register_plant_kind
class ArmKind:
    """`kind: arm`: `plant` is {urdf: NAME or PATH} or {model: planar_arm, lengths, masses}, + ARM_OPTIONS."""

    name = "arm"
    fields: Fields = {**ARM_SOURCE, **ARM_OPTIONS}

    @staticmethod
    def parts() -> dict[str, Fields]:
        """The format's section of the payload mapping."""
        return {"payload": PAYLOAD_FIELDS}

    @staticmethod
    def resolve(plant, path: str) -> Manipulator:
        if not isinstance(plant, dict):
            raise ValueError(f"{path}plant: an arm needs a mapping with urdf (or model: planar_arm) and options")
        check_fields(plant, ArmKind.fields, f"{path}plant", "kind arm")
        xml = _arm_urdf(plant, path)
        try:
            check_urdf(xml)
        except ValueError as err:
            raise ValueError(f"{path}plant.{'urdf' if 'urdf' in plant else 'model'}: {err}") from None
        options = {k: plant[k] for k in ARM_OPTIONS if k in plant}
        if options.get("payload") is not None:
            options["payload"] = read_fields(options["payload"], PAYLOAD_FIELDS, f"{path}plant.payload")
        try:
            return ArmKind.build({**options, "urdf": xml})
        except ValueError as err:
            raise ValueError(f"{path}plant.{err}") from None

    @staticmethod
    def build(config: dict) -> Manipulator:
        options = dict(config)
        payload = options.pop("payload", None)
        return Manipulator(options.pop("urdf"), payload=None if payload is None else Payload(**payload), **options)
