"""Wheeled mobile robots in the plane: the book's Ch.8 plant (8.1) and its wheels (Appendix).

State q = [x, y, theta] (m, m, rad; theta counter-clockwise from the x axis), v = [x', y', theta'].
Two models share mass M and yaw inertia I about the centre of mass, which the book puts at the
geometric centre (on the wheel axle), so there are no Coriolis terms:

- `point_mass` (8.1): M [x'', y''] = tau_q, I theta'' = tau_theta, effort [tau_x, tau_y, tau_theta]
  (N, N, N m). The model Theorem 8.1 is proved for.
- `diff_drive` (Appendix (8.44)-(8.48)): two wheels of radius r, R apart from the centre (half the
  wheel separation), effort the wheel torques [tau_l, tau_r] (N m). They give a force
  F = (tau_l + tau_r) / r along the heading and a yaw torque tau_theta = R (tau_r - tau_l) / r. The
  wheels do not slip sideways, so the lateral velocity -x' sin theta + y' cos theta stays 0 and
  only the component of a planar force along the heading is realized (8.44).

Sign: the book's printed (8.44) B = (1/r) [cos, cos; sin, sin; R, -R] gives tau_theta =
R (tau_l - tau_r) / r, clockwise positive. Here yaw is counter-clockwise positive like theta, so a
faster right wheel turns the robot left.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from sync_control.core.fields import REQUIRED, Field, Fields, read_fields

from .base import register_plant_kind

MASS_LIMIT_KG = 1e4  # a sanity bound against unit slips (grams for kilograms), not a physical one
SMALLEST = 1e-9  # of a mass, inertia or length: so that its inverse (diag(1/M, 1/M, 1/I)) is finite
LATERAL_TOLERANCE_M_S = 1e-9

MOBILE_MODELS: dict[str, type] = {}
"""The scenario's `model` values and their classes (filled below the classes)."""


class MobileRobot:
    """What both models share: the state, M and I, the drive limit, the checks' view of the plant.

    A model is built from its checked `FIELDS`, which `build_mobile` reads.
    """

    n_dof = 3
    unit = "m"
    robot_description = None
    MODEL = ""  # the scenario's `model` value
    FIELDS: Fields = {
        "model": Field(
            "point_mass: the book's (8.1); diff_drive: two wheels, no sideways slip",
            "choice",
            choices=MOBILE_MODELS,
            default=REQUIRED,
        ),
        "mass_kg": Field("mass M", "number", "kg", SMALLEST, MASS_LIMIT_KG, default=REQUIRED),
        "yaw_inertia_kgm2": Field("yaw inertia I about the centre", "number", "kg m^2", SMALLEST, default=REQUIRED),
        "effort_limit": Field(
            "drive limit per actuator, in its effort units",
            "numbers",
            "",
            0.0,
            math.inf,
            open_low=True,
            default=math.inf,
            size="actuator",
            one_for_all=True,
        ),
    }
    EFFORT_UNITS = ""

    def __init__(self, config: Mapping):
        self.mass_kg = config["mass_kg"]
        self.yaw_inertia_kgm2 = config["yaw_inertia_kgm2"]
        self.limit = config["effort_limit"]
        self.effort_limit = tuple(self.limit.tolist())
        # Hot-path constants: the saturation costs nothing when there is none.
        self._limited = bool(np.any(np.isfinite(self.limit)))
        self._neg_limit = -self.limit

    def config(self) -> dict:
        """The canonical plant fields (every default explicit): what `MobileKind.build` takes back."""
        return {
            "model": self.MODEL,
            "mass_kg": self.mass_kg,
            "yaw_inertia_kgm2": self.yaw_inertia_kgm2,
            "effort_limit": list(self.effort_limit),
        }

    @staticmethod
    def joint_names(index: int) -> list[str]:
        """JointState names of agent `index` (1-based): agent_<index>_x, _y and _theta."""
        return [f"agent_{index}_x", f"agent_{index}_y", f"agent_{index}_theta"]

    def applied_effort(self, tau, disturbance=0.0) -> np.ndarray:
        """sat(tau + d) per actuator, a new array of n_effort (interface: `MotionAxis.applied_effort`)."""
        u = np.add(tau, disturbance, dtype=float)
        if self._limited:
            np.minimum(u, self.limit, out=u)
            np.maximum(u, self._neg_limit, out=u)
        return u

    def inertia(self, q) -> np.ndarray:
        """diag(M, M, I) of (8.1), whatever the pose."""
        return np.diag([self.mass_kg, self.mass_kg, self.yaw_inertia_kgm2])

    def bounds(self, q_path) -> dict:
        """The robot's bounds over a path (`PlantSet.bounds`): constant M, M, I and no viscous term.

        `outside` names what (8.1) M q'' = tau_q, I theta'' = tau_theta leaves out: a finite drive
        limit, and for diff_drive the wheels' constraint.
        """
        inertia = (self.mass_kg, self.mass_kg, self.yaw_inertia_kgm2)
        outside = self._outside()
        if self._limited:
            outside["limit"] = f"effort limit {list(self.effort_limit)} ({self.EFFORT_UNITS})"
        return {
            "inertia_min": inertia,
            "inertia_max": inertia,
            "viscous_min": (0.0,) * 3,
            "viscous_max": (0.0,) * 3,
            "outside": outside,
        }

    def _outside(self) -> dict:
        return {}

    def true_parameters(self, regressor) -> np.ndarray:
        """The robot's theta (`PlantSet.true_parameters`): [M] of (8.1) in the translation_mass regressor."""
        if regressor.name != "translation_mass":
            raise ValueError(f"a mobile robot has no parameters in the {regressor.name} regressor")
        return np.array([self.mass_kg])


class PointMassRobot(MobileRobot):
    """(8.1) as it stands: a planar force and a yaw torque act directly on the body."""

    MODEL = "point_mass"
    n_effort = 3
    EFFORT_UNITS = "N, N, N m"
    FIELDS: Fields = {
        **MobileRobot.FIELDS,
        "effort_limit": replace(MobileRobot.FIELDS["effort_limit"], unit=EFFORT_UNITS),
    }

    def __init__(self, config):
        super().__init__(config)
        self._inv_inertia = 1.0 / np.array([self.mass_kg, self.mass_kg, self.yaw_inertia_kgm2])

    @staticmethod
    def effort_names(index: int) -> list[str]:
        """Actuator names of agent `index` (1-based): agent_<index>_force_x, _force_y, _torque_theta."""
        return [f"agent_{index}_force_x", f"agent_{index}_force_y", f"agent_{index}_torque_theta"]

    def acceleration(self, t: float, q, v, tau, disturbance=0.0) -> np.ndarray:
        """[x'', y'', theta''] = sat(tau + d) / [M, M, I], a new array (interface: `MotionAxis.acceleration`).

        t, q and v are unused: (8.1) is time-invariant and has no state terms.
        """
        u = self.applied_effort(tau, disturbance)
        u *= self._inv_inertia
        return u

    @staticmethod
    def batch(models: list[PointMassRobot]) -> PointMassBatch:
        """The robots `models` stacked, for `PlantSet` to integrate in one call (`PointMassBatch`)."""
        return PointMassBatch(models)

    def acceleration_jacobian(self, t: float, q, v, tau, disturbance=0.0):
        """0, 0 and diag(1/M, 1/M, 1/I), drive unsaturated (interface: `MotionAxis.acceleration_jacobian`)."""
        return np.zeros((3, 3)), np.zeros((3, 3)), np.diag(self._inv_inertia)


class DiffDriveRobot(MobileRobot):
    """The Appendix's two-wheel robot: wheel torques [tau_l, tau_r], no lateral slip, signs as the module says."""

    MODEL = "diff_drive"
    n_effort = 2
    EFFORT_UNITS = "N m per wheel"
    FIELDS: Fields = {
        **MobileRobot.FIELDS,
        "effort_limit": replace(MobileRobot.FIELDS["effort_limit"], unit=EFFORT_UNITS),
        "wheel_radius_m": Field("wheel radius r", "number", "m", SMALLEST, default=REQUIRED),
        "half_track_m": Field("half the wheel separation R", "number", "m", SMALLEST, default=REQUIRED),
    }

    def __init__(self, config: Mapping):
        super().__init__(config)
        self.wheel_radius_m = config["wheel_radius_m"]
        self.half_track_m = config["half_track_m"]
        r, big_r = self.wheel_radius_m, self.half_track_m
        # s' = (tau_l + tau_r) / (r M), theta'' = R (tau_r - tau_l) / (r I)
        self._force_gain = 1.0 / (r * self.mass_kg)
        self._yaw_gain = big_r / (r * self.yaw_inertia_kgm2)

    def config(self) -> dict:
        return {**super().config(), "wheel_radius_m": self.wheel_radius_m, "half_track_m": self.half_track_m}

    @staticmethod
    def effort_names(index: int) -> list[str]:
        """Actuator names of agent `index` (1-based): agent_<index>_wheel_left and _wheel_right."""
        return [f"agent_{index}_wheel_left", f"agent_{index}_wheel_right"]

    def _outside(self) -> dict:
        return {"nonholonomic": "only the force along the heading is realized (8.44)"}

    def check_initial(self, q0, v0, path: str) -> None:
        """Refuse a start velocity that slides sideways: the wheels' constraint holds from t = 0."""
        lateral = -v0[0] * math.sin(q0[2]) + v0[1] * math.cos(q0[2])
        if abs(lateral) > LATERAL_TOLERANCE_M_S:
            raise ValueError(
                f"{path}v: lateral velocity -x' sin(theta) + y' cos(theta) = {lateral:.6g} m/s; "
                f"a diff_drive robot cannot slide sideways (|.| must be <= {LATERAL_TOLERANCE_M_S:g})"
            )

    def acceleration(self, t: float, q, v, tau, disturbance=0.0) -> np.ndarray:
        """[x'', y'', theta''] of the rolling robot, a new array (interface: `MotionAxis.acceleration`).

        With forward speed s = x' cos theta + y' sin theta: s' = F / M, x'' = s' cos theta -
        s theta' sin theta, y'' = s' sin theta + s theta' cos theta, theta'' = tau_theta / I. These
        keep d/dt(-x' sin theta + y' cos theta) = 0 exactly, so the lateral velocity stays at its
        start value 0 up to the integrator's error. t is unused.
        """
        left, right = self.applied_effort(tau, disturbance).tolist()
        theta = float(q[2])
        cos, sin = math.cos(theta), math.sin(theta)
        vx, vy, omega = float(v[0]), float(v[1]), float(v[2])
        speed = vx * cos + vy * sin
        speed_dot = (left + right) * self._force_gain
        turn = speed * omega  # centripetal acceleration, normal to the heading
        out = np.empty(3)
        out[0] = speed_dot * cos - turn * sin
        out[1] = speed_dot * sin + turn * cos
        out[2] = (right - left) * self._yaw_gain
        return out

    @staticmethod
    def batch(models: list[DiffDriveRobot]) -> DiffDriveBatch:
        """The robots `models` stacked, for `PlantSet` to integrate in one call (`DiffDriveBatch`)."""
        return DiffDriveBatch(models)

    def acceleration_jacobian(self, t: float, q, v, tau, disturbance=0.0):
        """3 x 3, 3 x 3 and 3 x 2 at (q, v), drive unsaturated (interface: `MotionAxis.acceleration_jacobian`).

        With c, s_ = cos theta, sin theta, s the forward and l = -x' s_ + y' c the lateral speed,
        ds/dtheta = l: only theta enters through q, and the velocity enters through s omega.
        """
        u = np.add(tau, disturbance, dtype=float)
        theta = float(q[2])
        c, s_ = math.cos(theta), math.sin(theta)
        vx, vy, omega = float(v[0]), float(v[1]), float(v[2])
        speed, lateral = vx * c + vy * s_, -vx * s_ + vy * c
        speed_dot = float(u[0] + u[1]) * self._force_gain
        a_q = np.zeros((3, 3))
        a_q[0, 2] = -speed_dot * s_ - (lateral * s_ + speed * c) * omega
        a_q[1, 2] = speed_dot * c + (lateral * c - speed * s_) * omega
        a_v = np.array(
            [
                [-c * s_ * omega, -s_ * s_ * omega, -speed * s_],
                [c * c * omega, s_ * c * omega, speed * c],
                [0.0, 0.0, 0.0],
            ]
        )
        g = self._force_gain
        a_u = np.array([[c * g, c * g], [s_ * g, s_ * g], [-self._yaw_gain, self._yaw_gain]])
        return a_q, a_v, a_u


class MobileBatch:
    """m robots of one model at once: its `acceleration`'s arithmetic on stacked states (interface: `AxisBatch`).

    Row j of every array is robot j: the state q, v is (m, 3), [x, y, theta] in m, m, rad, and per
    s; the efforts tau, d and the applied effort u are (m, n_effort). Every operation is the single
    robot's, elementwise and in its order, so each row equals that robot integrated alone, bit for
    bit on x86-64.
    """

    n_dof = 3

    def __init__(self, models: list[MobileRobot]):
        self.n_effort = models[0].n_effort
        self._limit = np.array([m.limit for m in models])
        self._neg_limit = -self._limit
        # An unlimited robot's rows clip at +-inf, which leaves them as they are.
        self._limited = any(m._limited for m in models)

    def applied_effort(self, tau: np.ndarray, disturbance) -> np.ndarray:
        """sat(tau + d) per row, a new (m, n_effort) array (interface: `AxisBatch.applied_effort`)."""
        u = np.add(tau, disturbance, dtype=float)
        if self._limited:
            np.minimum(u, self._limit, out=u)
            np.maximum(u, self._neg_limit, out=u)
        return u


class PointMassBatch(MobileBatch):
    """m `PointMassRobot`s: [x'', y'', theta''] = u / [M, M, I] per row."""

    def __init__(self, models: list[PointMassRobot]):
        super().__init__(models)
        self._inv_inertia = np.array([m._inv_inertia for m in models])

    def acceleration(self, u: np.ndarray):
        """a(t, q, v) = u / [M, M, I] for a period with u held (interface: `AxisBatch.acceleration`).

        u is (m, 3) in N, N, N m; the acceleration is constant, as (8.1) has no state terms.
        """
        acc = u * self._inv_inertia
        # A new array per call all the same: the integrators may keep every stage's result.
        return lambda t, q, v: acc.copy()


class DiffDriveBatch(MobileBatch):
    """m `DiffDriveRobot`s: the rolling robot's [x'', y'', theta''] per row (its `acceleration`)."""

    def __init__(self, models: list[DiffDriveRobot]):
        super().__init__(models)
        self._force_gain = np.array([m._force_gain for m in models])
        self._yaw_gain = np.array([m._yaw_gain for m in models])

    def acceleration(self, u: np.ndarray):
        """The rolling robots' a(t, q, v) for a period with u held (interface: `AxisBatch.acceleration`).

        u is the wheel torques, (m, 2), left and right in N m. s' = (tau_l + tau_r) / (r M) and
        theta'' = R (tau_r - tau_l) / (r I) do not change over the period, so they are formed once;
        the heading terms follow q and v at every stage.
        """
        left, right = u[:, 0], u[:, 1]
        speed_dot = (left + right) * self._force_gain
        yaw = (right - left) * self._yaw_gain

        def accel(t, q, v):
            theta = q[:, 2]
            cos, sin = np.cos(theta), np.sin(theta)
            speed = v[:, 0] * cos + v[:, 1] * sin
            turn = speed * v[:, 2]  # centripetal acceleration, normal to the heading
            out = np.empty(v.shape)
            out[:, 0] = speed_dot * cos - turn * sin
            out[:, 1] = speed_dot * sin + turn * cos
            out[:, 2] = yaw
            return out

        return accel


MOBILE_MODELS.update({cls.MODEL: cls for cls in (PointMassRobot, DiffDriveRobot)})


def build_mobile(config: Mapping, path: str = "") -> PointMassRobot | DiffDriveRobot:
    """The model of a plant mapping, the scenario's fields at dotted `path`; ValueError names a bad field."""
    cls = MOBILE_MODELS[MobileRobot.FIELDS["model"].read(config, "model", path)]
    return cls(read_fields(config, cls.FIELDS, path, {"actuator": cls.n_effort}, f"model {cls.MODEL}"))


def box_yaw_inertia_kgm2(mass_kg: float, length_m: float, width_m: float) -> float:
    """I = m (l^2 + w^2) / 12: a uniform box (or plate) about its vertical axis through the centre."""
    return mass_kg * (length_m**2 + width_m**2) / 12.0


def point_mass_config(mass_kg: float, side_m: float = 0.5) -> dict:
    """A `point_mass` plant mapping for a robot of that mass, I from a uniform square of that side.

    For the book's §8.4 simulation, M_i = 0.5 + 0.075 i kg for i = 1..20, and I_i is not given: a
    0.5 m square robot of uniform density has I = M (0.5^2 + 0.5^2) / 12 = M / 24, 0.024 kg m^2 for
    M_1 = 0.575 kg [ext]. A real robot is heavier at the rim, which a scenario can state with its
    own yaw_inertia_kgm2.
    """
    return {
        "model": "point_mass",
        "mass_kg": float(mass_kg),
        "yaw_inertia_kgm2": box_yaw_inertia_kgm2(mass_kg, side_m, side_m),
    }


# Pioneer P3-DX-like values [ext, unverified; the book gives no geometry or mass, seeds/book-ch6-8.md
# §3]: about 9 kg body; 195 mm diameter wheels, so r = 0.0975 m; about 0.33 m wheel separation, so
# R = 0.165 m; yaw inertia of a uniform box of the body's 0.455 m x 0.381 m footprint,
# I = m (l^2 + w^2) / 12 = 9 (0.455^2 + 0.381^2) / 12 = 0.264 kg m^2.
# The drive limit is left at inf, as the book gives none; a scenario can set effort_limit.
_P3DX_MASS_KG = 9.0
_P3DX_YAW_INERTIA_KGM2 = box_yaw_inertia_kgm2(_P3DX_MASS_KG, 0.455, 0.381)

MOBILE_PRESETS = MappingProxyType(
    {
        "pioneer_p3dx": MappingProxyType(
            {
                "model": "diff_drive",
                "mass_kg": _P3DX_MASS_KG,
                "yaw_inertia_kgm2": _P3DX_YAW_INERTIA_KGM2,
                "wheel_radius_m": 0.0975,
                "half_track_m": 0.165,
            }
        ),
        "pioneer_point_mass": MappingProxyType(
            {"model": "point_mass", "mass_kg": _P3DX_MASS_KG, "yaw_inertia_kgm2": _P3DX_YAW_INERTIA_KGM2}
        ),
    }
)


@register_plant_kind
class MobileKind:
    """`kind: mobile`: `plant` is a preset name (MOBILE_PRESETS) or a mapping of `build_mobile` fields."""

    name = "mobile"
    presets = MOBILE_PRESETS
    fields = MobileRobot.FIELDS

    @staticmethod
    def parts() -> dict[str, Fields]:
        """The format's sections of the fields a model adds to the common ones."""
        return {
            f"with model {name}": {k: doc for k, doc in cls.FIELDS.items() if k not in MobileRobot.FIELDS}
            for name, cls in MOBILE_MODELS.items()
            if set(cls.FIELDS) - set(MobileRobot.FIELDS)
        }

    @staticmethod
    def resolve(plant, path: str) -> PointMassRobot | DiffDriveRobot:
        if isinstance(plant, str):
            if plant not in MOBILE_PRESETS:
                raise ValueError(f"{path}plant: unknown preset {plant!r}; presets: {', '.join(MOBILE_PRESETS)}")
            return build_mobile(MOBILE_PRESETS[plant])
        if not isinstance(plant, dict):
            raise ValueError(
                f"{path}plant: a preset name ({', '.join(MOBILE_PRESETS)}) or a mapping with model "
                f"({', '.join(MOBILE_MODELS)}), mass_kg, yaw_inertia_kgm2 and the model's fields"
            )
        return build_mobile(plant, f"{path}plant")

    @staticmethod
    def build(config: dict) -> PointMassRobot | DiffDriveRobot:
        return build_mobile(config)
