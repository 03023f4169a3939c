"""Ball-screw motion axes: the book's Ch.3 plant (3.17), one axis per agent.

Each axis obeys, in motor coordinates (x_i in motor rad, effort in drive current A),

    H_i x_i'' + C_i x_i' + G_i + F_c,i tanh(x_i' / v_s) = sat(tau_i + d_i(t)),

the diagonal form of (3.17) H(x)x'' + C(x, x')x' = tau with the gravity and friction terms a real
axis has and the book's model leaves out. tau_i is the current command, d_i an injected current
offset (the book's Fig 3.11 disturbance), and sat() the drive's peak-current limit. The drive's
current loop (20 kHz in the book) is taken as ideal: the commanded current is the motor current,
so back-EMF and winding dynamics do not appear.

The book gives no plant numbers (seeds/book-ch1-3.md §3), so `AxisParameters` builds H, C, G, F_c
from physical data, and `ch3_pcb_drill_axes` supplies one plausible machine.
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
    ranges and defaults are `AXIS_FIELDS` (None: the default); a value outside them is a ValueError
    naming AxisParameters.<field>.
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
        """Inertia H_i of (3.17) in effort units, J k / K_t (A s^2/rad for k = 1 motor rad per unit)."""
        return self.reflected_inertia_kgm2 * self.motor_rad_per_unit / self.torque_constant_Nm_per_A

    @property
    def C(self) -> float:
        """Viscous coefficient C_i of (3.17) in effort units, b k / K_t (A s/rad for k = 1)."""
        return self.viscous_Nms_per_rad * self.motor_rad_per_unit / self.torque_constant_Nm_per_A

    @property
    def G(self) -> float:
        """Holding current against gravity, m_g g lead / 2 pi / K_t (A); 0 on horizontal axes."""
        return self.gravity_load_kg * STANDARD_GRAVITY_M_S2 * self.screw_ratio_m_per_rad / self.torque_constant_Nm_per_A

    @property
    def F_c(self) -> float:
        """Coulomb friction level in current units, T_c / K_t (A)."""
        return self.coulomb_Nm / self.torque_constant_Nm_per_A


class MotionAxis:
    """One axis of (3.17) as a 1-DOF plant: state q = [x] (motor rad), v = [x'] (rad/s)."""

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
        return [f"agent_{index}_joint_1"]

    effort_names = joint_names  # one drive per joint

    def applied_effort(self, tau, disturbance=0.0) -> float:
        """sat(tau + d) in A: the current the drive actually delivers."""
        u = _scalar(tau) + _scalar(disturbance)
        return min(max(u, -self._limit), self._limit)

    def acceleration(self, t: float, q, v, tau, disturbance=0.0):
        """x'' in rad/s^2: a new 1-element array for array state, a float for float state.

        q, v are the state (1-element arrays, or floats for the cheaper scalar path: the
        integrators keep floats as floats, several times faster than 1-element arrays); tau is the
        command and disturbance the injected offset, both in A (floats or 1-element arrays). t is
        unused (the axis is time-invariant) but part of the plant interface. Results are never
        reused buffers, because the integrators keep every stage's result.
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
        """Per encoder kind (`sensors.resolve_encoder`), what one state unit is to it: motor
        revolutions for a rotary encoder on the motor (counts_per_rev; 1/2 pi per motor rad, 1/lead
        per carriage m), metres for a linear scale on the carriage (counts_per_m; lead/2 pi per
        motor rad, 1 per carriage m).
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
        """(dx''/dx, dx''/dx', dx''/dtau) as 1x1 arrays at (x, x'), for the sampled-loop check.

        The drive is taken unsaturated (small-signal gain 1: a saturated loop has no feedback, which
        the run-time watch, not the linearization, reports); friction by its tanh slope at x'.
        """
        slope = 1.0 - math.tanh(_scalar(v) * self._inv_v_s) ** 2
        return (
            np.zeros((1, 1)),
            np.full((1, 1), -(self._c + self._f_c * self._inv_v_s * slope) * self._inv_h),
            np.full((1, 1), self._inv_h),
        )

    def true_parameters(self, regressor) -> np.ndarray:
        """This axis's theta in `regressor`'s parameters: [H, C] of the axis regressor (its viscous C;
        gravity and Coulomb friction are not in that model).
        """
        if regressor.name != "axis":
            raise ValueError(f"an axis has no parameters in the {regressor.name} regressor")
        return np.array([self.params.H, self.params.C])

    def inertia(self, q) -> np.ndarray:
        """H as a 1x1 matrix (effort units per state acceleration)."""
        return np.full((1, 1), self.params.H)

    def bounds(self, q_path: np.ndarray) -> dict:
        """What the theorems' conditions need of this plant over the path, and its terms they leave out.

        H and C are constant (per DOF); `outside` names the plant's terms that (3.17) H x'' + C x' = tau
        does not have.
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

    Row j of every array is axis j: the state q, v is (m, 1) (motor rad or carriage m, and per s),
    the efforts tau, d and the applied current u are (m, 1) (A, or N m for K_t = 1), and the
    constants 1/H_j, C_j, G_j, F_c,j and 1/v_s (per state unit) are (m, 1) columns. Every operation
    is the scalar model's, elementwise and in its order, so a row differs from that axis integrated
    alone only where numpy's vectorized tanh rounds differently from the C library's (1 ulp).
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
        """sat(tau + d) per axis (A, a new (m, 1) array): `MotionAxis.applied_effort` row by row."""
        u = np.add(tau, disturbance, dtype=float)
        np.maximum(u, self._neg_limit, out=u)
        np.minimum(u, self._limit, out=u)
        return u

    def acceleration(self, u: np.ndarray):
        """The integrator's a(t, q, v) -> x'' (state units/s^2, a new (m, 1) array) for one period
        with the applied effort u (A, or N m for K_t = 1; (m, 1), from `applied_effort`) held.

        u - G is the same at every stage, so it is formed once; t and q are unused (the axes are
        time-invariant and position-independent).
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

    Chosen once from catalogue-typical data, not fitted to any controller result. All three axes
    share the motor, the drive and the screw (the book: equal pitch); they differ in what they
    carry, in screw length and guide friction, and in gravity (z is vertical). The stack is
    x carries y carries z carries the spindle.

    ===================  =====================  =================================================
    quantity             x / y / z              reasoning
    ===================  =====================  =================================================
    motor                same on all axes       medium-inertia 750 W, 3000 rpm, 80 mm flange AC
                                                servo (the family of the book's Ch.4 Sanyo
                                                Denki motor, Table 4.1): rated 2.4 Nm at 4.8 A
    rotor inertia        1.4e-4 kg m^2          catalogue range 1.0-1.6e-4 for that class. Not
                                                a low-inertia 400 W rotor (~0.3e-4): the book's
                                                own robust design (3.27) bounds |K_H - H| <=
                                                Delta_H, i.e. H in [1.59, 4.77]e-4 A s^2/rad,
                                                and its K_D = 1.114 A s/rad would make a
                                                lighter axis unstable at 4 kHz (K_D dt / H > 2)
    K_t                  0.5 Nm/A               2.4 Nm / 4.8 A rated
    current limit        15 A                   drive peak = 3 x rated, usual servo rating
    screw lead           10 mm (all)            one motor rev = 10 mm = the book's 6.28 rad move;
                                                120 rad/s -> 0.19 m/s, a fast PCB driller
    screw inertia        d 16 mm steel,         strokes ~400 / 300 / 100 mm plus nut and bearing
                         L 0.5 / 0.4 / 0.2 m    lengths; pi rho L d^4 / 32
    load mass            20 / 9 / 3 kg          z: 2 kg spindle + 1 kg carriage and clamp;
                                                y: z's 3 kg + 3.5 kg z column, rails, motor,
                                                screw + 2.5 kg y carriage; x: y's 9 kg + 6 kg
                                                y beam, rails, motor, screw + 5 kg x carriage
    gravity load         0 / 0 / 3 kg           z lifts spindle and carriage, no counterbalance
    Coulomb torque       0.047 / 0.046 /        0.035 Nm motor seal, nut preload drag and support
                         0.040 Nm               bearings, plus guide drag F lead / (2 pi 0.9):
                                                seals 1.5 N per block (4 / 4 / 2 blocks) and
                                                rolling mu = 0.005 on the weight (horizontal only)
    viscous              3.0 / 2.5 / 2.0 e-4    grease drag of nut, bearings and guides, ~0.02-
                         Nm s/rad               0.03 Nm at 100 rad/s; more blocks and longer
                                                rails lower in the stack
    v_s                  0.1 rad/s (all)        presliding width (0.16 mm/s); keeps the friction
                                                stiffness F_c / (H v_s) <= 1e4 /s, inside RK4 and
                                                semi-implicit Euler stability for substeps of
                                                0.25 ms / 4
    ===================  =====================  =================================================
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
    rated 3.18 N m) and the table (600 x 600 mm); the rest is chosen once, from catalogue-typical
    data, never fitted to a controller result:

    ===================  =====================  =================================================
    quantity             x / y                  reasoning
    ===================  =====================  =================================================
    state                carriage position, m   the book's errors and path are in mm
    effort               motor torque, N m      the gains are in N m s/rad, N m/rad s (Sec 4.4):
                                                the controller commands torque and the drive's
                                                current loop (taken as ideal) divides by K_t =
                                                0.553 N m/A, so K_t = 1 here makes effort = torque
    torque limit         9.5 N m                drive peak = 3 x rated 3.18 N m
    rotor inertia        2.651e-4 kg m^2        Table 4.1
    screw                lead 10 mm, d 25 mm,   a 600 mm stroke plus nut and bearing lengths
                         L 0.9 m (2.7e-4 kg m^2)
    moved mass           100 / 40 kg            y: sheet clamp carriage with a sheet; x: the
                                                table carrying the y axis, its motor and screw
    Coulomb torque       0.15 / 0.10 N m        seals, nut preload and four guide blocks
    viscous              1.0e-3 Nms/rad         grease drag at ~80 rad/s (0.13 m/s)
    v_s                  0.1 rad/s              presliding width at the motor (0.16 mm/s)
    ===================  =====================  =================================================

    H = 0.50 / 0.40 N m s^2/m, so the book's k_r = 100 gives k_r / H = 200-250 /s: the law needs a
    control period well below 2 H / k_r = 8 ms (README: why we run it at 1 kHz, not the book's 100 Hz).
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

    The book gives: DC brushless motors on THK ball screws of 5 mm pitch with built-in encoders,
    a DCT0040 motion control and drive system, A and C on the table driven open loop by steppers,
    and G_Z = 3.4 (no unit). The rest is chosen once from catalogue-typical data, never fitted to a
    controller result; X carries Z (tool side), Y carries the tilting-rotary table (workpiece side):

    ===================  =====================  =================================================
    quantity             X / Y / Z              reasoning
    ===================  =====================  =================================================
    state                carriage position, m   the book's path and errors are in mm
    effort               motor current, A       a current-mode brushless drive, as the Ch.3 axes
    motor                same on all axes       100 W, 36-48 V brushless servo of a desktop
                                                machine: rated 0.32 N m at 4 A
    rotor inertia        1.0e-5 kg m^2          catalogue range 0.6-1.5e-5 for that class
    K_t                  0.08 N m/A             0.32 N m / 4 A
    current limit        12 A                   drive peak = 3 x rated
    screw                lead 5 mm (book),      strokes ~200 / 200 / 100 mm plus nut and bearing
                         d 12 mm, L 0.35 /      lengths; pi rho L d^4 / 32
                         0.35 / 0.2 m
    load mass            10 / 14 / 4 kg         Z: spindle 2.5 kg + carriage 1.5 kg; X: Z's 4 kg
                                                + column, rails, motor, screw; Y: the A/C table
                                                with two steppers and gearboxes and a workpiece
    gravity load         0 / 0 / 4 kg           Z lifts spindle and carriage, no counterbalance:
                                                G_Z = m g lead / (2 pi K_t) = 0.39 A
    Coulomb torque       0.018 / 0.018 /        0.012 N m motor seal, support bearings and nut
                         0.015 N m              preload, plus guide seals 1.5 N per block
                                                (4 / 4 / 2 blocks) through the screw (eta 0.9)
    viscous              1.0e-5 N m s/rad       grease drag, 0.4 mN m at 30 mm/s (38 rad/s)
    v_s                  0.1 rad/s              presliding width (0.08 mm/s at the carriage)
    ===================  =====================  =================================================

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
