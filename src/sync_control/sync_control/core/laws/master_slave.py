"""Master-slave adaptive synchronization as a graph law (nonlinear-dynamics paper (22)-(24)).

On the `leader_follower` topology agent 1 is the master and every other agent a slave. One law,
`master_slave_adaptive`, runs on all of them with `core.master_slave.adaptive`'s
`AdaptiveMasterSlaveSynchronization`, the class the offline integrator uses:

- the master tracks its own plan with its known model, Gamma = 0 and P^ the model's theta:
  e = q - q^d, v_r = q^d' - r e, a_r = q^d'' - r e';
- a slave tracks the master. It reads only the master's signal, whose z carries the master's
  measured q_m, q_m' and its reference acceleration a_r,m: the acceleration the master's law
  commands, equal to q_m'' once the master is on its sliding surface. It adapts P^ by (24), an
  explicit Euler step of the control period dt.

The master publishes z = [q, q', a_r], a slave [q, q', 0]: a slave's a_r needs the master's
signal, which arrives after it publishes. e and w of the signal are the plan's, e = x^d - q as in
every law, so the recorded eps_i = w_i - w_1 is the slave's lag behind the master when both follow
the same plan. The law's own error convention is e = q - reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..master_slave.adaptive import AdaptiveMasterSlaveSynchronization
from ..params import ParameterSpec
from ..signals import AgentState, Desired, SyncSignal, tracking_signal
from .base import Effort, LawState, SynchronizationLaw, register_law
from .manipulator import MODEL_FIELDS, ManipulatorModel, build_model, resolve_model, task_map

R = ParameterSpec("r", 5.0, 1e-3, 1e4, "1/s", "r of v_r = q_m' - r e and s = e' + r e (23)")
KP = ParameterSpec("kp", 50.0, 0.0, 1e6, "N m/rad", "K_p of (23)")
KV = ParameterSpec("kv", 10.0, 0.0, 1e6, "N m s/rad", "K_v of (23)")
GAMMA = ParameterSpec(
    "gamma",
    0.1,
    0.0,
    1e4,
    "(theta unit)^2/(N m s)",
    "adaptation gain, Gamma = gamma I in P^' = -Gamma Y^T s (24); the master does not adapt",
    per_dof=False,
)


@dataclass(frozen=True)
class EstimateState(LawState):
    """P^ (the master's stays its model's theta)."""

    theta: np.ndarray


@dataclass(frozen=True, slots=True)
class MasterSlaveTerms:
    """Y and s of one step, which the estimate's update reads."""

    y: np.ndarray
    s: np.ndarray


@register_law
class MasterSlaveAdaptiveLaw(SynchronizationLaw):
    """(23)-(24) on a leader-follower topology (module docstring)."""

    name = "master_slave_adaptive"
    parameters = (R, KP, KV, GAMMA)
    uses_model = True
    model_fields = MODEL_FIELDS
    theorem = "Slotine-Li (paper (22)-(24))"

    def __init__(self, index, topology, n_dof=1, gains=None, *, dt: float, model: ManipulatorModel):
        if topology.kind != "leader_follower":
            raise ValueError(f"topology: law master_slave_adaptive needs leader_follower, got {topology.kind}")
        if model.task.unit is not None and model.task.name != "joint":
            raise ValueError("law.model.task: master_slave_adaptive synchronizes joints (task joint)")
        self.model = model
        super().__init__(index, topology, n_dof, gains, dt=dt)
        g = self.gains
        self.master = index == 1
        self.core = AdaptiveMasterSlaveSynchronization(
            model.regressor, g.r, g.kp, g.kv, np.zeros(1) if self.master else g.gamma
        )

    @classmethod
    def resolve_model(cls, config, plant, robot, q0, x_d0):
        if not config:
            raise ValueError(f"law.model: law {cls.name} needs a model (regressor, theta)")
        return resolve_model(config, robot, plant.n_dof, q0, x_d0)

    @classmethod
    def build_model(cls, config, robot, n_dof):
        return build_model(config, robot, n_dof)

    @classmethod
    def task_unit(cls, config, robot, n_dof):
        return task_map(config, robot, n_dof).unit if config else None

    def initial_state(self) -> EstimateState:
        return EstimateState(theta=self.model.theta.copy())

    def _reference(self, own: AgentState, desired: Desired, leader: SyncSignal | None):
        """(q_ref, q_ref', q_ref''): the plan for the master, the master's published motion for a slave."""
        if self.master:
            return desired.x, desired.x_dot, desired.x_ddot
        n = self.n_dof
        z = leader.z
        return z[:n], z[n : 2 * n], z[2 * n : 3 * n]

    def signal(self, state: EstimateState, own: AgentState, desired: Desired) -> SyncSignal:
        out = tracking_signal(own, desired)
        if self.master:
            _, _, v_r, a_r, _ = self.core.references(own.q, own.v, desired.x, desired.x_dot, desired.x_ddot)
        else:
            a_r = np.zeros(self.n_dof)  # a slave's a_r needs the master's signal, which comes later
        out.z = np.concatenate((own.q, own.v, a_r))
        return out

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        q_ref, v_ref, a_ref = self._reference(own, desired, successor)
        tau, y, s = self.core.torque(own.q, own.v, state.theta, q_ref, v_ref, a_ref)
        return Effort(tau, MasterSlaveTerms(y=y, s=s))

    def update(self, state: EstimateState, effort: Effort) -> EstimateState:
        if self.master:
            return state
        terms = effort.terms
        return EstimateState(theta=state.theta + self.dt * self.core.estimate_rate(terms.y, terms.s))

    @property
    def regressor(self):
        return self.model.regressor

    def equilibrium_state(self, plant_theta=None):
        """P^ = the plant's theta for a slave (only there is e = 0 a rest point); the master's model."""
        if plant_theta is None or self.master:
            return self.initial_state()
        return EstimateState(theta=np.array(plant_theta, dtype=float))

    def model_covers(self) -> frozenset[str]:
        """A slave's payload changes its parameters, which P^ adapts to."""
        return frozenset({"payload"})
