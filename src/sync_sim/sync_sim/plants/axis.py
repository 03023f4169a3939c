"""Ball-screw motion axes: the book's Ch.3 plant (3.17), one axis per agent.

Each axis obeys, in its state unit x_i (motor rad; carriage m with position_unit carriage_m) and
with the effort in drive current (A),

    H_i x_i'' + C_i x_i' + G_i + F_c,i tanh(k_i x_i' / v_s) = sat(tau_i + d_i(t)),

the diagonal form of (3.17) H(x)x'' + C(x, x')x' = tau with the gravity and friction terms a real
axis has and the book's model leaves out. k_i is the motor rad per state unit, tau_i the current
command, d_i an injected current offset (the book's Fig 3.11 disturbance) and sat() the drive's
peak-current limit. The drive's current loop is taken as ideal: the commanded current is the motor
current, so back-EMF and winding dynamics do not appear.

The book gives no plant numbers, so `AxisParameters` builds H, C, G, F_c from physical data, and
the presets (`AXIS_PRESETS`) are plausible machines of Chapters 3, 4 and 6.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from sync_control.core.fields import REQUIRED, Field, Fields, read_fields

from .base import register_plant_kind

STANDARD_GRAVITY_M_S2 = 9.80665
POSITION_UNITS = ("motor_rad", "carriage_m")

AXIS_FIELDS: Fields = {
    "rotor_inertia_kgm2": Field("motor rotor inertia", "number", "kg m^2", 0.0, open_low=True, default=REQUIRED),
    "load_mass_kg": Field(
        "carriage and everything it carries, moved by the screw", "number", "kg", 0.0, default=REQUIRED
    ),
    "screw_lead_m": Field(
        "carriage travel per motor revolution (direct coupling)", "number", "m", 0.0, open_low=True, default=REQUIRED
    ),
    "screw_inertia_kgm2": Field("ball-screw inertia", "number", "kg m^2", 0.0, default=REQUIRED),
    "torque_constant_Nm_per_A": Field(
        "motor torque constant K_t; 1 makes the effort a torque",
        "number",
        "N m/A",
        0.0,
        open_low=True,
        default=REQUIRED,
    ),
    "viscous_Nms_per_rad": Field("viscous friction at the motor shaft", "number", "N m s/rad", 0.0, default=REQUIRED),
    "coulomb_Nm": Field("Coulomb friction at the motor shaft", "number", "N m", 0.0, default=REQUIRED),
    "coulomb_velocity_rad_s": Field(
        "smoothing width v_s of tanh(x'/v_s)", "number", "rad/s", 0.0, open_low=True, default=REQUIRED
    ),
    # Bounded by load_mass_kg, read before it: the lifted mass is part of the moved mass.
    "gravity_load_kg": Field(
        "mass lifted by a vertical axis, part of the moved mass; 0 for a horizontal axis",
        "number",
        "kg",
        0.0,
        "load_mass_kg",
        default=0.0,
    ),
    "current_limit_A": Field(
        "drive peak current; inf for an ideal drive", "number", "A", 0.0, math.inf, open_low=True, default=math.inf
    ),
    "position_unit": Field(
        "the state coordinate: the motor angle (book Ch.3) or the carriage position (Ch.4); the effort unit stays "
        "that of torque_constant",
        "choice",
        choices=POSITION_UNITS,
        default="motor_rad",
    ),
}
"""The fields of `AxisParameters`, in its order: an axis plant mapping (kind axis) and a drive."""


@dataclass(frozen=True)
class AxisParameters:
    """Physical data of one ball-screw axis driven by a current-controlled servo motor.

    Positive motor rotation moves the load in the screw's positive direction; on a vertical axis
    that direction is up, so gravity pulls x towards negative values. The fields, their units,
    ranges and defaults are `AXIS_FIELDS`, None taking the default; a value outside them is a
    ValueError naming AxisParameters.<field>.
    """

    rotor_inertia_kgm2: float
    load_mass_kg: float
    screw_lead_m: float
    screw_inertia_kgm2: float
    torque_constant_Nm_per_A: float
    viscous_Nms_per_rad: float
    coulomb_Nm: float
    coulomb_velocity_rad_s: float
    gravity_load_kg: float | None = None
    current_limit_A: float | None = None
    position_unit: str | None = None

    def __post_init__(self) -> None:
        # The checked values: floats, so that equal axes have equal configs whatever the input's types.
        for name, value in read_fields(asdict(self), AXIS_FIELDS, "AxisParameters").items():
            object.__setattr__(self, name, value)

    @property
    def screw_ratio_m_per_rad(self) -> float:
        """Carriage travel per motor radian, lead / 2 pi."""
        return self.screw_lead_m / (2.0 * math.pi)

    @property
    def reflected_inertia_kgm2(self) -> float:
        """J = J_rotor + J_screw + m (lead / 2 pi)^2, the total inertia seen by the motor."""
        return self.rotor_inertia_kgm2 + self.screw_inertia_kgm2 + self.load_mass_kg * self.screw_ratio_m_per_rad**2

    @property
    def motor_rad_per_unit(self) -> float:
        """Motor radians per state unit: 1, or 2 pi / lead for carriage metres."""
        return 1.0 if self.position_unit == "motor_rad" else 1.0 / self.screw_ratio_m_per_rad

    @property
    def H(self) -> float:
        """Inertia H_i of (3.17), J k / K_t in A s^2 per state unit, k motor rad per state unit."""
        return self.reflected_inertia_kgm2 * self.motor_rad_per_unit / self.torque_constant_Nm_per_A

    @property
    def C(self) -> float:
        """Viscous coefficient C_i of (3.17), b k / K_t in A s per state unit."""
        return self.viscous_Nms_per_rad * self.motor_rad_per_unit / self.torque_constant_Nm_per_A

    @property
    def G(self) -> float:
        """Holding current against gravity, m_g g lead / (2 pi K_t) in A; 0 on a horizontal axis."""
        return self.gravity_load_kg * STANDARD_GRAVITY_M_S2 * self.screw_ratio_m_per_rad / self.torque_constant_Nm_per_A

    @property
    def F_c(self) -> float:
        """Coulomb friction level in current, T_c / K_t in A."""
        return self.coulomb_Nm / self.torque_constant_Nm_per_A


class MotionAxis:
    """One axis of (3.17) as a 1-DOF plant: q = [x], v = [x'] in motor rad or carriage m, and per s.

    The first plant kind: its methods document the plant interface (`base`) every model implements.
    """

    n_dof = 1
    n_effort = 1
    robot_description = None

    def __init__(self, params: AxisParameters):
        self.params = params
        self.unit = "m" if params.position_unit == "carriage_m" else "rad"
        self.effort_limit = (params.current_limit_A,)
        # Plain floats: the integrator calls acceleration() 4 times per RK4 substep.
        self._inv_h = 1.0 / params.H
        self._c = params.C
        self._g = params.G
        self._f_c = params.F_c
        self._inv_v_s = params.motor_rad_per_unit / params.coulomb_velocity_rad_s
        self._limit = params.current_limit_A

    def config(self) -> dict:
        """The AxisParameters fields: what `AxisKind.build` takes back."""
        return asdict(self.params)

    @staticmethod
    def joint_names(index: int) -> list[str]:
        """JointState names of agent `index` (1-based), one per DOF: agent_<index>_joint_1."""
        return [f"agent_{index}_joint_1"]

    effort_names = joint_names  # one drive per joint

    def applied_effort(self, tau, disturbance=0.0) -> float:
        """sat(tau + d): the effort the drives deliver, here the current in A.

        The first stage of `acceleration`; `PlantSet.applied` records it per period.

        Parameters
        ----------
        tau : float or numpy.ndarray
            The command per actuator (effort units; A, or N m for K_t = 1). Here a float or a
            1-element array.
        disturbance : float or numpy.ndarray
            The injected offset d, added before the limit: per actuator, or one number for all.

        Returns
        -------
        float or numpy.ndarray
            The delivered effort per actuator: a float here, a new array for the other models.
        """
        u = _scalar(tau) + _scalar(disturbance)
        return min(max(u, -self._limit), self._limit)

    def acceleration(self, t: float, q, v, tau, disturbance=0.0):
        """q'' of the plant, here x'' = (sat(tau + d) - G - C x' - F_c tanh(k x' / v_s)) / H.

        The integrators' a(t, q, v), with tau and d held over the control period. A result is never
        a reused buffer: the integrators keep every stage's.

        Parameters
        ----------
        t : float
            Time (s). Unused by a time-invariant model, as here, but part of the interface.
        q, v : float or numpy.ndarray
            The state per DOF (state units, and per s). Here floats may stand for 1-element arrays:
            the integrators keep floats as floats, the cheaper scalar path.
        tau : float or numpy.ndarray
            The command per actuator (effort units).
        disturbance : float or numpy.ndarray
            The injected offset d per actuator, or one number for all.

        Returns
        -------
        float or numpy.ndarray
            q'' per DOF (state units/s^2), a new array; here a float for a float state.
        """
        is_array = isinstance(v, np.ndarray)
        vel = v.item() if is_array else v
        u = self.applied_effort(tau, disturbance)
        friction = self._c * vel + self._f_c * math.tanh(vel * self._inv_v_s)
        acc = (u - self._g - friction) * self._inv_h
        if not is_array:
            return acc
        out = np.empty(1)
        out[0] = acc
        return out

    def encoder_scale(self) -> dict[str, tuple[float]]:
        """Per encoder kind (`sensors.resolve_encoder`), what one state unit is to it.

        A rotary encoder on the motor (counts_per_rev) turns 1/2 pi rev per motor rad and 1/lead
        per carriage m; a linear scale on the carriage (counts_per_m) moves lead/2 pi m per motor
        rad and 1 m per carriage m.
        """
        lead = self.params.screw_lead_m
        if self.params.position_unit == "carriage_m":
            return {"counts_per_rev": (1.0 / lead,), "counts_per_m": (1.0,)}
        return {"counts_per_rev": (1.0 / (2.0 * math.pi),), "counts_per_m": (lead / (2.0 * math.pi),)}

    @staticmethod
    def batch(models: list[MotionAxis]) -> AxisBatch:
        """The axes `models` stacked, for `PlantSet` to integrate in one call (`AxisBatch`)."""
        return AxisBatch(models)

    def acceleration_jacobian(self, t: float, q, v, tau, disturbance=0.0):
        """(dq''/dq, dq''/dv, dq''/dtau) at (q, v): what the sampled-loop check integrates.

        The drive is taken unsaturated, with gain 1: a saturated loop has no feedback, which the
        run-time watch reports, not the linearization. Friction enters by its slope at v, here the
        tanh's at x'.

        Parameters
        ----------
        t, q, v, tau, disturbance
            As for `acceleration`.

        Returns
        -------
        tuple of numpy.ndarray
            a_q and a_v (n_dof x n_dof) and a_u (n_dof x n_effort); here 1 x 1 each.
        """
        slope = 1.0 - math.tanh(_scalar(v) * self._inv_v_s) ** 2
        return (
            np.zeros((1, 1)),
            np.full((1, 1), -(self._c + self._f_c * self._inv_v_s * slope) * self._inv_h),
            np.full((1, 1), self._inv_h),
        )

    def true_parameters(self, regressor) -> np.ndarray:
        """The axis's theta in `regressor`'s parameters (`PlantSet.true_parameters`): [H, C].

        Only the axis regressor has them; gravity and Coulomb friction are not in its model.
        """
        if regressor.name != "axis":
            raise ValueError(f"an axis has no parameters in the {regressor.name} regressor")
        return np.array([self.params.H, self.params.C])

    def inertia(self, q) -> np.ndarray:
        """H as a 1 x 1 matrix, in effort units per state unit/s^2, whatever q."""
        return np.full((1, 1), self.params.H)

    def bounds(self, q_path: np.ndarray) -> dict:
        """The axis's bounds over a path (`PlantSet.bounds`): H and C, constant.

        `outside` names the terms (3.17) H x'' + C x' = tau does not have: gravity, Coulomb friction
        and a finite drive limit.
        """
        p = self.params
        outside = {}
        if p.G:
            outside["gravity"] = f"gravity G = {p.G:.3g} A"
        if p.F_c:
            outside["coulomb"] = f"Coulomb friction F_c = {p.F_c:.3g} A"
        if math.isfinite(self._limit):
            outside["limit"] = f"drive limit {self._limit:g} A"
        return {
            "inertia_min": (p.H,),
            "inertia_max": (p.H,),
            "viscous_min": (p.C,),
            "viscous_max": (p.C,),
            "outside": outside,
        }


class AxisBatch:
    """m axes of (3.17) at once: `MotionAxis.acceleration`'s arithmetic on stacked states.

    The first batch: its methods document the batch interface (`base`). Row j of every array is
    axis j: the state q, v is (m, n_dof), the efforts tau, d and the applied effort u are
    (m, n_effort), here (m, 1) each. Every operation is the scalar model's, elementwise and in its
    order, so a row equals that axis integrated alone, but for numpy's vectorized tanh, which may
    round 1 ulp differently from the C library's.
    """

    n_dof = 1
    n_effort = 1

    def __init__(self, models: list[MotionAxis]):
        def column(values) -> np.ndarray:
            return np.array(values, dtype=float).reshape(len(models), 1)

        self._inv_h = column([m._inv_h for m in models])
        self._c = column([m._c for m in models])
        self._g = column([m._g for m in models])
        self._f_c = column([m._f_c for m in models])
        self._inv_v_s = column([m._inv_v_s for m in models])
        self._limit = column([m._limit for m in models])
        self._neg_limit = -self._limit
        # C x' of the stage being evaluated: a scratch, so a stage allocates only the x'' it returns.
        self._viscous = np.empty((len(models), 1))

    def applied_effort(self, tau: np.ndarray, disturbance) -> np.ndarray:
        """sat(tau + d) per row: each model's `applied_effort` on stacked efforts.

        Parameters
        ----------
        tau : numpy.ndarray
            The commands, (m, n_effort), in effort units (here A, or N m for K_t = 1).
        disturbance : float or numpy.ndarray
            d: 0.0, or (m, n_effort).

        Returns
        -------
        numpy.ndarray
            The delivered efforts, a new (m, n_effort) array.
        """
        u = np.add(tau, disturbance, dtype=float)
        np.maximum(u, self._neg_limit, out=u)
        np.minimum(u, self._limit, out=u)
        return u

    def acceleration(self, u: np.ndarray):
        """The integrators' a(t, q, v) for one period with the delivered effort u held.

        Here u - G is the same at every stage, so it is formed once; t and q are unused, the axes
        being time-invariant and position-independent.

        Parameters
        ----------
        u : numpy.ndarray
            The delivered efforts from `applied_effort`, (m, n_effort).

        Returns
        -------
        callable
            a(t, q, v) -> q'' on (m, n_dof) states (state units/s^2), a new array per call.
        """
        drive = u - self._g
        inv_h, c, f_c, inv_v_s, viscous = self._inv_h, self._c, self._f_c, self._inv_v_s, self._viscous

        def accel(t, q, v):
            acc = np.multiply(v, inv_v_s)
            np.tanh(acc, out=acc)
            acc *= f_c
            np.multiply(c, v, out=viscous)
            acc += viscous
            np.subtract(drive, acc, out=acc)
            acc *= inv_h
            return acc

        return accel


def _scalar(x) -> float:
    """The value of a float or of a size-1 array, cheaply (no array conversion)."""
    return x.item() if isinstance(x, np.ndarray) else float(x)


def _steel_shaft_inertia_kgm2(diameter_m: float, length_m: float) -> float:
    """Polar inertia of a solid steel cylinder, pi rho L d^4 / 32 (rho = 7850 kg/m^3)."""
    return math.pi * 7850.0 * length_m * diameter_m**4 / 32.0


def ch3_pcb_drill_axes() -> tuple[AxisParameters, AxisParameters, AxisParameters]:
    """The x, y, z axes of a small PCB drilling machine like the book's Ch.3 test bed.

    Catalogue-typical data, chosen once and not fitted to any controller result; why each value:
    src/DESIGN-NOTES.md, sync_sim.plants.axis. The three axes share motor, drive and screw; x carries
    y carries z carries the spindle, and z is vertical.

    ===================  ==================================================
    quantity             x / y / z
    ===================  ==================================================
    motor                750 W, 3000 rpm AC servo, rated 2.4 N m at 4.8 A
    rotor inertia        1.4e-4 kg m^2
    K_t                  0.5 N m/A
    current limit        15 A
    screw                lead 10 mm, d 16 mm steel, L 0.5 / 0.4 / 0.2 m
    load mass            20 / 9 / 3 kg
    gravity load         0 / 0 / 3 kg
    Coulomb torque       0.047 / 0.046 / 0.040 N m
    viscous              3.0 / 2.5 / 2.0 e-4 N m s/rad
    v_s                  0.1 rad/s
    ===================  ==================================================
    """
    ratio = 0.010 / (2.0 * math.pi)
    guide_efficiency = 0.9  # ball-screw forward efficiency converting guide drag to motor torque

    def coulomb(blocks: int, horizontal_mass_kg: float) -> float:
        force_N = 1.5 * blocks + 0.005 * horizontal_mass_kg * STANDARD_GRAVITY_M_S2
        return 0.035 + force_N * ratio / guide_efficiency

    def axis(screw_length_m, load_kg, blocks, viscous, gravity_kg) -> AxisParameters:
        return AxisParameters(
            rotor_inertia_kgm2=1.4e-4,
            load_mass_kg=load_kg,
            screw_lead_m=0.010,
            screw_inertia_kgm2=_steel_shaft_inertia_kgm2(0.016, screw_length_m),
            torque_constant_Nm_per_A=0.5,
            viscous_Nms_per_rad=viscous,
            coulomb_Nm=coulomb(blocks, 0.0 if gravity_kg else load_kg),
            coulomb_velocity_rad_s=0.1,
            gravity_load_kg=gravity_kg,
            current_limit_A=15.0,
        )

    return (
        axis(0.5, 20.0, 4, 3.0e-4, 0.0),
        axis(0.4, 9.0, 4, 2.5e-4, 0.0),
        axis(0.2, 3.0, 2, 2.0e-4, 3.0),
    )


def ch4_cnc_table_axes() -> tuple[AxisParameters, AxisParameters]:
    """The x and y axes of the book's Ch.4 CNC turret punch / plasma cutter table (Sec 4.4).

    The book gives the motor (Table 4.1: Sanyo Denki P50B08100DXS, 1 kW, rotor 2.651e-4 kg m^2,
    rated 3.18 N m) and the 600 x 600 mm table; the rest is catalogue-typical data, chosen once and
    never fitted to a controller result (why each value: src/DESIGN-NOTES.md, sync_sim.plants.axis).
    The effort is the motor torque: K_t = 1 makes the effort a torque, as the book's gains are.

    ===================  ==================================================
    quantity             x / y
    ===================  ==================================================
    state                carriage position, m
    effort               motor torque, N m
    torque limit         9.5 N m
    rotor inertia        2.651e-4 kg m^2
    screw                lead 10 mm, d 25 mm, L 0.9 m (2.7e-4 kg m^2)
    moved mass           100 / 40 kg
    Coulomb torque       0.15 / 0.10 N m
    viscous              1.0e-3 N m s/rad
    v_s                  0.1 rad/s
    ===================  ==================================================

    H = 0.50 / 0.40 N m s^2/m, so the book's k_r = 100 needs a control period well below
    2 H / k_r = 8 ms: the scenarios run it at 1 kHz, not the book's 100 Hz (README).
    """
    screw_inertia = _steel_shaft_inertia_kgm2(0.025, 0.9)

    def axis(load_kg: float, coulomb_Nm: float) -> AxisParameters:
        return AxisParameters(
            rotor_inertia_kgm2=2.651e-4,
            load_mass_kg=load_kg,
            screw_lead_m=0.010,
            screw_inertia_kgm2=screw_inertia,
            torque_constant_Nm_per_A=1.0,
            viscous_Nms_per_rad=1.0e-3,
            coulomb_Nm=coulomb_Nm,
            coulomb_velocity_rad_s=0.1,
            current_limit_A=9.5,
            position_unit="carriage_m",
        )

    return axis(100.0, 0.15), axis(40.0, 0.10)


def ch6_five_axis_axes() -> tuple[AxisParameters, AxisParameters, AxisParameters]:
    """The linear X, Y, Z axes of a small table-tilting five-axis machine like the book's Ch.6 one.

    The book gives brushless motors on THK ball screws of 5 mm pitch with built-in encoders, a
    DCT0040 motion control and drive system, A and C on the table driven open loop by steppers,
    and G_Z = 3.4 without a unit. The rest is catalogue-typical data, chosen once and never fitted
    to a controller result (why each value: src/DESIGN-NOTES.md, sync_sim.plants.axis). X carries Z on
    the tool side, Y the tilting-rotary table on the workpiece side.

    ===================  ==================================================
    quantity             X / Y / Z
    ===================  ==================================================
    state                carriage position, m
    effort               motor current, A
    motor                100 W brushless servo, rated 0.32 N m at 4 A
    rotor inertia        1.0e-5 kg m^2
    K_t                  0.08 N m/A
    current limit        12 A
    screw                lead 5 mm, d 12 mm steel, L 0.35 / 0.35 / 0.2 m
    load mass            10 / 14 / 4 kg
    gravity load         0 / 0 / 4 kg, so G_Z = 0.39 A
    Coulomb torque       0.017 / 0.017 / 0.015 N m
    viscous              1.0e-5 N m s/rad
    v_s                  0.1 rad/s
    ===================  ==================================================

    H = 0.34 / 0.38 / 0.25 A s^2/m, C = 0.16 A s/m, F_c = 0.22 / 0.22 / 0.18 A.
    """
    lead = 0.005

    def axis(screw_length_m, load_kg, blocks, gravity_kg) -> AxisParameters:
        coulomb = 0.012 + 1.5 * blocks * lead / (2.0 * math.pi * 0.9)
        return AxisParameters(
            rotor_inertia_kgm2=1.0e-5,
            load_mass_kg=load_kg,
            screw_lead_m=lead,
            screw_inertia_kgm2=_steel_shaft_inertia_kgm2(0.012, screw_length_m),
            torque_constant_Nm_per_A=0.08,
            viscous_Nms_per_rad=1.0e-5,
            coulomb_Nm=coulomb,
            coulomb_velocity_rad_s=0.1,
            gravity_load_kg=gravity_kg,
            current_limit_A=12.0,
            position_unit="carriage_m",
        )

    return axis(0.35, 10.0, 4, 0.0), axis(0.35, 14.0, 4, 0.0), axis(0.2, 4.0, 2, 4.0)


AXIS_PRESETS: dict[str, AxisParameters] = {
    **dict(zip(("pcb_drill_x", "pcb_drill_y", "pcb_drill_z"), ch3_pcb_drill_axes())),
    **dict(zip(("cnc_table_x", "cnc_table_y"), ch4_cnc_table_axes())),
    **dict(zip(("five_axis_x", "five_axis_y", "five_axis_z"), ch6_five_axis_axes())),
}


@register_plant_kind
class AxisKind:
    """`kind: axis`: `plant` is a preset name (AXIS_PRESETS) or a mapping of AxisParameters fields."""

    name = "axis"
    presets = AXIS_PRESETS
    # AxisParameters' fields (a test holds them equal).
    fields = AXIS_FIELDS

    @staticmethod
    def resolve(plant, path: str) -> MotionAxis:
        if isinstance(plant, str):
            if plant not in AXIS_PRESETS:
                raise ValueError(f"{path}plant: unknown preset {plant!r}; presets: {', '.join(AXIS_PRESETS)}")
            return MotionAxis(AXIS_PRESETS[plant])
        if not isinstance(plant, dict):
            raise ValueError(f"{path}plant: a preset name ({', '.join(AXIS_PRESETS)}) or a mapping of AxisParameters")
        return MotionAxis(AxisParameters(**read_fields(plant, AXIS_FIELDS, f"{path}plant", owner="kind axis")))

    @staticmethod
    def build(config: dict) -> MotionAxis:
        return MotionAxis(AxisParameters(**config))
