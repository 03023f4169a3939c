"""The P-R-R planar parallel manipulator as a plant (book Ch.7): one closed chain, three agents.

The mechanism, its geometry in `sync_control.core.parallel`, is one rigid-body system. Pinocchio
models it as a tree, its loop cut at chains 2 and 3: chain 1 is slider - link - platform, chains 2
and 3 slider - link. The tree coordinates are q_t = [rho_1, theta_1, psi_1, rho_2, theta_2, rho_3,
theta_3]: slider travel (m), link angle to the X axis (rad), platform angle to link 1 (rad). The two
cut joints are the loop-closure constraints g(q_t) = 0, the end of link i = 2, 3 at the platform's
point C_i in x and y, with Jacobian G = [G_a, G_p]: the columns of the sliders and of the four
passive coordinates.

The dynamics are exact in the sliders' coordinates rho, by the natural orthogonal complement the
book's (7.2) is derived with. rho fixes the pose by forward kinematics (Newton, assembly mode held)
and so q_t; the tree's velocities and accelerations are q_t' = S rho' and q_t'' = S rho'' + s_0 with

    S = [I; -G_p^-1 G_a] (rows in q_t order),   s_0 = [0; -G_p^-1 gamma],   gamma = G' q_t',

gamma from Pinocchio's classical frame accelerations at zero q_t''. With the tree's M(q_t) from
crba and b(q_t, q_t') from nonLinearEffects, without gravity since the mechanism lies in a
horizontal plane, the constraint forces drop out of S^T(M q_t'' + b) = S^T (forces). Each slider's
drive adds its own terms, those of the `axis` model with the carriage mass in the tree:

    (H_d + S^T M S / f) rho'' = sat(tau + d) - C_d rho' - F_c tanh(k rho' / v_s) - S^T (M s_0 + b) / f,

in drive current (A) per agent: f = K_t 2 pi / lead (N per A), k = 2 pi / lead (motor rad per m),
H_d the rotor's and screw's inertia reflected to the carriage (A s^2/m), C_d and F_c the drive's
viscous and Coulomb friction. The controllers' model (7.2) is the diagonal H_i rho_i'' + C_i rho_i'
= tau_i: the off-diagonal S^T M S / f, the chains pushing one another through the platform, is
real model error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from sync_control.core.fields import REQUIRED, Field, Fields, read_fields
from sync_control.core.parallel import PRRGeometry, resolve_geometry, solve3

from .axis import AXIS_FIELDS, AxisParameters
from .base import register_plant_kind

# Planar: every body moves in the XY plane and turns about Z, which gravity along -Z does no work on.
_PLANAR_GRAVITY = np.zeros(3)


def _body(meaning: str, unit: str) -> Field:
    """A mass or an inertia of a moving body: (0, 1000], a sanity bound far above the bench's."""
    return Field(meaning, "number", unit, 0.0, 1e3, open_low=True, default=REQUIRED)


MASS_FIELDS: Fields = {
    "slider_kg": _body("slider mass: the carriage with its joint housing", "kg"),
    "link_kg": _body("link mass", "kg"),
    "link_inertia_kgm2": _body("link inertia about Z through its centre", "kg m^2"),
    "platform_kg": _body("platform mass", "kg"),
    "platform_inertia_kgm2": _body("platform inertia about Z through its centre", "kg m^2"),
}
MECHANISM_PLANT_FIELDS: Fields = {
    "geometry": Field(
        "the guides, links and platform: a preset name (ch7_prr) or a mapping {chains}", default=REQUIRED
    ),
    "drive": Field(
        "every slider's drive: the axis kind's fields, with position_unit carriage_m and load_mass_kg 0",
        "mapping",
        default=REQUIRED,
    ),
    "masses": Field("the moving bodies (a mapping, below)", "mapping", default=REQUIRED),
}


@dataclass(frozen=True)
class MechanismMasses:
    """The moving bodies besides the drives (`MASS_FIELDS`): kg, and kg m^2 about Z through each centre.

    A value outside its range is a ValueError naming MechanismMasses.<field>.
    """

    slider_kg: float
    link_kg: float
    link_inertia_kgm2: float
    platform_kg: float
    platform_inertia_kgm2: float

    def __post_init__(self) -> None:
        for name, value in read_fields(asdict(self), MASS_FIELDS, "MechanismMasses").items():
            object.__setattr__(self, name, value)


def ch7_drive() -> AxisParameters:
    """One slider's drive like the book's: an Aerotech BM200 motor on a THK KR3306 ball screw, 6 mm lead.

    A BA20 amplifier in current mode drives it (README "Chapter 7"). Rotor 6.0e-5 kg m^2 and K_t
    0.2 N m/A, a 1.2 N m-class 2-inch servo; screw 10 mm x 0.4 m steel, 3.1e-6 kg m^2; viscous
    2e-5 N m s/rad; Coulomb 0.02 N m from seals and nut preload; current limit 10 A, the
    amplifier's peak. The carriage is in the mechanism's masses: load_mass_kg = 0.
    """
    return AxisParameters(
        rotor_inertia_kgm2=6.0e-5,
        load_mass_kg=0.0,
        screw_lead_m=0.006,
        screw_inertia_kgm2=math.pi * 7850.0 * 0.4 * 0.010**4 / 32.0,
        torque_constant_Nm_per_A=0.2,
        viscous_Nms_per_rad=2.0e-5,
        coulomb_Nm=0.02,
        coulomb_velocity_rad_s=0.1,
        current_limit_A=10.0,
        position_unit="carriage_m",
    )


def ch7_masses() -> MechanismMasses:
    """Moving bodies like the book's Ch.7 bench's: 0.6 kg sliders, 0.1 kg links and a 0.3 kg platform.

    A KR33 carriage with the joint housing, 0.6 kg; aluminium links of 180 x 20 x 10 mm, 0.1 kg,
    m l^2 / 12; a 6 mm aluminium plate of 100 mm across with three joints, 0.3 kg, m r^2 / 2 with
    r = 45 mm.
    """
    return MechanismMasses(
        slider_kg=0.6,
        link_kg=0.1,
        link_inertia_kgm2=0.1 * 0.18**2 / 12.0,
        platform_kg=0.3,
        platform_inertia_kgm2=0.3 * 0.045**2 / 2.0,
    )


MECHANISM_PRESETS = {
    "ch7_prr": lambda: {"geometry": "ch7_prr", "drive": asdict(ch7_drive()), "masses": asdict(ch7_masses())}
}


class PRRMechanism:
    """The closed chain's dynamics in the sliders' coordinates, as the module docstring derives them.

    Not thread-safe: it keeps the last pose, the start of the next forward kinematics.
    """

    def __init__(self, geometry: PRRGeometry, drive: AxisParameters, masses: MechanismMasses, start_pose=None):
        self.geometry, self.drive, self.masses = geometry, drive, masses
        self.model = self._tree()
        self.data = self.model.createData()
        self._frames = [
            (self.model.getFrameId(f"link_{i}_end"), self.model.getFrameId(f"platform_c{i}")) for i in (2, 3)
        ]
        self.active = [0, 3, 5]  # rho_1..3 in q_t
        self.passive = [1, 2, 4, 6]
        self._s = np.zeros((7, 3))
        self._s[self.active, [0, 1, 2]] = 1.0
        self._zero = np.zeros(7)
        self._lower = np.tril_indices(7, -1)
        self.force_per_effort = drive.torque_constant_Nm_per_A / drive.screw_ratio_m_per_rad  # N per A
        self.h_drive = drive.H  # A s^2/m (load_mass_kg = 0: rotor and screw)
        self.c_drive, self.f_c = drive.C, drive.F_c
        self.inv_v_s = drive.motor_rad_per_unit / drive.coulomb_velocity_rad_s
        self.limit = drive.current_limit_A
        self.pose = np.array([0.0325, 0.0375, math.radians(43.3)] if start_pose is None else start_pose, dtype=float)

    def _tree(self) -> pin.Model:
        model = pin.Model()
        model.gravity.linear = _PLANAR_GRAVITY
        m = self.masses
        for i, chain in enumerate(self.geometry.chains, start=1):
            axis = np.array([*chain.u, 0.0])
            slider = model.addJoint(
                0,
                pin.JointModelPrismaticUnaligned(axis),
                pin.SE3(np.eye(3), np.array([*chain.home, 0.0])),
                f"slider_{i}",
            )
            model.appendBodyToJoint(
                slider, pin.Inertia(m.slider_kg, np.zeros(3), np.diag([1e-6, 1e-6, 1e-6])), pin.SE3.Identity()
            )
            link = model.addJoint(slider, pin.JointModelRZ(), pin.SE3.Identity(), f"link_{i}")
            rod = np.diag([1e-9, m.link_inertia_kgm2, m.link_inertia_kgm2])
            model.appendBodyToJoint(
                link, pin.Inertia(m.link_kg, np.array([chain.link_m / 2, 0.0, 0.0]), rod), pin.SE3.Identity()
            )
            end = pin.SE3(np.eye(3), np.array([chain.link_m, 0.0, 0.0]))
            if i == 1:
                # The platform frame: origin C_1, turned by phi from the world (theta_1 + psi_1 = phi).
                platform = model.addJoint(link, pin.JointModelRZ(), end, "platform")
                b1 = np.array(chain.attach)
                centre = np.array([-b1[0], -b1[1], 0.0])  # the platform's centre seen from C_1, at phi = 0
                disc = np.diag([1e-9, 1e-9, m.platform_inertia_kgm2])
                model.appendBodyToJoint(platform, pin.Inertia(m.platform_kg, centre, disc), pin.SE3.Identity())
                for k in (2, 3):
                    bk = np.array(self.geometry.chains[k - 1].attach)
                    model.addFrame(
                        pin.Frame(
                            f"platform_c{k}",
                            platform,
                            0,
                            pin.SE3(np.eye(3), np.array([*(bk - b1), 0.0])),
                            pin.FrameType.OP_FRAME,
                        )
                    )
            else:
                model.addFrame(pin.Frame(f"link_{i}_end", link, 0, end, pin.FrameType.OP_FRAME))
        return model

    def tree_configuration(self, rho) -> np.ndarray:
        """q_t of slider positions rho (m), the pose by forward kinematics from the last one."""
        self.pose = pose = self.geometry.forward(rho, self.pose)
        links = self.geometry.attachments(pose) - self.geometry.sliders(rho)
        theta = np.arctan2(links[:, 1], links[:, 0])
        psi = pose[2] - theta[0]
        return np.array([rho[0], theta[0], psi, rho[1], theta[1], rho[2], theta[2]])

    def _constraint_jacobian(self, q_t) -> np.ndarray:
        """G (4 x 7): d(link end - platform point)/dq_t in x, y, for chains 2 and 3 (after forward kinematics)."""
        rows = []
        for link_end, platform_point in self._frames:
            j = pin.getFrameJacobian(self.model, self.data, link_end, pin.LOCAL_WORLD_ALIGNED) - pin.getFrameJacobian(
                self.model, self.data, platform_point, pin.LOCAL_WORLD_ALIGNED
            )
            rows.append(j[:2])
        return np.vstack(rows)

    def constraint_residual(self, q_t, v_t) -> tuple[float, float]:
        """(max |g(q_t)| in m, max |G q_t'| in m/s): how far the tree is from closing its loops."""
        pin.forwardKinematics(self.model, self.data, q_t, v_t)
        pin.updateFramePlacements(self.model, self.data)
        pin.computeJointJacobians(self.model, self.data, q_t)
        gap = max(
            float(np.max(np.abs(self.data.oMf[a].translation[:2] - self.data.oMf[b].translation[:2])))
            for a, b in self._frames
        )
        return gap, float(np.max(np.abs(self._constraint_jacobian(q_t) @ v_t)))

    def _terms(self, rho, rho_dot):
        """q_t, S, s_0 and the tree's M, b at (rho, rho')."""
        q_t = self.tree_configuration(rho)
        pin.computeJointJacobians(self.model, self.data, q_t)
        pin.updateFramePlacements(self.model, self.data)
        g = self._constraint_jacobian(q_t)
        g_p_inv = np.linalg.inv(g[:, self.passive])  # twice used: S, then s_0 at S's velocities
        s = self._s.copy()
        s[self.passive] = -g_p_inv @ g[:, self.active]
        v_t = s @ rho_dot
        pin.forwardKinematics(self.model, self.data, q_t, v_t, self._zero)
        gamma = np.concatenate(
            [
                (
                    pin.getFrameClassicalAcceleration(self.model, self.data, a, pin.LOCAL_WORLD_ALIGNED).linear
                    - pin.getFrameClassicalAcceleration(self.model, self.data, b, pin.LOCAL_WORLD_ALIGNED).linear
                )[:2]
                for a, b in self._frames
            ]
        )
        s0 = np.zeros(7)
        s0[self.passive] = -g_p_inv @ gamma
        mass = pin.crba(self.model, self.data, q_t)  # its upper triangle
        mass[self._lower] = mass.T[self._lower]
        bias = pin.nonLinearEffects(self.model, self.data, q_t, v_t)
        return q_t, v_t, s, s0, mass, bias

    def _slider_inertia(self, s, mass) -> np.ndarray:
        """H_d I + S^T M S / f (3 x 3, A s^2/m): the sliders' inertia in effort units."""
        return self.h_drive * np.eye(3) + s.T @ mass @ s / self.force_per_effort

    def inertia(self, rho) -> np.ndarray:
        """The sliders' inertia at rho (`_slider_inertia`)."""
        _, _, s, _, mass, _ = self._terms(np.asarray(rho, dtype=float), np.zeros(3))
        return self._slider_inertia(s, mass)

    def kinetic_energy(self, rho, rho_dot) -> float:
        """The mechanism's and the drives' kinetic energy (J)."""
        q_t, v_t, *_ = self._terms(np.asarray(rho, dtype=float), np.asarray(rho_dot, dtype=float))
        tree = pin.computeKineticEnergy(self.model, self.data, q_t, v_t)
        return float(tree + 0.5 * self.h_drive * self.force_per_effort * np.dot(rho_dot, rho_dot))

    def acceleration(self, rho, rho_dot, u) -> np.ndarray:
        """rho'' of the module docstring's equation, the delivered effort u held.

        Parameters
        ----------
        rho, rho_dot : numpy.ndarray
            The sliders' positions (m) and velocities (m/s), (3,) in chain order.
        u : numpy.ndarray
            The delivered effort sat(tau + d) per chain (A), (3,).

        Returns
        -------
        numpy.ndarray
            rho'' (m/s^2), (3,).

        Raises
        ------
        ValueError
            Where the chain cannot close: no pose by forward kinematics, or a singular G_p.
        """
        _, _, s, s0, mass, bias = self._terms(rho, rho_dot)
        h = self._slider_inertia(s, mass)
        friction = self.c_drive * rho_dot + self.f_c * np.tanh(rho_dot * self.inv_v_s)
        return np.array(solve3(h.tolist(), (u - friction - s.T @ (mass @ s0 + bias) / self.force_per_effort).tolist()))

    def acceleration_jacobian(self, rho, rho_dot, u):
        """(d rho''/d rho, d rho''/d rho', d rho''/d u) by central differences, the drive unsaturated.

        The forward kinematics inside has no closed form to differentiate. The steps, 1e-7 m,
        1e-5 m/s and 1e-4 A, keep truncation and rounding errors below 1e-6 of the entries. The
        pose is restored afterwards.

        Parameters
        ----------
        rho, rho_dot, u
            As for `acceleration`.

        Returns
        -------
        tuple of numpy.ndarray
            The three Jacobians, 3 x 3 each in chain order.
        """
        point = [np.array(x, dtype=float) for x in (rho, rho_dot, u)]
        pose = self.pose.copy()
        out = []
        for which, h in ((0, 1e-7), (1, 1e-5), (2, 1e-4)):
            columns = []
            for j in range(3):
                plus, minus = [x.copy() for x in point], [x.copy() for x in point]
                plus[which][j] += h
                minus[which][j] -= h
                self.pose = pose.copy()
                a_plus = self.acceleration(*plus)
                self.pose = pose.copy()
                columns.append((a_plus - self.acceleration(*minus)) / (2.0 * h))
            out.append(np.column_stack(columns))
        self.pose = pose
        return tuple(out)


def mechanism_of(config: Mapping, where: str) -> tuple[PRRGeometry, AxisParameters, MechanismMasses]:
    """The parts of a plant's `mechanism` mapping {geometry, drive, masses}; ValueError naming `where`."""
    parts = read_fields(config, MECHANISM_PLANT_FIELDS, where, owner="a P-R-R mechanism")
    geometry = resolve_geometry(parts["geometry"], f"{where}.geometry")
    drive = AxisParameters(**read_fields(parts["drive"], AXIS_FIELDS, f"{where}.drive", owner="a slider's drive"))
    # Not ranges but the model's premises: the carriage is a body of the tree, the plane horizontal.
    if drive.position_unit != "carriage_m" or drive.load_mass_kg != 0.0 or drive.gravity_load_kg != 0.0:
        raise ValueError(
            f"{where}.drive: need position_unit carriage_m and load_mass_kg = gravity_load_kg = 0 "
            f"(the carriage is in masses.slider_kg, the plane is horizontal)"
        )
    return geometry, drive, MechanismMasses(**read_fields(parts["masses"], MASS_FIELDS, f"{where}.masses"))


class PRRChain:
    """One agent of a P-R-R manipulator: the slider of chain `chain` (1..3), q = [rho_i] in m, effort in A.

    Its dynamics are the mechanism's (`PRRBatch`): alone it has none, so it offers no `acceleration`
    and none of the start check's methods; `PlantSet` asks the batch.
    """

    n_dof = 1
    n_effort = 1
    unit = "m"
    robot_description = None

    def __init__(self, mechanism: Mapping, chain: int):
        self.mechanism_config, self.chain = dict(mechanism), chain
        self.geometry, self.drive, self.masses = mechanism_of(mechanism, "plant.mechanism")
        self.effort_limit = (self.drive.current_limit_A,)

    def config(self) -> dict:
        """The plant fields {mechanism, chain}: what `PRRKind.build` takes back."""
        return {"mechanism": self.mechanism_config, "chain": self.chain}

    def joint_names(self, index: int) -> list[str]:
        """JointState names of agent `index` (1-based): agent_<index>_slider_<chain>."""
        return [f"agent_{index}_slider_{self.chain}"]

    effort_names = joint_names

    def applied_effort(self, tau, disturbance=0.0) -> float:
        """sat(tau + d) in A (interface: `MotionAxis.applied_effort`)."""
        u = float(np.asarray(tau).reshape(-1)[0]) + float(np.asarray(disturbance).reshape(-1)[0])
        return min(max(u, -self.drive.current_limit_A), self.drive.current_limit_A)

    def encoder_scale(self) -> dict[str, tuple[float]]:
        """Motor revolutions per m (1 / lead) for the motor's encoder, 1 for a linear scale."""
        return {"counts_per_rev": (1.0 / self.drive.screw_lead_m,), "counts_per_m": (1.0,)}

    @staticmethod
    def batch(models: list[PRRChain]) -> PRRBatch:
        """The three chains `models` as one mechanism (`PRRBatch`)."""
        return PRRBatch(models)


class PRRBatch:
    """The three chains of one mechanism integrated together: rows are agents, coupled through the platform.

    A `coupled` batch (interface: `AxisBatch`): `PlantSet.linearize` linearizes it whole and keeps
    each agent's block, and `PlantSet` asks it for the agents' inertia and bounds.
    """

    n_dof = 1
    n_effort = 1
    coupled = True

    def __init__(self, models: list[PRRChain]):
        order = [m.chain for m in models]
        if sorted(order) != [1, 2, 3] or any(m.mechanism_config != models[0].mechanism_config for m in models):
            raise ValueError(
                "a P-R-R manipulator needs exactly three agents of kind prr, chains 1, 2 and 3 of one mechanism"
            )
        self.rows = [c - 1 for c in order]  # row j holds chain order[j]
        m0 = models[0]
        self.mechanism = PRRMechanism(m0.geometry, m0.drive, m0.masses)
        self.limit = m0.drive.current_limit_A
        self.failure: str | None = None

    def _chains(self, x: np.ndarray) -> np.ndarray:
        """A per-row (m, 1) array as per-chain (3,)."""
        out = np.empty(3)
        out[self.rows] = np.asarray(x, dtype=float).reshape(-1)
        return out

    def _rows(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x)[self.rows].reshape(3, 1)

    def applied_effort(self, tau: np.ndarray, disturbance) -> np.ndarray:
        """sat(tau + d) per row in A (interface: `AxisBatch.applied_effort`)."""
        return np.clip(np.add(tau, disturbance, dtype=float), -self.limit, self.limit)

    def acceleration(self, u: np.ndarray):
        """The mechanism's a(t, q, v) for a period with u held (interface: `AxisBatch.acceleration`).

        Where the sliders stand where the chain cannot close, driven past a singularity, the
        acceleration is NaN and `failure` says why: the state stops being finite and the run ends,
        naming it.
        """
        applied = self._chains(u)

        def accel(t, q, v):
            try:
                return self._rows(self.mechanism.acceleration(self._chains(q), self._chains(v), applied))
            except ValueError as err:
                self.failure = self.failure or f"the P-R-R mechanism cannot move on: {err}"
                return np.full((3, 1), np.nan)

        return accel

    def jacobian(self, q, v, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The acceleration's Jacobians (a_q, a_v, a_u) at rows q, v, u, in row order (3 x 3 each)."""
        a_q, a_v, a_u = self.mechanism.acceleration_jacobian(self._chains(q), self._chains(v), self._chains(u))
        r = self.rows
        return a_q[np.ix_(r, r)], a_v[np.ix_(r, r)], a_u[np.ix_(r, r)]

    def inertia(self, q) -> np.ndarray:
        """The sliders' inertia at rows q (3 x 3 in row order, A s^2/m)."""
        h = self.mechanism.inertia(self._chains(q))
        return h[np.ix_(self.rows, self.rows)]

    def bounds(self, paths: list[np.ndarray]) -> list[dict]:
        """Per row, its bounds over the rows' paths (`PlantSet.bounds`).

        The range of its diagonal inertia, its viscous coefficient, and the terms the diagonal model
        (7.2) leaves out, the chains' coupling among them.
        """
        samples = np.column_stack([np.asarray(p, dtype=float).reshape(-1) for p in paths])
        start = self.mechanism.pose.copy()
        diagonal, coupling = [], 0.0
        for q in samples:
            h = self.inertia(q)
            diagonal.append(np.diag(h))
            off = np.abs(h - np.diag(np.diag(h))).max(axis=1) / np.diag(h)
            coupling = max(coupling, float(off.max()))
        self.mechanism.pose = start
        diagonal = np.array(diagonal)
        d = self.mechanism.drive
        outside = {
            "coupling": f"the chains' inertial coupling through the platform: off-diagonal inertia up to "
            f"{coupling:.2%} of the diagonal, and the velocity terms S^T (M s_0 + b); the check "
            f"linearizes each slider with the others held",
            "coulomb": f"Coulomb friction F_c = {d.F_c:.3g} A",
            "limit": f"drive limit {d.current_limit_A:g} A",
        }
        return [
            {
                "inertia_min": (float(diagonal[:, j].min()),),
                "inertia_max": (float(diagonal[:, j].max()),),
                "viscous_min": (d.C,),
                "viscous_max": (d.C,),
                "outside": outside,
            }
            for j in range(3)
        ]


@register_plant_kind
class PRRKind:
    """`kind: prr`: `plant` is {mechanism, chain: 1..3}; the three agents of a run are its three chains.

    mechanism is a preset name (ch7_prr) or a mapping {geometry, drive, masses}.
    """

    name = "prr"
    presets = MECHANISM_PRESETS
    fields: Fields = {
        "mechanism": Field(
            "the manipulator: a preset name (ch7_prr) or a mapping {geometry, drive, masses}", default=REQUIRED
        ),
        "chain": Field("which chain's slider this agent drives", "integer", "", 1, 3, default=REQUIRED),
    }

    @classmethod
    def parts(cls) -> dict[str, Fields]:
        """The format's sections of the mechanism mapping and of its masses."""
        return {"plant.mechanism": MECHANISM_PLANT_FIELDS, "plant.mechanism.masses": MASS_FIELDS}

    @staticmethod
    def resolve(plant, path: str) -> PRRChain:
        if not isinstance(plant, dict):
            raise ValueError(f"{path}plant: need a mapping {{mechanism, chain}} for kind prr, got {plant!r}")
        values = read_fields(plant, PRRKind.fields, f"{path}plant", owner="kind prr")
        mechanism, chain = values["mechanism"], values["chain"]
        if isinstance(mechanism, str):
            if mechanism not in MECHANISM_PRESETS:
                raise ValueError(
                    f"{path}plant.mechanism: unknown preset {mechanism!r}; presets: {', '.join(MECHANISM_PRESETS)}"
                )
            mechanism = MECHANISM_PRESETS[mechanism]()
        if not isinstance(mechanism, dict):
            raise ValueError(
                f"{path}plant.mechanism: a preset name ({', '.join(MECHANISM_PRESETS)}) or a mapping "
                f"{{geometry, drive, masses}}, got {mechanism!r}"
            )
        try:
            return PRRChain(mechanism, chain)
        except ValueError as err:
            raise ValueError(f"{path}{err}") from None

    @staticmethod
    def build(config: dict) -> PRRChain:
        return PRRChain(config["mechanism"], config["chain"])
