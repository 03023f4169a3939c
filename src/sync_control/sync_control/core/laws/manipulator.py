"""Model-based and adaptive cross-coupled synchronization of manipulators (book Ch.4-5).

Agent i, with w_i = c_i e_i published by every agent (c diagonal, one value per task DOF), forms
eps_i, E_i, u_i, r_i = u_i - c_i x_i' and u_i' of (4.7)-(4.11), `sliding.coupled_reference`.
The task-space reference is x'_r = c^-1 u, x''_r = c^-1 (u' - c' x') and c^-1 r = x'_r - x'.
Model-based cross-coupling (4.12) and adaptive synchronization (4.28)-(4.31), (5.13)-(5.16):

    tau_i = Y(q, q', q'_r, q''_r) theta_i + J^T (K_r c^-1 r_i + c_i K_eps (eps_i - eps_{i-1}))
    theta_hat' = Gamma Y^T J^-1 c^-1 r_i = Gamma Y^T (q'_r - q')   (adaptive law only)

with q'_r = J^-1 x'_r and q''_r = J^-1 (x''_r - J' q'_r), `core.tasks`. In joint space J = I
and this is the book's law, Y theta = H c^-1 (u' - c' x') + C c^-1 u + F. The model-based law
uses the true theta; the adaptive law starts from theta_hat(0) and adapts. The independent
adaptive baseline of Figs 4.4, 5.8, 5.12 is the adaptive law with beta = K_eps = 0: Slotine-Li
with c^-1 r = e' + Lambda e.

Only w and w' of the two neighbours enter. On an open chain a missing successor gives eps_i = 0,
a missing predecessor eps_{i-1} = 0. For n = 2 the ring gives eps_2 = -eps_1, so
eps_1 - eps_0 = 2 eps_1.

Int (eps_i - eps_{i-1}) and theta_hat are explicit Euler sums with the control period dt, which
`update` advances from the terms of step k's `effort`; the agents' integrals sum to zero at every
step. If the model gives theta_min or theta_max, theta_hat is clipped into [theta_min, theta_max]
after each step, a projection that is not in the book.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..conditions import Condition
from ..fields import REQUIRED, Field, Fields, check_fields
from ..params import ParameterSpec
from ..regressors import REGRESSORS, Regressor, true_theta
from ..signals import AgentState, Desired, SyncSignal, weighted_errors
from ..tasks import TASKS, SingularConfiguration, TaskPoint
from .base import Effort, LawState, SynchronizationLaw, register_law, ring_conditions
from .sliding import coupled_reference

# The book's gains of the 4-arm simulation (Sec 5.5) as defaults.
BETA = ParameterSpec(
    "beta",
    100.0,
    0.0,
    1e4,
    "1/s",
    "coupling gain beta in E_i = c_i e_i + beta Int(eps_i - eps_{i-1}) (4.8); "
    "the stability proof needs the same value on every agent",
    ring_uniform=True,
)
LAM = ParameterSpec(
    "lam",
    10.0,
    1e-3,
    1e4,
    "1/s",
    "Lambda > 0 in u_i and r_i = E_i' + Lambda E_i (4.10-4.11); "
    "the stability proof needs the same value on every agent",
    ring_uniform=True,
)
K_EPS = ParameterSpec(
    "k_eps",
    1.0,
    0.0,
    1e6,
    "effort/(c^2 * task unit)",
    "K_eps of the coupling term c_i K_eps (eps_i - eps_{i-1}) (4.12); "
    "the stability proof needs the same value on every agent",
    ring_uniform=True,
)
K_R = ParameterSpec(
    "k_r",
    1.0,
    0.0,
    1e6,
    "effort*s/task unit",
    "K_r of the feedback K_r c^-1 r (4.12); Theorem 4.1 needs K_r >= |H d/dt(c^-1) c|",
)
GAMMA = ParameterSpec(
    "gamma",
    0.1,
    0.0,
    1e4,
    "(theta unit)^2/(effort*joint unit)",
    "adaptation gain, Gamma = gamma I in theta_hat' = Gamma Y^T c^-1 r (5.16)",
    per_dof=False,
)

# law.model fields: these, plus each task map's own (tasks.TASKS[...].fields).
# A parameter vector has one number per parameter of the regressor, n_params: a size given when it
# is read.
MODEL_FIELDS: Fields = {
    "regressor": Field(
        "the model's regressor Y (a registered regressor, below)", "choice", choices=REGRESSORS, default=REQUIRED
    ),
    "task": Field(
        "the task coordinates x (a registered task map, below; each adds its own fields)",
        "choice",
        choices=TASKS,
        default="joint",
    ),
    "theta": Field(
        "the model's parameters (the adaptive law's theta_hat(0)), fitted to the arm's URDF if not given",
        "numbers",
        size="n_params",
    ),
    "theta_min": Field("lower bounds that clip theta_hat, if given", "numbers", size="n_params"),
    "theta_max": Field("upper bounds that clip theta_hat, if given", "numbers", size="n_params"),
    "friction": Field("true: the pinocchio regressor adds viscous friction columns", "flag", default=False),
}


@dataclass
class ManipulatorModel:
    """What a manipulator law knows of its arm: the regressor, the task map and theta.

    theta is the model-based law's parameter vector or the adaptive law's theta_hat(0);
    theta_min/theta_max (optional) bound the adaptive estimate.
    """

    regressor: Regressor
    task: object
    theta: np.ndarray
    theta_min: np.ndarray | None = None
    theta_max: np.ndarray | None = None

    @property
    def n_dof(self) -> int:
        return self.regressor.n_dof


def _read(config: Mapping, key: str, bounds: Mapping[str, float] | None = None):
    """The field `key` of `law.model` (MODEL_FIELDS), read."""
    return MODEL_FIELDS[key].read(config, key, "law.model", bounds)


def _check_fields(config) -> None:
    if not isinstance(config, Mapping):
        raise ValueError(f"law.model: expected a mapping, got {type(config).__name__}")
    task = TASKS[_read(config, "task")]
    check_fields(config, {**MODEL_FIELDS, **task.fields}, "law.model", f"task {task.name}")


def task_map(config: Mapping, robot: pin.Model | None, n_dof: int):
    """The task map of a `law.model` mapping, one of `tasks.TASKS`.

    Parameters
    ----------
    config : Mapping
        The `law.model` mapping; its `task` field picks the map, default joint.
    robot : pinocchio.Model or None
        The arm's model from its URDF, which a Cartesian task needs.
    n_dof : int
        The agent's degrees of freedom.

    Returns
    -------
    tasks.JointSpace or tasks.CartesianSpace
        The task map x(q), with `update(q, v)` giving x, x', J, J', J^-1.

    Raises
    ------
    ValueError
        Naming the bad field.
    """
    _check_fields(config)
    task = TASKS[_read(config, "task")]
    try:
        return task.from_config(config, robot, n_dof)
    except ValueError as err:
        message = str(err)
        raise ValueError(message if message.startswith("robot_description") else f"law.model.{message}") from None


def _regressor(config: Mapping, robot: pin.Model | None, n_dof: int) -> Regressor:
    kind = REGRESSORS[_read(config, "regressor")]
    friction = _read(config, "friction")
    try:
        regressor = kind.from_config(robot, n_dof, friction)
    except ValueError as err:
        message = str(err)
        raise ValueError(message if message.startswith("robot_description") else f"law.model.{message}") from None
    if regressor.n_dof != n_dof:
        raise ValueError(f"law.model.regressor: {kind.name} has {regressor.n_dof} DOF, the agent {n_dof}")
    return regressor


def _check_robot(robot: pin.Model | None, n_dof: int, why: str) -> pin.Model:
    if robot is None:
        raise ValueError(f"robot_description: {why} needs the robot's URDF, none was given")
    if robot.nv != n_dof:
        raise ValueError(f"robot_description: the URDF has {robot.nv} joints, the agent {n_dof} DOF")
    return robot


def resolve_model(
    config: Mapping, robot: pin.Model | None, n_dof: int, q0: np.ndarray | None = None, x_d0: np.ndarray | None = None
) -> dict:
    """A `law.model` mapping with every default made explicit, as the agent gets it.

    `base: auto`, for a Cartesian task, places the robot's base so that its frame starts on the
    plan's first point x_d0 at the initial joints q0, as in book Table 5.2. A missing theta becomes
    the robot's own parameters fitted to the regressor.

    Parameters
    ----------
    config : Mapping
        The scenario's `law.model` mapping (`MODEL_FIELDS` and the task's fields).
    robot : pinocchio.Model or None
        The arm's model from its URDF; needed for `base: auto`, a Cartesian task and a missing theta.
    n_dof : int
        The agent's degrees of freedom.
    q0 : numpy.ndarray or None
        The arm's initial joints (rad), for `base: auto`.
    x_d0 : numpy.ndarray or None
        The plan's first point x^d(0) (task units), for `base: auto`.

    Returns
    -------
    dict
        The mapping with `base` and `theta` filled in.

    Raises
    ------
    ValueError
        Naming the bad field.
    """
    _check_fields(config)
    resolved = dict(config)
    if config.get("base") == "auto":
        if config.get("task") != "cartesian" or robot is None or q0 is None or x_d0 is None:
            raise ValueError("law.model.base: auto needs task cartesian on an arm (and its start)")
        task = task_map({**config, "base": [0.0, 0.0, 0.0]}, _check_robot(robot, n_dof, "base auto"), n_dof)
        base = np.zeros(3)
        try:
            base[task.axes] = x_d0 - task.update(q0, np.zeros(n_dof)).x
        except SingularConfiguration as err:
            raise ValueError(
                f"law.model.base: auto places the base by the arm's initial q, which is singular ({err})"
            ) from None
        resolved["base"] = base.tolist()
    else:
        task_map(config, robot, n_dof)
    regressor = _regressor(config, robot, n_dof)
    if "theta" not in config:
        if regressor.name == "axis":
            raise ValueError(f"law.model.theta: required for the axis regressor ({', '.join(regressor.names)})")
        model = _check_robot(robot, n_dof, "law.model without theta")
        try:
            resolved["theta"] = true_theta(regressor, model).tolist()
        except ValueError as err:
            raise ValueError(f"law.model.theta: {err} (robot_description); give theta") from None
    return resolved


def build_model(config: Mapping, robot: pin.Model | None, n_dof: int) -> ManipulatorModel:
    """A ManipulatorModel from a resolved `law.model` mapping.

    Parameters
    ----------
    config : Mapping
        A mapping `resolve_model` gave: regressor, task and the task's fields, theta (required
        here), optionally theta_min, theta_max and friction (`MODEL_FIELDS`).
    robot : pinocchio.Model or None
        The arm's model from its URDF, if it has one.
    n_dof : int
        The agent's degrees of freedom.

    Returns
    -------
    ManipulatorModel
        The regressor, task map, theta and its bounds.

    Raises
    ------
    ValueError
        Naming the bad field.
    """
    if robot is not None:
        _check_robot(robot, n_dof, "the law")
    task = task_map(config, robot, n_dof)
    regressor = _regressor(config, robot, n_dof)
    size = {"n_params": regressor.n_params}
    theta = _read(config, "theta", size)
    if theta is None:
        raise ValueError(f"law.model.theta: missing ({', '.join(regressor.names)}); resolve_model fills it in")
    bounds = [_read(config, key, size) for key in ("theta_min", "theta_max")]
    if bounds[0] is not None and bounds[1] is not None and np.any(bounds[0] > bounds[1]):
        raise ValueError("law.model.theta_min: above theta_max for some parameter")
    return ManipulatorModel(regressor, task, theta, *bounds)


@dataclass(slots=True)
class TaskState(AgentState):
    """A measured state with the task map's value at it (`ModelBasedSynchronizationLaw.observe`)."""

    point: TaskPoint


@dataclass(frozen=True)
class SynchronizationState(LawState):
    """Int_0^t (eps_i - eps_{i-1}) (4.8) and theta (the adaptive law's theta_hat)."""

    integral: np.ndarray
    theta: np.ndarray


@dataclass(frozen=True, slots=True)
class SynchronizationTerms:
    """The values of one step that the state update and the Lyapunov function (4.14) read."""

    y: np.ndarray  # the regressor Y(q, q', q'_r, q''_r)
    s_joint: np.ndarray  # q'_r - q' = J^-1 c^-1 r
    s: np.ndarray  # c^-1 r = x'_r - x'
    eps: np.ndarray  # eps_i
    d_eps: np.ndarray  # eps_i - eps_{i-1}


@register_law
class ModelBasedSynchronizationLaw(SynchronizationLaw):
    """Model-based cross-coupling synchronization (4.12), joint or Cartesian task (module docstring)."""

    name = "model_based_synchronization"
    parameters = (BETA, LAM, K_EPS, K_R)
    uses_model = True
    model_fields = MODEL_FIELDS

    def __init__(self, index, topology, n_dof=1, gains=None, *, dt: float, model: ManipulatorModel):
        if model.n_dof != n_dof:
            raise ValueError(f"law.model: {model.n_dof} DOF, the agent {n_dof}")
        self.model = model
        super().__init__(index, topology, n_dof, gains, dt=dt)

    @classmethod
    def resolve_model(cls, config, plant, robot, q0, x_d0):
        if not config:
            raise ValueError(f"law.model: law {cls.name} needs a model (regressor, task, theta)")
        return resolve_model(config, robot, plant.n_dof, q0, x_d0)

    @classmethod
    def build_model(cls, config, robot, n_dof):
        return build_model(config, robot, n_dof)

    @classmethod
    def task_unit(cls, config, robot, n_dof):
        return task_map(config, robot, n_dof).unit if config else None

    def initial_state(self) -> SynchronizationState:
        return SynchronizationState(integral=np.zeros(self.n_dof), theta=self.model.theta.copy())

    def observe(self, own: AgentState) -> TaskState:
        """The state with the task map's value there, for both phases of the step."""
        return TaskState(own.q, own.v, self.model.task.update(own.q, own.v))

    def task_point(self, own: AgentState) -> TaskPoint:
        """The task map's value at `own`: the one `observe` gave, or evaluated now.

        Parameters
        ----------
        own : AgentState
            The agent's state, a `TaskState` if it came from `observe`.

        Returns
        -------
        tasks.TaskPoint
            x, x', J, J' and J^-1 at the state.
        """
        return own.point if isinstance(own, TaskState) else self.model.task.update(own.q, own.v)

    def signal(self, state: LawState, own: AgentState, desired: Desired) -> SyncSignal:
        point = self.task_point(own)
        e, e_dot = desired.x - point.x, desired.x_dot - point.x_dot
        w, w_dot = weighted_errors(e, e_dot, desired)
        return SyncSignal(e=e, w=w, w_dot=w_dot, z=np.zeros(0))

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        g = self.gains
        c, c_dot = desired.c, desired.c_dot
        point = self.task_point(own)
        x_dot = point.x_dot
        ref = coupled_reference(
            g.beta,
            g.lam,
            desired,
            own_signal.e,
            desired.x_dot - x_dot,
            own_signal,
            state.integral,
            predecessor,
            successor,
        )
        x_r_dot = ref.u / c
        q_r_dot, q_r_ddot = point.joint_reference(x_r_dot, (ref.u_dot - c_dot * x_dot) / c)
        y = self.model.regressor(own.q, own.v, q_r_dot, q_r_ddot)
        s = x_r_dot - x_dot
        tau = y @ state.theta + point.to_joint(g.k_r * s + c * g.k_eps * ref.d_eps)
        return Effort(tau, SynchronizationTerms(y=y, s_joint=q_r_dot - own.v, s=s, eps=ref.eps, d_eps=ref.d_eps))

    def update(self, state: SynchronizationState, effort: Effort) -> SynchronizationState:
        """Int += dt (eps_i - eps_{i-1}); theta by `adapt` (unchanged in the model-based law)."""
        terms = effort.terms
        return SynchronizationState(
            integral=state.integral + self.dt * terms.d_eps, theta=self.adapt(state.theta, terms)
        )

    def adapt(self, theta: np.ndarray, terms: SynchronizationTerms) -> np.ndarray:
        """The parameter vector for step k+1; the model-based law keeps the true theta.

        Parameters
        ----------
        theta : numpy.ndarray
            theta, or the adaptive law's theta_hat, of step k.
        terms : SynchronizationTerms
            The terms of step k's effort.

        Returns
        -------
        numpy.ndarray
            theta of step k+1; here `theta` itself.
        """
        return theta

    theorem = "Theorem 4.1"
    coupling_gain = "beta"
    cross_coupled_error = True

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        """Theorem 4.1: beta, Lambda, K_eps equal on every agent, Lambda > 0, and K_r dominating H (d/dt c^-1) c.

        The last is lambda_min(K_r,i) >= lambda_max(H_i (d/dt c_i^-1) c_i) along the plan, H_i the
        plant's inertia in the space of c^-1 r (`PlantBounds.task_inertia_rate`).
        """
        laws = context.laws
        out = ring_conditions(cls, laws, "agent")
        for i, (law, b) in enumerate(zip(laws, context.check.bounds), start=1):
            out.append(
                Condition(
                    cls.theorem,
                    "lambda_min(K_r) >= lambda_max(H (d/dt c^-1) c) along the plan",
                    i,
                    float(law.gains.k_r.min()),
                    b.task_inertia_rate,
                )
            )
        return out

    @property
    def regressor(self) -> Regressor:
        return self.model.regressor

    def task_inertia(self, inertia: np.ndarray, own: AgentState) -> np.ndarray:
        """J^-T H_q J^-1 for a Cartesian task, H_q itself in joint space."""
        inverse = self.model.task.update(own.q, own.v).inverse
        return inertia if inverse is None else inverse.T @ inertia @ inverse

    def nominal_state(self, desired: Desired, near: AgentState) -> AgentState:
        """q, q' with the task map's x(q) = x^d and x' = x^d' (inverse kinematics from `near`)."""
        q, v = self.model.task.nominal(desired.x, desired.x_dot, near.q)
        return AgentState(q=q, v=v)

    def ring_invariants(self) -> list[np.ndarray]:
        """Each DOF's integral summed over the ring, conserved: sum_i (eps_i - eps_{i-1}) = 0 at every step."""
        return list(np.eye(self.n_dof))


@register_law
class AdaptiveSynchronizationLaw(ModelBasedSynchronizationLaw):
    """Adaptive synchronization (4.28)-(4.31), (5.13)-(5.16): (4.12) with theta_hat, Gamma = gamma I.

    theta_hat(k+1) = theta_hat(k) + dt gamma Y^T (q'_r - q'), clipped to the model's bounds if any.
    """

    name = "adaptive_synchronization"
    parameters = (BETA, LAM, K_EPS, K_R, GAMMA)
    theorem = "Theorem 5.1"

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        """Theorem 4.1's, and Gamma_i = gamma_i I > 0 (the Lyapunov function holds Gamma^-1)."""
        return super().conditions(context) + [
            Condition(cls.theorem, "Gamma > 0", i, float(law.gains.gamma[0]), 0.0, strict=True)
            for i, law in enumerate(context.laws, start=1)
        ]

    def model_covers(self) -> frozenset[str]:
        """A payload changes the arm's parameters, which the estimate adapts to."""
        return frozenset({"payload"})

    def equilibrium_state(self, plant_theta=None):
        """Integrals zero and theta_hat = the plant's theta: only there is e = 0 a rest point."""
        state = self.initial_state()
        return (
            state
            if plant_theta is None
            else SynchronizationState(integral=state.integral, theta=np.array(plant_theta, dtype=float))
        )

    def adapt(self, theta, terms):
        theta = theta + (self.dt * self.gains.gamma[0]) * (terms.y.T @ terms.s_joint)
        lo, hi = self.model.theta_min, self.model.theta_max
        if lo is not None or hi is not None:
            theta = np.clip(theta, lo, hi)
        return theta


def lyapunov_function(inertia, s, eps, integral, beta, lam, k_eps, theta_tilde=None, gamma=None) -> float:
    """V of (4.14), and of (4.33), (5.18) when theta_tilde is given.

        V = sum_i [1/2 s_i^T H_i s_i + 1/2 eps_i^T K_eps eps_i + 1/2 Lambda beta K_eps Int_i^2]
            + sum_i 1/2 theta~_i^T Gamma_i^-1 theta~_i

    Agents are along the first axis of every array, n agents of d task DOF.

    Parameters
    ----------
    inertia : array_like
        H_i, (n, d, d), in the space of s_i = c_i^-1 r_i: the joint inertia in joint space,
        J^-T H_q J^-1 for a Cartesian task.
    s : array_like
        s_i = c_i^-1 r_i, (n, d).
    eps : array_like
        eps_i, (n, d).
    integral : array_like
        Int_i = Int(eps_i - eps_{i-1}), (n, d).
    beta, lam, k_eps : array_like
        The gains, per DOF (d,) or scalars, equal on all agents as the proof needs.
    theta_tilde : array_like or None
        theta~_i = theta_i - theta_hat_i, (n, p), for the adaptive law's V.
    gamma : array_like or None
        gamma_i > 0 with Gamma_i = gamma_i I, (n,); needed with theta_tilde.

    Returns
    -------
    float
        V.

    Raises
    ------
    ValueError
        A gamma_i <= 0 with theta_tilde given.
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
