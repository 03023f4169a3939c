"""Model-based and adaptive cross-coupled synchronization of manipulators (book Ch.4-5).

Agent i, with w_i = c_i e_i published by every agent (c diagonal, one value per task DOF):

    eps_i = w_i - w_{i+1},  eps_{i-1} = w_{i-1} - w_i                          (4.7/5.7)
    E_i = c_i e_i + beta Int_0^t (eps_i - eps_{i-1})                          (4.8/5.8)
    E_i' = c_i' e_i + c_i e_i' + beta (eps_i - eps_{i-1})                     (4.9)
    u_i = c_i x_id' + c_i' e_i + beta (eps_i - eps_{i-1}) + Lambda E_i        (4.10/5.10)
    r_i = u_i - c_i x_i' = E_i' + Lambda E_i                                  (4.11/5.11)
    u_i' = c_i' x_id' + c_i x_id'' + c_i'' e_i + c_i' e_i' + beta (eps_i' - eps_{i-1}') + Lambda E_i'

The task-space reference is x'_r = c^-1 u, x''_r = c^-1 (u' - c' x') and c^-1 r = x'_r - x'.
Model-based cross-coupling (4.12) and adaptive synchronization (4.28-4.31, 5.13-5.16):

    tau_i = Y(q, q', q'_r, q''_r) theta_i + J^T (K_r c^-1 r_i + c_i K_eps (eps_i - eps_{i-1}))
    theta_hat' = Gamma Y^T J^-1 c^-1 r_i = Gamma Y^T (q'_r - q')   (adaptive law only)

with q'_r = J^-1 x'_r, q''_r = J^-1 (x''_r - J' q'_r) (tasks.py); J = I in joint space, where
this is the book's law letter for letter (Y theta = H c^-1 (u' - c' x') + C c^-1 u + F). The
model-based law uses the true theta; the adaptive law starts from theta_hat(0) and adapts. The
independent adaptive baseline (Figs 4.4, 5.8, 5.12) is the adaptive law with beta = K_eps = 0,
which is plain Slotine-Li with c^-1 r = e' + Lambda e.

Cartesian adaptation: the closed loop is H_q s' + C_q s + J^T K_r J s + J^T c K_eps (eps_i -
eps_{i-1}) = Y theta~ with s = q'_r - q' = J^-1 c^-1 r, and V (5.18) with the kinetic term
1/2 s^T H_q s has V' containing s^T Y theta~ - theta~^T Gamma^-1 theta_hat', which cancels for
theta_hat' = Gamma Y^T s = Gamma Y^T J^-1 c^-1 r: the digest's reading, kept.

Only w and w' of the two neighbours enter (eps' = w' - w'_{i+1}); no other neighbour data. On an
open chain eps_n := 0: a missing successor gives eps_i = 0, a missing predecessor eps_{i-1} = 0.
For n = 2 the ring gives eps_2 = -eps_1, so eps_1 - eps_0 = 2 eps_1 (the book's "eps = e1 - e2"
leaves the factor open; the ring definition, for which the proof holds, is kept).

Discrete time: the integral Int (eps_i - eps_{i-1}) and theta_hat are explicit Euler steps with
the control period dt on the sampled signals, updated in effort() after tau of step k is computed.
Since sum_i (eps_i - eps_{i-1}) = 0 at every step, the agents' integrals still sum to zero.

Projection (an engineering addition, not in the book; off unless the model gives theta_min or
theta_max): after each step theta_hat is clipped into [theta_min, theta_max]. With Gamma = gamma I
that is the projection in the Gamma^-1 metric onto a box, which does not increase
theta~^T Gamma^-1 theta~ when the true theta lies in the box, so the Lyapunov argument survives.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .laws import LAWS, SynchronizationLaw
from .params import ParameterSpec
from .regressors import (AxisRegressor, CrsA460Regressor, PinocchioRegressor, Regressor,
                         TwoLinkPlanarRegressor, true_theta)
from .signals import AgentState, Desired, SyncSignal, weighted_errors
from .tasks import CartesianSpace, JointSpace

# The book's gains of the 4-arm simulation (Sec 5.5) as defaults.
BETA = ParameterSpec("beta", 100.0, 0.0, 1e4, "1/s",
                     "coupling gain beta in E_i = c_i e_i + beta Int(eps_i - eps_{i-1}) (4.8); "
                     "the stability proof needs the same value on every agent", ring_uniform=True)
LAM = ParameterSpec("lam", 10.0, 1e-3, 1e4, "1/s",
                    "Lambda > 0 in u_i and r_i = E_i' + Lambda E_i (4.10-4.11); "
                    "the stability proof needs the same value on every agent", ring_uniform=True)
K_EPS = ParameterSpec("k_eps", 1.0, 0.0, 1e6, "effort/(c^2 * task unit)",
                      "K_eps of the coupling term c_i K_eps (eps_i - eps_{i-1}) (4.12); "
                      "the stability proof needs the same value on every agent", ring_uniform=True)
K_R = ParameterSpec("k_r", 1.0, 0.0, 1e6, "effort*s/task unit",
                    "K_r of the feedback K_r c^-1 r (4.12); Theorem 4.1 needs K_r >= |H d/dt(c^-1) c|")
GAMMA = ParameterSpec("gamma", 0.1, 0.0, 1e4, "(theta unit)^2/(effort*joint unit)",
                      "adaptation gain, Gamma = gamma I in theta_hat' = Gamma Y^T c^-1 r (5.16)", per_dof=False)

REGRESSORS = ("axis", "two_link_planar", "crs_a460", "pinocchio")
TASKS = ("joint", "cartesian")
_FIELDS = ("regressor", "task", "frame", "axes", "base", "theta", "theta_min", "theta_max", "friction",
           "singular_tolerance")


@dataclass
class ManipulatorModel:
    """What a manipulator law knows of its arm: the regressor, the task map and theta.

    theta is the model-based law's parameter vector or the adaptive law's theta_hat(0);
    theta_min/theta_max (optional) bound the adaptive estimate.
    """

    regressor: Regressor
    task: JointSpace | CartesianSpace
    theta: np.ndarray
    theta_min: np.ndarray | None = None
    theta_max: np.ndarray | None = None

    @property
    def n_dof(self) -> int:
        return self.regressor.n_dof


def _numbers(config: Mapping, key: str, length: int) -> np.ndarray | None:
    if key not in config:
        return None
    value = config[key]
    if (not isinstance(value, (list, tuple)) or len(value) != length
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
            or not all(np.isfinite(value))):
        raise ValueError(f"law.model.{key}: expected {length} finite numbers, got {value!r}")
    return np.array(value, dtype=float)


class _Robot:
    """The agent's URDF parsed on first use, once, with its joint count checked against n_dof."""

    def __init__(self, robot_description: str | None, n_dof: int):
        self.description, self.n_dof = robot_description, n_dof
        self._model: pin.Model | None = None

    def model(self, why: str) -> pin.Model:
        if self._model is None:
            if not self.description:
                raise ValueError(f"robot_description: {why} needs the robot's URDF, none was given")
            try:
                self._model = pin.buildModelFromXML(self.description)
            except ValueError:
                raise ValueError("robot_description: not a valid URDF model") from None
        return self._model

    def checked_model(self, why: str) -> pin.Model:
        """model(), refusing a URDF whose joint count is not the agent's DOF."""
        model = self.model(why)
        if model.nv != self.n_dof:
            raise ValueError(f"robot_description: the URDF has {model.nv} joints, the agent {self.n_dof} DOF")
        return model


def build_model(config: Mapping, robot_description: str | None, n_dof: int) -> ManipulatorModel:
    """A ManipulatorModel from a scenario's `law.model` mapping; ValueError names the bad field.

    Fields: regressor (axis | two_link_planar | crs_a460 | pinocchio), task (joint | cartesian,
    default joint), frame, axes, base (cartesian: the frame, world components, base position),
    theta (default: the robot_description's own values, fitted to the regressor; required for
    axis), theta_min, theta_max (projection bounds, default none), friction (pinocchio only:
    viscous columns), singular_tolerance (cartesian, default 1e-3).
    """
    if not isinstance(config, Mapping):
        raise ValueError(f"law.model: expected a mapping, got {type(config).__name__}")
    unknown = sorted(set(config) - set(_FIELDS))
    if unknown:
        raise ValueError(f"law.model: unknown field(s) {', '.join(unknown)}; allowed: {', '.join(_FIELDS)}")
    kind = config.get("regressor")
    friction = config.get("friction", False)
    if not isinstance(friction, bool):
        raise ValueError(f"law.model.friction: expected true or false, got {friction!r}")
    if friction and kind != "pinocchio":
        raise ValueError("law.model.friction: only the pinocchio regressor takes viscous columns "
                         "(crs_a460 has its own fv1..fv3)")
    robot = _Robot(robot_description, n_dof)
    dof = {"two_link_planar": 2, "crs_a460": 3}.get(kind, n_dof)
    if kind == "axis":
        regressor: Regressor = AxisRegressor(n_dof)
    elif kind == "two_link_planar":
        regressor = TwoLinkPlanarRegressor()
    elif kind == "crs_a460":
        regressor = CrsA460Regressor()
    elif kind == "pinocchio":
        regressor = PinocchioRegressor(robot.model("regressor pinocchio"), friction)
        dof = regressor.n_dof
    else:
        raise ValueError(f"law.model.regressor: {kind!r} is not one of {', '.join(REGRESSORS)}")
    if dof != n_dof:
        raise ValueError(f"law.model.regressor: {kind} has {dof} DOF, the agent {n_dof}")

    task_kind = config.get("task", "joint")
    if task_kind == "joint":
        extra = sorted({"frame", "axes", "base", "singular_tolerance"} & set(config))
        if extra:
            raise ValueError(f"law.model.{extra[0]}: only for task cartesian")
        task: JointSpace | CartesianSpace = JointSpace(n_dof)
    elif task_kind == "cartesian":
        model = robot.checked_model("task cartesian")
        frame = config.get("frame")
        if not isinstance(frame, str):
            raise ValueError(f"law.model.frame: task cartesian needs a frame name, got {frame!r}")
        axes = config.get("axes", list(range(n_dof)))
        if not isinstance(axes, (list, tuple)) or any(isinstance(a, bool) or not isinstance(a, int) for a in axes):
            raise ValueError(f"law.model.axes: expected a list of world axes (0, 1, 2), got {axes!r}")
        base = _numbers(config, "base", 3)
        tolerance = config.get("singular_tolerance", 1e-3)
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)):
            raise ValueError(f"law.model.singular_tolerance: expected a number in [0, 1), got {tolerance!r}")
        try:
            task = CartesianSpace(model, frame, axes, np.zeros(3) if base is None else base, float(tolerance))
        except ValueError as err:
            raise ValueError(f"law.model.{err}") from None
    else:
        raise ValueError(f"law.model.task: {task_kind!r} is not one of {', '.join(TASKS)}")

    theta = _numbers(config, "theta", regressor.n_params)
    if theta is None:
        if kind == "axis":
            raise ValueError(f"law.model.theta: required for the axis regressor ({', '.join(regressor.names)})")
        model = robot.checked_model("law.model without theta")
        try:
            theta = true_theta(regressor, model)
        except ValueError as err:
            raise ValueError(f"law.model.theta: {err} (robot_description); give theta") from None
    bounds = [_numbers(config, key, regressor.n_params) for key in ("theta_min", "theta_max")]
    if bounds[0] is not None and bounds[1] is not None and np.any(bounds[0] > bounds[1]):
        raise ValueError("law.model.theta_min: above theta_max for some parameter")
    return ManipulatorModel(regressor, task, theta, *bounds)


class ModelBasedSynchronizationLaw(SynchronizationLaw):
    """Model-based cross-coupling synchronization (4.12), joint or Cartesian task (module docstring)."""

    name = "model_based_synchronization"
    parameters = (BETA, LAM, K_EPS, K_R)
    uses_model = True

    def __init__(self, index, topology, n_dof=1, gains=None, *, dt: float, model: ManipulatorModel):
        if model.n_dof != n_dof:
            raise ValueError(f"law.model: {model.n_dof} DOF, the agent {n_dof}")
        self.dt = dt
        self.model = model
        super().__init__(index, topology, n_dof, gains)

    def reset(self) -> None:
        self.integral = np.zeros(self.n_dof)
        self.theta = self.model.theta.copy()
        self._state_seen: AgentState | None = None
        self._x_dot = np.zeros(self.n_dof)
        self._terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _task_velocity(self, own: AgentState) -> np.ndarray:
        """x' of `own`, updating the task map (J, J') unless signal() already did for this state."""
        if own is not self._state_seen:
            self._x, self._x_dot = self.model.task.update(own.q, own.v)
            self._state_seen = own
        return self._x_dot

    def signal(self, own: AgentState, desired: Desired) -> SyncSignal:
        x_dot = self._task_velocity(own)
        e, e_dot = desired.x - self._x, desired.x_dot - x_dot
        w, w_dot = weighted_errors(e, e_dot, desired)
        return SyncSignal(e=e, w=w, w_dot=w_dot, z=np.zeros(0))

    def effort(self, own, desired, own_signal, predecessor, successor):
        g, task = self.gains, self.model.task
        c, c_dot = desired.c, desired.c_dot
        x_dot = self._task_velocity(own)
        e, w, w_dot = own_signal.e, own_signal.w, own_signal.w_dot
        e_dot = desired.x_dot - x_dot
        eps = w - successor.w if successor is not None else np.zeros(self.n_dof)
        eps_dot = w_dot - successor.w_dot if successor is not None else 0.0
        d_eps = eps - (predecessor.w - w if predecessor is not None else 0.0)
        d_eps_dot = eps_dot - (predecessor.w_dot - w_dot if predecessor is not None else 0.0)
        big_e = w + g.beta * self.integral
        big_e_dot = w_dot + g.beta * d_eps
        u = c * desired.x_dot + c_dot * e + g.beta * d_eps + g.lam * big_e
        u_dot = (c_dot * desired.x_dot + c * desired.x_ddot + desired.c_ddot * e + c_dot * e_dot
                 + g.beta * d_eps_dot + g.lam * big_e_dot)
        x_r_dot = u / c
        q_r_dot, q_r_ddot = task.joint_reference(x_r_dot, (u_dot - c_dot * x_dot) / c)
        y = self.model.regressor(own.q, own.v, q_r_dot, q_r_ddot)
        s = x_r_dot - x_dot
        tau = y @ self.theta + task.to_joint(g.k_r * s + c * g.k_eps * d_eps)
        self._terms = (s, eps, self.integral)
        self.adapt(y, q_r_dot - own.v)
        self.integral = self.integral + self.dt * d_eps
        return tau

    def adapt(self, y: np.ndarray, s_joint: np.ndarray) -> None:
        """Update theta after step k (the model-based law keeps the true theta)."""

    def lyapunov_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(c^-1 r_i, eps_i, Int(eps_i - eps_{i-1})) as used by the last effort(), for `lyapunov_function`."""
        if self._terms is None:
            raise RuntimeError("lyapunov_terms: no effort() computed since reset()")
        return self._terms


class AdaptiveSynchronizationLaw(ModelBasedSynchronizationLaw):
    """Adaptive synchronization (4.28-4.31, 5.13-5.16): (4.12) with theta_hat, Gamma = gamma I.

    theta_hat(k+1) = theta_hat(k) + dt gamma Y^T (q'_r - q'), clipped to the model's bounds if any.
    `theta` holds theta_hat.
    """

    name = "adaptive_synchronization"
    parameters = (BETA, LAM, K_EPS, K_R, GAMMA)

    def adapt(self, y, s_joint):
        self.theta = self.theta + (self.dt * self.gains.gamma[0]) * (y.T @ s_joint)
        lo, hi = self.model.theta_min, self.model.theta_max
        if lo is not None or hi is not None:
            self.theta = np.clip(self.theta, lo, hi)


def lyapunov_function(inertia, s, eps, integral, beta, lam, k_eps, theta_tilde=None, gamma=None) -> float:
    """V of (4.14), and of (4.33/5.18) when theta_tilde (= theta - theta_hat) is given:

        V = sum_i [1/2 s_i^T H_i s_i + 1/2 eps_i^T K_eps eps_i + 1/2 Lambda beta K_eps Int_i^2]
            + sum_i 1/2 theta~_i^T Gamma_i^-1 theta~_i

    Per agent i (first axis): inertia H_i (n, d, d) in the space of s_i = c_i^-1 r_i (the joint
    inertia in joint space; J^-T H_q J^-1 for a Cartesian task), eps_i and Int_i = Int(eps_i -
    eps_{i-1}) (n, d); beta, lam, k_eps per DOF (d,) or scalars, equal on all agents as the proof
    needs; gamma (n,) > 0 with Gamma_i = gamma_i I.
    """
    s, eps, integral = (np.asarray(a, dtype=float) for a in (s, eps, integral))
    k_eps = np.asarray(k_eps, dtype=float)
    v = 0.5 * np.einsum("ni,nij,nj->", s, np.asarray(inertia, dtype=float), s)
    v += 0.5 * np.sum(k_eps * eps**2) + 0.5 * np.sum(np.asarray(lam) * np.asarray(beta) * k_eps * integral**2)
    if theta_tilde is not None:
        gamma = np.asarray(gamma, dtype=float)
        if not np.all(gamma > 0):
            raise ValueError(f"lyapunov_function: gamma must be > 0 with theta_tilde, got {gamma.tolist()}")
        v += 0.5 * np.sum(np.asarray(theta_tilde, dtype=float) ** 2 / gamma[:, None])
    return float(v)


LAWS.update({law.name: law for law in (ModelBasedSynchronizationLaw, AdaptiveSynchronizationLaw)})
