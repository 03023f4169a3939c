"""Synchronized formation control of mobile robots (book Ch.8).

A robot's state is q = [x, y, theta] (m, m, rad). The formation plan gives x^d = [x_d, y_d, 0] and
c = [c_x, c_y, 1]: x and y form two independent scalar rings with diagonal c_i (8.7). The heading
is not coupled, its w and eps are 0 on every robot, and it has its own loop.

Translation (8.12), with E, u, r of (8.8)-(8.11), `sliding.coupled_reference`, and beta, Lambda,
K_eps the same scalar on the x and y rings:

    tau_q,i = M_i c_i^-1 (u_i' - c_i' q_i') + K_r,i c_i^-1 r_i + c_i^T K_eps (eps_i - eps_{i-1})

Heading (8.23), theta^d the bearing from the robot to q^d, held while the robot is within
`bearing_min` of q^d, where the bearing is undefined:

    tau_theta,i = I_i (theta_d'' + k_v (theta_d' - theta') + k_p wrap(theta_d - theta))

with theta_d' = (dx dy' - dy dx') / |d|^2 for d = q^d - q. theta_d'' is taken as 0: it needs q'',
which the robot does not have, so the loop's closed form Delta'' + k_v Delta' + k_p Delta = 0
holds up to that term.

Adaptive mass (8.28)-(8.31): M_i becomes M_hat_i per axis, M_hat' = Gamma c^-1 (u' - c' q') . c^-1 r,
an explicit Euler step with dt; M_hat(0) is the model's `mass`, 0 in the book's case 2.

Wheels, Appendix (8.44)-(8.48): a differential drive exerts force only along its heading. With the
forward force F and the yaw torque tau_theta, counter-clockwise positive, the opposite of the
book's printed B:

    tau_l = (r/2) (F - tau_theta / R),   tau_r = (r/2) (F + tau_theta / R),
    F = tau_qx / cos(theta) near theta = 0, 180 deg (8.47);  tau_qy / sin(theta) near 90, 270 deg (8.48)

switching at |cos| = |sin|. Theorem 8.1 covers the point mass only; the wheel map is reported as a
plant term outside it, in the plant's `bounds()['outside']`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..conditions import Condition
from ..fields import Field, Fields, check_fields, read_fields
from ..params import ParameterSpec
from ..regressors import TranslationMassRegressor
from ..signals import AgentState, Desired, SyncSignal
from .base import Effort, LawState, SynchronizationLaw, register_law, ring_conditions
from .sliding import coupled_reference

# The book's §8.4 simulation gains as defaults (beta, Lambda, K_eps, K_r = diag{15, 35, 10, 120}).
BETA = ParameterSpec(
    "beta",
    15.0,
    0.0,
    1e4,
    "1/s",
    "coupling gain beta in E_i = c_i e_i + beta Int(eps_i - eps_{i-1}) (8.8), x and y rings; "
    "the stability proof needs the same value on every robot",
    per_dof=False,
    ring_uniform=True,
)
LAM = ParameterSpec(
    "lam",
    35.0,
    1e-3,
    1e4,
    "1/s",
    "Lambda > 0 in u_i and r_i = E_i' + Lambda E_i (8.10-8.11); "
    "the stability proof needs the same value on every robot",
    per_dof=False,
    ring_uniform=True,
)
K_EPS = ParameterSpec(
    "k_eps",
    10.0,
    0.0,
    1e6,
    "N/m",
    "K_eps of the coupling term c_i^T K_eps (eps_i - eps_{i-1}) "
    "(8.12); the stability proof needs the same value on every robot",
    per_dof=False,
    ring_uniform=True,
)
K_R = ParameterSpec(
    "k_r",
    120.0,
    0.0,
    1e6,
    "N*s/m",
    "K_r of the feedback K_r c^-1 r (8.12); Theorem 8.1 needs K_r >= M (d/dt c^-1) c",
    per_dof=False,
)
K_P = ParameterSpec("k_p", 10.0, 0.0, 1e6, "1/s^2", "heading stiffness k_p of (8.23)", per_dof=False)
K_V = ParameterSpec("k_v", 10.0, 0.0, 1e6, "1/s", "heading damping k_v of (8.23)", per_dof=False)
BEARING_MIN = ParameterSpec(
    "bearing_min", 0.01, 1e-6, 10.0, "m", "distance to q^d below which the bearing theta^d is held", per_dof=False
)
GAMMA = ParameterSpec(
    "gamma",
    0.1,
    0.0,
    1e4,
    "kg^2/(N*s)",
    "adaptation gain Gamma of M_hat' = Gamma c^-1 (u' - c' q') . c^-1 r (8.29)",
    per_dof=False,
)

# An unset field takes the plant's own value (`resolve_model`): a built model has mass and yaw_inertia.
MODEL_FIELDS: Fields = {
    "mass": Field("M, the adaptive law's M_hat(0); the plant's if not given", "number", "kg", 0.0),
    "yaw_inertia": Field("I; the plant's if not given", "number", "kg m^2", 1e-9),
    "wheel_radius": Field("a differential drive's wheel radius r; the plant's if not given", "number", "m", 1e-6),
    "half_track": Field(
        "a differential drive's half wheel separation R; the plant's if not given", "number", "m", 1e-6
    ),
}


@dataclass(frozen=True)
class MobileModel:
    """What a formation law knows of its robot: mass, yaw inertia and the wheels of a differential drive.

    `mass` M (kg) is the adaptive law's M_hat(0), `yaw_inertia` I in kg m^2; `wheel_radius` r and
    `half_track` R (m) are both None without wheels.
    """

    mass: float
    yaw_inertia: float
    wheel_radius: float | None = None
    half_track: float | None = None

    @property
    def wheels(self) -> bool:
        return self.wheel_radius is not None


def wheel_torques(tau_qx: float, tau_qy: float, tau_theta: float, theta: float, r: float, half_track: float):
    """The wheel torques (tau_l, tau_r) of (8.47), (8.48) that realize a planar force and a yaw torque.

    Parameters
    ----------
    tau_qx, tau_qy : float
        The law's force along x and y (N).
    tau_theta : float
        The yaw torque (N m), counter-clockwise positive.
    theta : float
        The robot's heading (rad).
    r : float
        The wheel radius (m).
    half_track : float
        Half the wheel separation, R (m).

    Returns
    -------
    tuple of float
        (tau_l, tau_r), N m.
    """
    c, s = math.cos(theta), math.sin(theta)
    force = tau_qx / c if abs(c) >= abs(s) else tau_qy / s
    turn = tau_theta / half_track
    return 0.5 * r * (force - turn), 0.5 * r * (force + turn)


def wrap_angle(a: float) -> float:
    """The angle a wrapped into (-pi, pi].

    Parameters
    ----------
    a : float
        An angle (rad).

    Returns
    -------
    float
        a + 2 pi k in (-pi, pi].
    """
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@dataclass(frozen=True)
class FormationState(LawState):
    """Int(eps_i - eps_{i-1}) per DOF, the held bearing theta^d and the mass per axis.

    The heading's integral stays 0. The bearing (rad) is NaN until the first one. The mass is the
    adaptive law's M_hat on x and y, M otherwise.
    """

    integral: np.ndarray
    bearing: np.ndarray
    mass: np.ndarray


@dataclass(frozen=True, slots=True)
class FormationTerms:
    """What `update` needs of a step: eps_i - eps_{i-1}, the bearing, c^-1 (u' - c' q'), c^-1 r and eps_i."""

    d_eps: np.ndarray
    bearing: float
    accel: np.ndarray
    s: np.ndarray
    eps: np.ndarray


@register_law
class FormationSynchronizationLaw(SynchronizationLaw):
    """Model-based synchronized formation control (8.12) with the heading loop (8.23)."""

    name = "formation_synchronization"
    parameters = (BETA, LAM, K_EPS, K_R, K_P, K_V, BEARING_MIN)
    uses_model = True
    model_fields = MODEL_FIELDS
    theorem = "Theorem 8.1"
    coupling_gain = "beta"
    cross_coupled_error = True

    def __init__(self, index, topology, n_dof=3, gains=None, *, dt: float, model: MobileModel):
        if n_dof != 3:
            raise ValueError(f"law {self.name}: a mobile robot has 3 DOF (x, y, theta), the agent {n_dof}")
        self.model = model
        super().__init__(index, topology, n_dof, gains, dt=dt)

    @classmethod
    def resolve_model(cls, config, plant, robot, q0, x_d0):
        """The model with the plant's own values as defaults: mass and yaw_inertia, and any wheels.

        mass and yaw_inertia come from the plant's inertia diag(M, M, I) at q0, the wheels from a
        differential drive's radius and half track.
        """
        check_fields(config, MODEL_FIELDS, "law.model")
        if not hasattr(plant, "inertia") or getattr(plant, "n_dof", 0) != 3:
            raise ValueError(f"law.model: law {cls.name} runs mobile robots (kind: mobile)")
        inertia = np.diag(plant.inertia(q0))
        resolved = {"mass": float(inertia[0]), "yaw_inertia": float(inertia[2])}
        own = plant.config()
        if own.get("model") == "diff_drive":
            resolved.update(wheel_radius=float(own["wheel_radius_m"]), half_track=float(own["half_track_m"]))
        resolved.update(config)
        return resolved

    @classmethod
    def build_model(cls, config, robot, n_dof):
        """The model of a resolved `law.model` (mass and yaw_inertia given, the wheels both or neither)."""
        model = read_fields(config, MODEL_FIELDS, "law.model")
        for key in ("mass", "yaw_inertia"):
            if model[key] is None:
                raise ValueError(f"law.model.{key}: missing; resolve_model fills it in from the plant")
        if (model["wheel_radius"] is None) != (model["half_track"] is None):
            raise ValueError("law.model.half_track: a differential drive needs both wheel_radius and half_track")
        return MobileModel(**model)

    def initial_state(self) -> FormationState:
        return FormationState(integral=np.zeros(3), bearing=np.full(1, np.nan), mass=np.full(2, self.model.mass))

    def signal(self, state: FormationState, own: AgentState, desired: Desired) -> SyncSignal:
        """e = [x_d - x, y_d - y, wrap(theta^d - theta)]; w = c e and w' on x and y, 0 on the heading."""
        e = desired.x - own.q
        e_dot = desired.x_dot - own.v
        bearing, _ = self.bearing(state, own, desired)
        e[2] = wrap_angle(bearing - own.q[2])
        w = desired.c * e
        w_dot = desired.c_dot * e + desired.c * e_dot
        w[2] = w_dot[2] = 0.0
        return SyncSignal(e=e, w=w, w_dot=w_dot, z=np.zeros(0))

    def bearing(self, state: FormationState, own: AgentState, desired: Desired) -> tuple[float, float]:
        """theta^d and theta^d': the bearing to q^d, or the held one while within bearing_min of q^d.

        Before any bearing is held, the held one is the robot's own heading.

        Parameters
        ----------
        state : FormationState
            The law's state of step k, with the held bearing.
        own : AgentState
            The robot's state [x, y, theta] and its rates.
        desired : Desired
            The robot's desired motion of step k.

        Returns
        -------
        tuple of float
            theta^d (rad) and theta^d' (rad/s); theta^d' is 0 while held.
        """
        dx, dy = desired.x[0] - own.q[0], desired.x[1] - own.q[1]
        d2 = dx * dx + dy * dy
        if d2 <= self.gains.bearing_min[0] ** 2:
            held = state.bearing[0]
            return (own.q[2] if math.isnan(held) else held), 0.0
        ddx, ddy = desired.x_dot[0] - own.v[0], desired.x_dot[1] - own.v[1]
        return math.atan2(dy, dx), (dx * ddy - dy * ddx) / d2

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        g = self.gains
        c, c_dot = desired.c, desired.c_dot
        ref = coupled_reference(
            g.beta,
            g.lam,
            desired,
            own_signal.e,
            desired.x_dot - own.v,
            own_signal,
            state.integral,
            predecessor,
            successor,
        )
        accel = (ref.u_dot[:2] - c_dot[:2] * own.v[:2]) / c[:2]
        s = ref.u[:2] / c[:2] - own.v[:2]
        force = state.mass * accel + g.k_r * s + c[:2] * g.k_eps * ref.d_eps[:2]
        bearing, bearing_rate = self.bearing(state, own, desired)
        torque = self.model.yaw_inertia * (g.k_v[0] * (bearing_rate - own.v[2]) + g.k_p[0] * own_signal.e[2])
        if self.model.wheels:
            tau = np.array(
                wheel_torques(force[0], force[1], torque, own.q[2], self.model.wheel_radius, self.model.half_track)
            )
        else:
            tau = np.array((force[0], force[1], torque))
        return Effort(tau, FormationTerms(d_eps=ref.d_eps, bearing=bearing, accel=accel, s=s, eps=ref.eps))

    def update(self, state: FormationState, effort: Effort) -> FormationState:
        terms = effort.terms
        return FormationState(
            integral=state.integral + self.dt * terms.d_eps,
            bearing=np.full(1, terms.bearing),
            mass=self.adapt(state.mass, terms),
        )

    def adapt(self, mass: np.ndarray, terms: FormationTerms) -> np.ndarray:
        """The mass per axis for step k+1; known, so unchanged, in the model-based law.

        Parameters
        ----------
        mass : numpy.ndarray
            The mass on x and y of step k (kg), (2,).
        terms : FormationTerms
            The terms of step k's effort.

        Returns
        -------
        numpy.ndarray
            The mass of step k+1; here `mass` itself.
        """
        return mass

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        """Theorem 8.1's conditions and the heading loop's k_p, k_v > 0.

        Theorem 8.1: beta, Lambda, K_eps equal on every robot, Lambda > 0, and
        lambda_min(K_r,i) >= lambda_max(M_i (d/dt c_i^-1) c_i) along the plan.
        """
        laws = context.laws
        out = ring_conditions(cls, laws, "robot")
        for i, law in enumerate(laws, start=1):
            out.append(
                Condition(
                    "heading loop (8.23)",
                    "k_p > 0 and k_v > 0",
                    i,
                    min(float(law.gains.k_p[0]), float(law.gains.k_v[0])),
                    0.0,
                    strict=True,
                )
            )
        for i, (law, b) in enumerate(zip(laws, context.check.bounds), start=1):
            out.append(
                Condition(
                    cls.theorem,
                    "lambda_min(K_r) >= lambda_max(M (d/dt c^-1) c) along the plan",
                    i,
                    float(law.gains.k_r[0]),
                    b.task_inertia_rate,
                )
            )
        return out

    def equilibrium_state(self, plant_theta=None) -> FormationState:
        """Integrals zero, the bearing held at the plan's heading (0), the known mass."""
        return FormationState(integral=np.zeros(3), bearing=np.zeros(1), mass=np.full(2, self.model.mass))

    def ring_invariants(self) -> list[np.ndarray]:
        """The x and y rings' integrals sum to zero at every step."""
        return [np.eye(6)[0], np.eye(6)[1]]

    @property
    def regressor(self) -> TranslationMassRegressor:
        """M q''_r of (8.12): the plant's own M is its theta (what an adaptive M_hat settles to)."""
        return TranslationMassRegressor()


@register_law
class AdaptiveFormationSynchronizationLaw(FormationSynchronizationLaw):
    """Adaptive synchronized formation control (8.28)-(8.31): M_hat per axis, starting at the model's mass."""

    name = "adaptive_formation_synchronization"
    parameters = FormationSynchronizationLaw.parameters + (GAMMA,)

    def adapt(self, mass, terms):
        return mass + (self.dt * self.gains.gamma[0]) * terms.accel * terms.s

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        return super().conditions(context) + [
            Condition("(8.29)", "Gamma > 0", i, float(law.gains.gamma[0]), 0.0, strict=True)
            for i, law in enumerate(context.laws, start=1)
        ]

    def equilibrium_state(self, plant_theta=None):
        """As the model-based law's, with M_hat = the plant's M: only there is e = 0 a rest point."""
        state = super().equilibrium_state()
        if plant_theta is None:
            return state
        return FormationState(integral=state.integral, bearing=state.bearing, mass=np.full(2, float(plant_theta[0])))
