"""What every synchronization law is: gains, an explicit state, and the three calls of a step.

A law runs on one agent and sees only its own state, its own desired motion and the `SyncSignal`s
its neighbours published for the same step. A step has two phases because neighbours need each
other's data, and a state update after them:

    signal(state, own, desired)                       what agent i publishes for step k
    effort(state, own, desired, own_signal, pred, succ)  tau_i of step k and the terms it used
    update(state, effort)                              the law's state for step k+1

All three are pure: the law object holds only its gains and configuration; the state it carries
from step to step (integrals, estimates, remembered neighbour data) is a `LawState` value that the
caller keeps (`core.stepper.AgentStepper`), so it can be read, set, copied and linearized.

Gains are in effort units per state unit: for the Ch.3 motion axes the effort is a motor current
(A) and the state motor rad, so k_p is in A/rad, k_d in A*s/rad and k_h in A*s^2/rad.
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
        """All fields, flattened and concatenated (for linearization)."""
        parts = [np.ravel(getattr(self, f.name)) for f in fields(self)]
        return np.concatenate(parts) if parts else np.zeros(0)

    def from_vector(self, x: np.ndarray) -> LawState:
        """A state of this one's shapes filled from `vector()`'s layout."""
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
    """tau_i of one step and the law's own terms of it, which `update` and analyses read."""

    tau: np.ndarray
    terms: object = None


class SynchronizationLaw(ABC):
    """One agent's decentralized law; subclasses list their gains in `parameters`."""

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

    def __init__(
        self, index: int, topology: Topology, n_dof: int = 1, gains: dict | None = None, *, dt: float | None = None
    ):
        """`dt`: the control period (s), given to laws with `uses_model` or `needs_dt` (`build_law`)."""
        self.index = index
        self.topology = topology
        self.n_dof = n_dof
        self.gains = Gains(self.parameters, n_dof, gains)
        self.dt = dt

    @classmethod
    def resolve_model(cls, config: dict, plant, robot, q0: np.ndarray, x_d0: np.ndarray) -> dict:
        """The agent's `law.model` mapping with every default explicit (laws with `uses_model`);
        `plant` is the agent's plant model (its inertia, config), `robot` its Pinocchio model or None,
        q0 its start and x_d0 the plan's first point. ValueError names the bad field.
        """
        raise ValueError(f"law.model: law {cls.name} takes no model")

    @classmethod
    def build_model(cls, config: dict, robot, n_dof: int):
        """The model object of a resolved `law.model` mapping (what `__init__` takes as model)."""
        raise ValueError(f"law.model: law {cls.name} takes no model")

    @classmethod
    def task_unit(cls, config: dict | None, robot, n_dof: int) -> str | None:
        """The unit of the law's task coordinates when they are not the plant's state (None: they are)."""
        return None

    def observe(self, own: AgentState) -> AgentState:
        """What both phases of a step need of the measured state, computed once per step.

        The stepper keeps it between `signal` and `effort`, so a law stays free of caches. Here the
        state itself; a law with a task map adds the map's value at the state.
        """
        return own

    def initial_state(self) -> LawState:
        """The state at step 0."""
        return Stateless()

    @abstractmethod
    def signal(self, state: LawState, own: AgentState, desired: Desired) -> SyncSignal:
        """Phase 1 of step k: what this agent publishes for its neighbours."""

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

        A neighbour is None only where the topology has none (the ends of an open chain).
        """

    def update(self, state: LawState, effort: Effort) -> LawState:
        """The state for step k+1, from the state of step k and that step's effort."""
        return state

    @classmethod
    def conditions(cls, context) -> list:
        """The conditions of this law's theorem over the ring, evaluated in a
        `guarantees.ConditionContext` (every agent's law, plant bounds, c along the plan).
        """
        return []

    def linearizable(self) -> SynchronizationLaw:
        """This law as the sampled-loop check linearizes it: terms with zero slope almost everywhere
        (a sign function) left out, since central differences across their jump would be wrong.
        """
        return self

    @property
    def regressor(self):
        """The law's model regressor (`core.regressors`), None for a law without a plant model."""
        return None

    def task_inertia(self, inertia: np.ndarray, own: AgentState) -> np.ndarray:
        """The plant's inertia (joint space) in the space the law's sliding variable lives in; here x = q."""
        return inertia

    def equilibrium_state(self, plant_theta: np.ndarray | None = None) -> LawState:
        """The law state of the loop at rest on its plan (e = 0): what the sampled-loop check
        linearizes about. `plant_theta` is the plant's own parameter vector in the law's model, if
        it has one (an adaptive estimate at equilibrium equals it).
        """
        return self.initial_state()

    def nominal_state(self, desired: Desired, near: AgentState) -> AgentState:
        """The agent's state on its desired motion (e = 0, e' = 0), on the branch of `near`: the
        operating point the sampled-loop check linearizes about. Here x = q.
        """
        return AgentState(q=np.array(desired.x, dtype=float), v=np.array(desired.x_dot, dtype=float))

    def ring_invariants(self) -> list[np.ndarray]:
        """Directions d in the law state whose ring sum, sum_i d . s_i, no step changes."""
        return []

    def model_covers(self) -> frozenset[str]:
        """The kinds of plant terms (`guarantees.PlantBounds.outside`) this law's model accounts for."""
        return frozenset()


def ring_conditions(law_cls: type[SynchronizationLaw], laws: list[SynchronizationLaw], members: str) -> list[Condition]:
    """The conditions every Ch.4-8 proof shares: each ring-uniform gain of `law_cls` (beta,
    Lambda, K_eps) equal on every agent (the proof sums over the ring), and Lambda > 0; `members`
    names the agents in the statements ("agent", "axis", "robot").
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
    """`law` with the gains `names` of its sign(.) robust term set to 0 on the DOF whose
    robust_width is 0 (a sign, not a tanh): that term's slope is zero almost everywhere, so the
    sampled-loop check linearizes without it (`linearizable`). `law` itself if every DOF has a width.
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
    """The law `name` for agent `index` with `gains`; raises ValueError naming what is wrong.

    Laws with `uses_model` (Ch.4-5) also need the control period `dt` (s) and a
    `manipulator.ManipulatorModel`, laws with `needs_dt` (Ch.6-7) the period; the others ignore both.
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
