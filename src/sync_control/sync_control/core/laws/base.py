"""The interface of every synchronization law: gains, an explicit state and the calls of a step.

A law runs on one agent and sees only its own state, its own desired motion and the `SyncSignal`s
its neighbours published for the same step. Step k has two phases, since neighbours need each
other's data, and a state update after them:

    own = observe(measured)                                the law's view of the state, once per step
    signal(state, own, desired)                            phase 1: what agent i publishes for step k
    effort(state, own, desired, own_signal, pred, succ)    phase 2: tau_i of step k and its terms
    update(state, effort)                                  the law's state for step k+1

The calls are pure. The law object holds only its gains and configuration; the state it carries
from step to step (integrals, estimates, remembered neighbour data) is a `LawState` value that the
caller keeps (`core.stepper.AgentStepper`), so it can be read, set, copied and linearized.

Gains are in effort units per state unit: for the Ch.3 motion axes the effort is a motor current
in A and the state motor rad, so k_p is in A/rad, k_d in A*s/rad and k_h in A*s^2/rad.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from ..conditions import Condition
from ..fields import Fields
from ..params import Gains, ParameterSpec
from ..registry import registrar
from ..signals import AgentState, Desired, SyncSignal
from ..topology import Topology


@dataclass(frozen=True)
class LawState:
    """A law's state between steps: every field a float array, never changed in place."""

    def vector(self) -> np.ndarray:
        """All fields, flattened and concatenated in declaration order, for linearization.

        Returns
        -------
        numpy.ndarray
            The state as one float vector (empty for a `Stateless` law).
        """
        parts = [np.ravel(getattr(self, f.name)) for f in fields(self)]
        return np.concatenate(parts) if parts else np.zeros(0)

    def from_vector(self, x: np.ndarray) -> LawState:
        """A state with this one's field shapes, filled from a vector in `vector()`'s layout.

        Parameters
        ----------
        x : numpy.ndarray
            A vector of this state's size, as `vector` lays it out.

        Returns
        -------
        LawState
            A new state of this one's type.
        """
        values, start = {}, 0
        for f in fields(self):
            shape = np.shape(getattr(self, f.name))
            size = int(np.prod(shape))
            values[f.name] = np.array(x[start : start + size], dtype=float).reshape(shape)
            start += size
        return type(self)(**values)


@dataclass(frozen=True)
class Stateless(LawState):
    """The state of a law that keeps none (PD)."""


@dataclass(frozen=True, slots=True)
class Effort:
    """tau_i of one step and the law's own terms of it, which `update` and analyses read.

    `tau` has one entry per actuator of the plant (n_dof, or a differential drive's two wheels);
    `terms` is law-specific, None for a law that needs none.
    """

    tau: np.ndarray
    terms: object = None


class SynchronizationLaw(ABC):
    """One agent's decentralized law; subclasses list their gains in `parameters`.

    Parameters
    ----------
    index : int
        The agent, 1-based.
    topology : Topology
        The agents' graph (ring, open chain or leader-follower).
    n_dof : int
        The agent's degrees of freedom, the length of every per-DOF array.
    gains : dict or None
        Gain values by name, a number or one per DOF; the `parameters` defaults fill the rest.
    dt : float or None
        The control period (s), given to laws with `uses_model` or `needs_dt` (`build_law`).

    Raises
    ------
    ValueError
        A gain that is unknown or outside its range.
    """

    name: ClassVar[str]
    parameters: ClassVar[tuple[ParameterSpec, ...]]
    # Laws that need the plant model and the control period take keyword arguments dt and model;
    # laws that need only the control period (an integral of their own) take dt.
    uses_model: ClassVar[bool] = False
    needs_dt: ClassVar[bool] = False
    # The fields of its `law.model` mapping (laws with `uses_model`), which `resolve_model` checks.
    model_fields: ClassVar[Fields] = {}
    # The gain that weighs the coupling (alpha in Ch.3, beta in Ch.4-5), whose largest stable value
    # the sampled-loop check reports.
    coupling_gain: ClassVar[str | None] = None
    # Whether the law drives the cross-coupled error E_i = c_i e_i + beta Int(eps_i - eps_{i-1})
    # (4.8, 8.8), beta its coupling gain: the planner's error rule then judges c_i^-1 E_i.
    cross_coupled_error: ClassVar[bool] = False

    def __init__(
        self, index: int, topology: Topology, n_dof: int = 1, gains: dict | None = None, *, dt: float | None = None
    ):
        self.index = index
        self.topology = topology
        self.n_dof = n_dof
        self.gains = Gains(self.parameters, n_dof, gains)
        self.dt = dt

    @classmethod
    def resolve_model(cls, config: dict, plant, robot, q0: np.ndarray, x_d0: np.ndarray) -> dict:
        """The agent's `law.model` mapping with every default explicit, for laws with `uses_model`.

        Called once when a scenario is built, before `build_model`.

        Parameters
        ----------
        config : dict
            The scenario's `law.model` mapping for the agent, possibly empty.
        plant : object
            The agent's plant model (sync_sim): `n_dof`, `config()`, and `inertia(q)` where it has one.
        robot : pinocchio.Model or None
            The agent's robot model from its URDF, if it has one.
        q0 : numpy.ndarray
            The agent's initial position (state units).
        x_d0 : numpy.ndarray
            The plan's first desired point x^d(0) for the agent (task units).

        Returns
        -------
        dict
            The resolved mapping, which travels in the run's spec.

        Raises
        ------
        ValueError
            Naming the bad field; here always, since the law takes no model.
        """
        raise ValueError(f"law.model: law {cls.name} takes no model")

    @classmethod
    def build_model(cls, config: dict, robot, n_dof: int):
        """The model object of a resolved `law.model` mapping, which `__init__` takes as `model`.

        Parameters
        ----------
        config : dict
            A mapping `resolve_model` gave.
        robot : pinocchio.Model or None
            The agent's robot model from its URDF, if it has one.
        n_dof : int
            The agent's degrees of freedom.

        Returns
        -------
        object
            The law's model, e.g. a `manipulator.ManipulatorModel`.

        Raises
        ------
        ValueError
            Naming the bad field; here always, since the law takes no model.
        """
        raise ValueError(f"law.model: law {cls.name} takes no model")

    @classmethod
    def task_unit(cls, config: dict | None, robot, n_dof: int) -> str | None:
        """The unit of the law's task coordinates when they are not the plant's state.

        Parameters
        ----------
        config : dict or None
            The resolved `law.model` mapping, or None without one.
        robot : pinocchio.Model or None
            The agent's robot model from its URDF, if it has one.
        n_dof : int
            The agent's degrees of freedom.

        Returns
        -------
        str or None
            The unit of x and e, such as "m"; None when the task coordinates are the state's.
        """
        return None

    def observe(self, own: AgentState) -> AgentState:
        """What both phases of a step need of the measured state, computed once per step.

        Called at the start of step k, before `signal`; the stepper passes the result as `own` to
        `signal` and `effort` of the same step, so a law stays free of caches. Here the state
        itself; a law with a task map adds the map's value at the state.

        Parameters
        ----------
        own : AgentState
            The agent's measured q, v of step k (state units).

        Returns
        -------
        AgentState
            The state, possibly a subclass carrying more (`manipulator.TaskState`).
        """
        return own

    def initial_state(self) -> LawState:
        """The law's state at step 0.

        Returns
        -------
        LawState
            Here `Stateless`; laws with integrals or estimates return theirs at their start values.
        """
        return Stateless()

    @abstractmethod
    def signal(self, state: LawState, own: AgentState, desired: Desired) -> SyncSignal:
        """Phase 1 of step k: what this agent publishes for its neighbours.

        Parameters
        ----------
        state : LawState
            The law's state of step k.
        own : AgentState
            The agent's state of step k, as `observe` gave it.
        desired : Desired
            The agent's desired motion x^d, x^d', x^d'' and coupling c, c', c'' of step k.

        Returns
        -------
        SyncSignal
            e = x^d - x, w = c e, w' = c' e + c e' (task coordinates) and the law's own z.
        """

    @abstractmethod
    def effort(
        self,
        state: LawState,
        own: AgentState,
        desired: Desired,
        own_signal: SyncSignal,
        predecessor: SyncSignal | None,
        successor: SyncSignal | None,
    ) -> Effort:
        """Phase 2 of step k: tau_i, given the neighbours' signals of step k.

        Parameters
        ----------
        state : LawState
            The law's state of step k, the one `signal` had.
        own : AgentState
            The agent's state of step k, as `observe` gave it.
        desired : Desired
            The agent's desired motion and coupling of step k.
        own_signal : SyncSignal
            What `signal` returned for step k.
        predecessor, successor : SyncSignal or None
            The signals of step k of the topology's predecessor and successor of agent i: i-1 and
            i+1 on a ring or chain, the leader as a follower's successor. A virtual or abandoned
            neighbour stands in with w = 0, by the stepper's rule. None only where the topology has
            no such neighbour: the ends of an open chain, a follower's predecessor, the leader's
            neighbours.

        Returns
        -------
        Effort
            tau_i of step k (effort units, one per actuator) and the terms `update` reads.
        """

    def update(self, state: LawState, effort: Effort) -> LawState:
        """The law's state for step k+1, from the state of step k and that step's effort.

        Integrals and estimates advance by one explicit Euler step of the control period dt.

        Parameters
        ----------
        state : LawState
            The law's state of step k.
        effort : Effort
            What `effort` returned for step k.

        Returns
        -------
        LawState
            The state of step k+1; here `state` unchanged.
        """
        return state

    @classmethod
    def conditions(cls, context) -> list:
        """The conditions of this law's theorem over the ring, each `lhs >= rhs` with its margin.

        Parameters
        ----------
        context : guarantees.ConditionContext
            Every agent's law (in agent order), the topology, and the check data: the plants'
            bounds, c and c' along the plan and the desired motion's peaks.

        Returns
        -------
        list of Condition
            One entry per condition, per agent and DOF where it is per agent; here none.
        """
        return []

    def linearizable(self) -> SynchronizationLaw:
        """The law as the sampled-loop check linearizes it, without terms of zero slope almost everywhere.

        A sign function is such a term: central differences across its jump would be wrong.

        Returns
        -------
        SynchronizationLaw
            A law of the same class; here `self`.
        """
        return self

    @property
    def regressor(self):
        """The law's model regressor (`core.regressors`), None for a law without a plant model."""
        return None

    def task_inertia(self, inertia: np.ndarray, own: AgentState) -> np.ndarray:
        """The plant's joint-space inertia in the space of the law's sliding variable c^-1 r.

        Parameters
        ----------
        inertia : numpy.ndarray
            The plant's inertia H_q(q), n_dof x n_dof, at `own`.
        own : AgentState
            The agent's state.

        Returns
        -------
        numpy.ndarray
            The inertia in task space; here `inertia` itself, as x = q.
        """
        return inertia

    def equilibrium_state(self, plant_theta: np.ndarray | None = None) -> LawState:
        """The law's state of the loop at rest on its plan, e = 0, which the sampled-loop check linearizes about.

        Parameters
        ----------
        plant_theta : numpy.ndarray or None
            The plant's own parameters in the law's regressor, if the law has one; an adaptive
            estimate at equilibrium equals them.

        Returns
        -------
        LawState
            Here `initial_state()`.
        """
        return self.initial_state()

    def nominal_state(self, desired: Desired, near: AgentState) -> AgentState:
        """The agent's state on its desired motion, e = 0 and e' = 0, which the sampled-loop check linearizes about.

        Parameters
        ----------
        desired : Desired
            The desired motion at the operating point.
        near : AgentState
            A state near it, which picks the branch of an inverse kinematics.

        Returns
        -------
        AgentState
            q = x^d and v = x^d' here, as x = q.
        """
        return AgentState(q=np.array(desired.x, dtype=float), v=np.array(desired.x_dot, dtype=float))

    def ring_invariants(self) -> list[np.ndarray]:
        """Directions d in the law state whose ring sum, sum_i d . s_i, no step changes.

        The sampled-loop check takes them out of the closed loop's spectrum.

        Returns
        -------
        list of numpy.ndarray
            Vectors in `LawState.vector()`'s layout; here none.
        """
        return []

    def model_covers(self) -> frozenset[str]:
        """The kinds of plant terms (`guarantees.PlantBounds.outside`) this law's model accounts for.

        Returns
        -------
        frozenset of str
            Such as "payload" for an adaptive law; here none.
        """
        return frozenset()


def ring_conditions(law_cls: type[SynchronizationLaw], laws: list[SynchronizationLaw], members: str) -> list[Condition]:
    """The conditions every Ch.4-8 proof shares: each ring-uniform gain equal on every agent, and Lambda > 0.

    The ring-uniform gains are beta, Lambda and K_eps: the proof sums over the ring.

    Parameters
    ----------
    law_cls : type
        The law's class, a `SynchronizationLaw` with `theorem` and a gain `lam`.
    laws : list of SynchronizationLaw
        Every agent's law.
    members : str
        What the agents are called in the statements: "agent", "axis" or "robot".

    Returns
    -------
    list of Condition
        One per ring-uniform gain, then Lambda > 0.
    """
    out = []
    for spec in law_cls.parameters:
        if spec.ring_uniform:
            values = np.array([getattr(law.gains, spec.name) for law in laws])
            out.append(
                Condition(
                    law_cls.theorem,
                    f"{spec.name} equal on every {members}: 0 >= its spread",
                    None,
                    0.0,
                    float(values.max() - values.min()),
                    uniform=True,
                )
            )
    out.append(
        Condition(
            law_cls.theorem, "Lambda > 0", None, min(float(law.gains.lam.min()) for law in laws), 0.0, strict=True
        )
    )
    return out


def without_sign_terms(law: SynchronizationLaw, names: tuple[str, ...]) -> SynchronizationLaw:
    """`law` with the gains of its sign(.) robust term set to 0 on the DOF whose robust_width is 0.

    There the term is a sign, not a tanh, with zero slope almost everywhere, so the sampled-loop
    check linearizes without it (`linearizable`).

    Parameters
    ----------
    law : SynchronizationLaw
        A law with a gain `robust_width`.
    names : tuple of str
        The gains of its robust term.

    Returns
    -------
    SynchronizationLaw
        A shallow copy with those gains changed, or `law` itself if every DOF has a width > 0.
    """
    width = law.gains.robust_width
    if np.all(width > 0.0):
        return law
    clone = copy.copy(law)
    values = law.gains.as_dict()
    for name in names:
        values[name] = np.where(width > 0.0, getattr(law.gains, name), 0.0).tolist()
    clone.gains = Gains(law.parameters, law.n_dof, values if law.n_dof > 1 else {k: v[0] for k, v in values.items()})
    return clone


LAWS: dict[str, type[SynchronizationLaw]] = {}


# Class decorator: make a law buildable by its `name` (scenario `law.name`).
register_law = registrar(LAWS)


def build_law(
    name: str, index: int, topology: Topology, n_dof: int, gains: dict, *, dt: float | None = None, model=None
) -> SynchronizationLaw:
    """The law `name` for agent `index` with `gains`.

    Parameters
    ----------
    name : str
        The law's registered name, a key of `LAWS` (scenario `law.name`).
    index : int
        The agent, 1-based.
    topology : Topology
        The agents' graph (ring, open chain or leader-follower).
    n_dof : int
        The agent's degrees of freedom.
    gains : dict
        Gain values by name; the law's defaults fill the rest.
    dt : float or None
        The control period (s); needed by laws with `uses_model` or `needs_dt`, ignored by the others.
    model : object
        The law's model from `build_model`, needed by laws with `uses_model`, ignored by the others.

    Returns
    -------
    SynchronizationLaw
        The agent's law.

    Raises
    ------
    ValueError
        Naming what is wrong: an unknown name, a missing model or dt, or a gain.
    """
    law = LAWS.get(name)
    if law is None:
        raise ValueError(f"law.name: {name!r} is not one of {', '.join(sorted(LAWS))}")
    extra = {}
    if law.uses_model and model is None:
        raise ValueError(f"law.model: law {name} needs a model (regressor, task, theta)")
    if law.uses_model or law.needs_dt:
        if dt is None or not dt > 0:
            raise ValueError(f"dt: law {name} needs the control period dt > 0, got {dt!r}")
        extra = {"dt": dt, "model": model} if law.uses_model else {"dt": dt}
    try:
        return law(index, topology, n_dof, gains, **extra)
    except ValueError as err:
        raise ValueError(f"law.gains (agent {index}): {err}") from None
