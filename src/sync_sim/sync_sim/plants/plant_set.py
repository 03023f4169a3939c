"""All agents' plants over one control period: `SimSpec` says what the sim integrates, `PlantSet` does it.

The sim node and the in-process reference both step through `PlantSet.step` and read
`PlantSet.measured`, so they compute identical numbers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sync_control.core.specs import freeze

from .base import Plant, PlantSpec, build_plant
from .disturbances import (
    ActuatorFault,
    Disturbance,
    EffortPulse,
    ForcePulse,
    build_disturbances,
    disturbance_at,
    efficiency_at,
)
from .integrators import INTEGRATORS, TANGENTS
from .sensors import Encoder, EncoderSpec


@dataclass(frozen=True)
class SimSpec:
    """What the sim integrates: every agent's plant, the disturbances, the integrator, the clock, the sensors.

    `sensors` holds, per agent, its `EncoderSpec` or None for the exact state; empty, as in a spec
    written before sensors, it means none on any agent.
    """

    plants: tuple[PlantSpec, ...]
    disturbances: tuple[Mapping, ...]
    integrator: str
    substeps: int
    dt_ns: int
    steps: int
    mode: str
    lockstep_timeout: float
    # Realtime watch: the largest command delay (steps) the check found stable (None: unchecked),
    # and the share of a window of steps beyond it that makes the run DEGRADED.
    command_delay_limit: int | None = None
    delay_window_steps: int = 200
    delay_fraction: float = 0.05
    # Realtime safe reaction (scenario faults.hold_after_s): the sim holds every plant where it is
    # and fails the run once an agent's newest command is this old, or the watch above has found
    # too many commands too old for this long, rather than integrate a stale loop on.
    hold_after_s: float = 2.0
    sensors: tuple[EncoderSpec | None, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "plants", tuple(self.plants))
        object.__setattr__(self, "sensors", tuple(self.sensors))
        object.__setattr__(self, "disturbances", freeze(self.disturbances))

    @property
    def dt(self) -> float:
        """The control period in s."""
        return self.dt_ns * 1e-9


class PlantSet:
    """All agents' plants, their states, and one control period of integration.

    The models of a class that offers `batch(models)`, the axes, mobile robots and P-R-R sliders,
    are integrated as one stack: their states are stacked row by row in agent order and the
    integrator runs once on the stack. The others, the arms, whose Pinocchio dynamics take one
    model at a time, are integrated one by one. `q`, `v` and `applied` stay lists with one array
    per agent, which callers read and may rebind; a stacked agent's entries are rows of that step's
    new arrays, so a state kept from an earlier step is never overwritten.

    In a `coupled` batch, the P-R-R manipulator whose sliders are one mechanism, the rows act on one
    another: an agent's inertia, bounds, parameters and one-period Jacobians depend on the other
    rows' states. `inertia`, `bounds`, `true_parameters` and `linearize` answer them for every
    agent, from the mechanism for a coupled one.

    `q`, `v` are the plants' true states, in state units and per s; what the controllers see is
    `measured(i)`. `applied` is each agent's effort delivered over the last period, sat(eta tau + d)
    at its start.

    Parameters
    ----------
    plants : list of Plant
        The agents' plants, in agent order; each starts at its q0, v0.
    pulses : list
        The disturbances (`build_disturbances`): `EffortPulse`, `ForcePulse` and `ActuatorFault`.
    integrator : str
        A name of `integrators.INTEGRATORS`, rk4 or semi_implicit_euler.
    substeps : int
        The integrator's steps per control period.
    encoders : list of Encoder or None, optional
        Per agent its `Encoder` or None, the exact state; None for no encoder on any agent.
    """

    def __init__(
        self,
        plants: list[Plant],
        pulses: list[Disturbance],
        integrator: str = "rk4",
        substeps: int = 4,
        encoders: list[Encoder | None] | None = None,
    ):
        self.plants = plants
        self.pulses = [p for p in pulses if isinstance(p, EffortPulse)]
        self.faults = [p for p in pulses if isinstance(p, ActuatorFault)]
        # Per agent: its force pulses with the frame resolved to Pinocchio's index once.
        self.forces = [
            [
                (p, plant.model.frame_id(p.frame or plant.model.ee_frame))
                for p in pulses
                if isinstance(p, ForcePulse) and p.agent == i
            ]
            for i, plant in enumerate(plants, start=1)
        ]
        self.integrate = INTEGRATORS[integrator]
        self.tangent = TANGENTS[integrator]
        self.substeps = substeps
        self.q = [p.q0.copy() for p in plants]
        self.v = [p.v0.copy() for p in plants]
        # The effort the drives delivered over the last period (sat(eta tau + d) at its start).
        self.applied = [np.zeros(p.n_effort) for p in plants]
        self.encoders = encoders or [None] * len(plants)
        self._encoded = [(i, e) for i, e in enumerate(self.encoders) if e is not None]
        stacks: dict[tuple[type, int], list[int]] = {}
        self._alone = []
        for i, plant in enumerate(plants):
            if hasattr(plant.model, "batch"):
                stacks.setdefault((type(plant.model), plant.n_dof), []).append(i)
            else:
                self._alone.append(i)
        # Per stack: its agents (0-based), its batch, and the (row, agent) pairs that have a fault or
        # an effort pulse at all, so that a step looks up eta and d only for those.
        self._stacks = [
            (
                rows,
                plants[rows[0]].model.batch([plants[i].model for i in rows]),
                [(j, i) for j, i in enumerate(rows) if any(f.agent == i + 1 for f in self.faults)],
                [(j, i) for j, i in enumerate(rows) if any(p.agent == i + 1 for p in self.pulses)],
            )
            for rows in stacks.values()
        ]
        # Per agent of a coupled batch: (its stack's agents, its row there, the batch).
        self._coupled = {
            i: (rows, j, batch)
            for rows, batch, _, _ in self._stacks
            if getattr(batch, "coupled", False)
            for j, i in enumerate(rows)
        }

    @classmethod
    def from_spec(cls, spec: SimSpec) -> PlantSet:
        """The plant set of a run's spec, as the sim node and the in-process reference build it.

        Parameters
        ----------
        spec : SimSpec
            The run's sim spec; its dt is the encoders' period.

        Returns
        -------
        PlantSet
            Every plant at its initial state, with the spec's disturbances, integrator and encoders.
        """
        plants = [build_plant(p) for p in spec.plants]
        encoders = [None if s is None else Encoder(s, p.q0, p.v0, spec.dt) for s, p in zip(spec.sensors, plants)]
        return cls(plants, build_disturbances(spec.disturbances), spec.integrator, spec.substeps, encoders)

    def measured(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Agent i's state as its controller sees it: its encoders' reading, or the true state.

        Parameters
        ----------
        i : int
            The agent, 0-based.

        Returns
        -------
        tuple of numpy.ndarray
            (q, v) in state units, and per s. With a sensor, what its encoders read at the end of
            the last step, the exact initial state at step 0: arrays the next step rewrites, so
            copy them to keep.
        """
        encoder = self.encoders[i]
        return (self.q[i], self.v[i]) if encoder is None else (encoder.q, encoder.v)

    def _inputs(self, i: int, t: float):
        """Agent i's (0-based) actuator efficiency, disturbance and active end-effector forces at t."""
        model = self.plants[i].model
        eta = efficiency_at(self.faults, i + 1, t) if self.faults else 1.0
        d = disturbance_at(self.pulses, i + 1, t, model.n_effort) if self.pulses else 0.0
        return eta, d, [(frame_id, np.array(p.force)) for p, frame_id in self.forces[i] if p.active(t)]

    def step(self, t: float, dt: float, efforts: list[np.ndarray]) -> None:
        """Advance every plant from t to t + dt with its effort held, the disturbances taken at t.

        A faulty agent's drives get eta tau, then + d, then saturated. An end-effector force is held
        over the period too; its joint torque J_v(q)^T f follows q at every integrator stage. Then
        `applied` holds the delivered efforts, and the encoders have read the new true positions,
        over the spec's period (`from_spec`'s dt).

        Parameters
        ----------
        t : float
            The period's start (s).
        dt : float
            The control period (s).
        efforts : list of numpy.ndarray
            Per agent its command tau, one entry per actuator (effort units).
        """
        for stack in self._stacks:
            self._step_stack(*stack, t, dt, efforts)
        for i in self._alone:
            model, tau = self.plants[i].model, efforts[i]
            eta, d, forces = self._inputs(i, t)
            if eta != 1.0:
                tau = eta * np.asarray(tau, dtype=float)
            self.applied[i] = np.array(model.applied_effort(tau, d), dtype=float, ndmin=1)
            extra = (forces,) if forces else ()

            def accel(tk, q, v, model=model, tau=tau, d=d, extra=extra):
                return model.acceleration(tk, q, v, tau, d, *extra)

            self.q[i], self.v[i] = self.integrate(accel, t, self.q[i], self.v[i], dt, self.substeps)
        for i, encoder in self._encoded:
            encoder.read(self.q[i])

    def _step_stack(
        self,
        rows: list[int],
        batch,
        faulted: list[tuple[int, int]],
        pulsed: list[tuple[int, int]],
        t: float,
        dt: float,
        efforts: list[np.ndarray],
    ) -> None:
        """`step` for the agents `rows` of one batch: (m, n_effort) efforts, (m, n_dof) states."""
        m = len(rows)
        tau = np.array([efforts[i] for i in rows], dtype=float).reshape(m, batch.n_effort)
        for j, i in faulted:
            # With no fault active eta = 1, and 1.0 x == x exactly: the row is left as it was.
            tau[j] *= efficiency_at(self.faults, i + 1, t)
        d = 0.0
        if pulsed:
            d = np.zeros_like(tau)
            for j, i in pulsed:
                d[j] = disturbance_at(self.pulses, i + 1, t, batch.n_effort)
        u = batch.applied_effort(tau, d)
        q = np.array([self.q[i] for i in rows], dtype=float).reshape(m, batch.n_dof)
        v = np.array([self.v[i] for i in rows], dtype=float).reshape(m, batch.n_dof)
        q, v = self.integrate(batch.acceleration(u), t, q, v, dt, self.substeps)
        for i, u_i, q_i, v_i in zip(rows, u, q, v):
            self.applied[i], self.q[i], self.v[i] = u_i, q_i, v_i

    def diverged(self, k: int) -> str | None:
        """Why the plants' states after step k cannot go on, one not being finite, or None.

        Parameters
        ----------
        k : int
            The step just taken, for the message.

        Returns
        -------
        str or None
            The reason, from a coupled batch's `failure` or naming the agent whose state blew up;
            None while every state is finite.
        """
        if np.isfinite(np.concatenate(self.q + self.v)).all():  # one check of every state, each step
            return None
        for _, batch, _, _ in self._stacks:
            if getattr(batch, "failure", None):
                return f"diverged at step {k}: {batch.failure}"
        for i, (q, v) in enumerate(zip(self.q, self.v), start=1):
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                return f"diverged at step {k}: the state of agent {i} is not finite (its plant blew up)"
        return None

    def linearize(
        self, t: float, dt: float, efforts: list[np.ndarray], disturbed: bool = True
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per agent, (Phi, Gamma) of one period from t at the current states, with `efforts` held.

        d[q; v](t + dt) = Phi d[q; v](t) + Gamma d(tau): the exact Jacobians of the map that `step`'s
        integrator and substeps make of the period. They take the drives unsaturated, and so does a
        coupled batch's nominal motion. A coupled batch is linearized whole; each of its agents gets its own block,
        the other rows' deviations zero. The states are not changed.

        Parameters
        ----------
        t : float
            The period's start (s).
        dt : float
            The period (s), which may differ from the run's.
        efforts : list of numpy.ndarray
            Per agent its command tau, held over the period.
        disturbed : bool
            Whether the disturbances and faults active at t enter; False linearizes the loop alone.

        Returns
        -------
        list of tuple of numpy.ndarray
            Per agent (Phi, Gamma): Phi 2 n_dof x 2 n_dof and Gamma 2 n_dof x n_effort, the state
            ordered [q; v].
        """
        out, coupled = [], {}
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            if i in self._coupled:
                rows, j, batch = self._coupled[i]
                if id(batch) not in coupled:
                    coupled[id(batch)] = self._linearize_coupled(rows, batch, t, dt, efforts, disturbed)
                phi, gamma = coupled[id(batch)]
                m = len(rows)
                out.append((phi[np.ix_([j, m + j], [j, m + j])], gamma[np.ix_([j, m + j], [j])]))
                continue
            model, (eta, d, forces) = plant.model, self._inputs(i, t) if disturbed else (1.0, 0.0, [])
            extra = (forces,) if forces else ()
            # The drives get eta tau; eta = 1 leaves every number as it was (1.0 x == x exactly).
            delivered = eta * np.asarray(tau, dtype=float)
            q, v = np.atleast_1d(self.q[i]).astype(float), np.atleast_1d(self.v[i]).astype(float)

            def accel(tk, qk, vk, model=model, delivered=delivered, d=d, extra=extra):
                return np.atleast_1d(model.acceleration(tk, qk, vk, delivered, d, *extra))

            def jacobian(tk, qk, vk, model=model, delivered=delivered, d=d, extra=extra, eta=eta):
                return _input_scaled(model.acceleration_jacobian(tk, qk, vk, delivered, d, *extra), eta)

            _, _, phi, gamma = self.tangent(
                accel,
                jacobian,
                t,
                q,
                v,
                dt,
                self.substeps,
                model.n_effort,
            )
            out.append((phi, gamma))
        return out

    def _linearize_coupled(self, rows: list[int], batch, t: float, dt: float, efforts, disturbed: bool):
        """(Phi, Gamma) of a coupled batch's whole period (2m x 2m, 2m x m: [q rows; v rows])."""
        inputs = [self._inputs(i, t) if disturbed else (1.0, 0.0, []) for i in rows]
        eta = np.array([e for e, _, _ in inputs])
        d = np.array([float(np.asarray(x).reshape(-1)[0]) for _, x, _ in inputs])
        u = eta * np.array([np.asarray(efforts[i], dtype=float).reshape(-1)[0] for i in rows]) + d
        q = np.array([self.q[i] for i in rows], dtype=float).reshape(-1)
        v = np.array([self.v[i] for i in rows], dtype=float).reshape(-1)
        accel = batch.acceleration(u.reshape(-1, 1))

        def jacobian(tk, qk, vk):
            a_q, a_v, a_u = batch.jacobian(qk, vk, u)
            return a_q, a_v, a_u * eta

        _, _, phi, gamma = self.tangent(
            lambda tk, qk, vk: accel(tk, qk, vk).reshape(-1), jacobian, t, q, v, dt, self.substeps, len(rows)
        )
        return phi, gamma

    def inertia(self, i: int, q: list) -> np.ndarray:
        """Agent i's inertia matrix with the agents at q.

        Parameters
        ----------
        i : int
            The agent, 0-based.
        q : list of numpy.ndarray
            Every agent's position, one array per agent: a coupled agent's inertia depends on the
            others'.

        Returns
        -------
        numpy.ndarray
            n_dof x n_dof in effort units per state unit/s^2; for a coupled slider its 1 x 1
            diagonal entry.
        """
        if i in self._coupled:
            rows, j, batch = self._coupled[i]
            return batch.inertia(np.array([q[k] for k in rows], dtype=float).reshape(-1))[j : j + 1, j : j + 1]
        return self.plants[i].model.inertia(q[i])

    def bounds(self, paths: list[np.ndarray]) -> list[dict]:
        """Per agent, what the theorems' conditions need of its plant along the agents' paths.

        Parameters
        ----------
        paths : list of numpy.ndarray
            Per agent its sampled path, (samples, n_dof) in state units.

        Returns
        -------
        list of dict
            Per agent: `inertia_min` and `inertia_max`, the range of each diagonal entry of its
            inertia along the path, and `viscous_min` and `viscous_max`, its viscous coefficients,
            tuples of one per DOF; `outside`, a dict naming with a line of text each the plant's
            terms the checked model leaves out, such as gravity, Coulomb friction or a drive limit.
        """
        out, done = [None] * len(self.plants), {}
        for i, plant in enumerate(self.plants):
            if i in self._coupled:
                rows, j, batch = self._coupled[i]
                if id(batch) not in done:
                    done[id(batch)] = batch.bounds([paths[k] for k in rows])
                out[i] = done[id(batch)][j]
            else:
                out[i] = plant.model.bounds(paths[i])
        return out

    def true_parameters(self, i: int, regressor) -> np.ndarray:
        """Agent i's own theta in `regressor`'s parameters, at the current states.

        Parameters
        ----------
        i : int
            The agent, 0-based.
        regressor : object
            A regressor of `sync_control.core.regressors`, known by its `name`.

        Returns
        -------
        numpy.ndarray
            The plant's true theta; for a coupled slider [H_ii, C] of the axis regressor, H_ii its
            diagonal inertia at the current states.

        Raises
        ------
        ValueError
            If the plant has no parameters in that regressor.
        """
        if i not in self._coupled:
            return self.plants[i].model.true_parameters(regressor)
        if regressor.name != "axis":
            raise ValueError(f"a slider of a coupled mechanism has no parameters in the {regressor.name} regressor")
        h = self.inertia(i, self.q)
        return np.array([float(h[0, 0]), self._coupled[i][2].mechanism.drive.C])


def _input_scaled(jacobians, eta: float):
    """(d acc/dq, d acc/dv, d acc/d(eta tau) eta): the input column per commanded effort."""
    a_q, a_v, a_u = jacobians
    return a_q, a_v, eta * a_u
