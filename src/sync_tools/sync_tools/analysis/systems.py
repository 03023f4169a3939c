"""Closed loops for the analysis: a planar arm, Stribeck friction and one of the paper's controllers.

A system holds B points, one per sweep value, and gives the vector field of all of them at once,
`rhs(t, x)` with x of shape (B, n_state), for `integrate.strobe`. Its dynamics are the vectorized
`core.planar.PlanarArmBatch`, or with `dynamics="pinocchio"` a plain loop over the points calling
Pinocchio; the two agree to round-off. The OPCL system's `jacobian(i, t, x)` is the variational
matrix of point i from Pinocchio's analytic ABA derivatives and the controller's and friction's
slopes, for the Benettin/QR spectrum.

The arm obeys M(q) q'' + C q' + g = tau - tau_f(q'), with tau the controller's torque and tau_f
the Stribeck friction of `sync_sim.plants.friction`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from sync_control.core.master_slave.goals import HarmonicGoal
from sync_control.core.master_slave.mrac_pd import MRACPD, lyapunov_p
from sync_control.core.master_slave.neuron import MatsuokaOscillator, NeuronController
from sync_control.core.master_slave.opcl import ImprovedOPCL
from sync_control.core.planar import PlanarArmBatch
from sync_control.core.urdf import robot_model
from sync_sim.plants.friction import StribeckFriction

from .config import stack


def arm_model(case: dict) -> pin.Model:
    """The case's arm as its own Pinocchio model with the case's gravity.

    Parameters
    ----------
    case : dict
        A checked case (`config.check_case`).

    Returns
    -------
    pinocchio.Model
        The arm's model, gravity set.
    """
    model = pin.Model(robot_model(case["arm"]["xml"]))
    model.gravity = pin.Motion(np.array(case["arm"]["gravity"], dtype=float), np.zeros(3))
    return model


class PinocchioArm:
    """The plain per-point model: `mass_matrix`, `bias` and `acceleration` of one state by Pinocchio."""

    def __init__(self, model: pin.Model):
        self.model, self.data = model, model.createData()
        self.n_dof = model.nv

    def mass_matrix(self, q):
        """M(q), by CRBA."""
        m = pin.crba(self.model, self.data, q)
        return np.triu(m) + np.triu(m, 1).T

    def bias(self, q, v):
        """C(q, q') q' + g(q), by NLE."""
        return pin.nle(self.model, self.data, q, v)

    def acceleration(self, q, v, tau):
        """q'' of the torque `tau`, by ABA."""
        return pin.aba(self.model, self.data, q, v, tau)


class ArmSystem:
    """What every arm system shares: the arm, friction, the state layout [q, q', xi]."""

    controller_states = 0

    def __init__(self, cases: list[dict], dynamics: str = "batch"):
        if dynamics not in ("batch", "pinocchio"):
            raise ValueError(f"dynamics: {dynamics!r} is not one of 'batch', 'pinocchio'")
        self.cases = cases
        self.dynamics = dynamics
        self.model = arm_model(cases[0])
        self.n = self.model.nv
        self.n_state = 2 * self.n + self.controller_states
        self.batch = PlanarArmBatch(self.model)
        self.pinocchio = PinocchioArm(self.model)
        self.friction = StribeckFriction.of(
            **{
                k: stack(cases, "friction", k)
                for k in ("viscous", "coulomb", "static", "stribeck_velocity", "smoothing")
            }
        )

    def initial_state(self) -> np.ndarray:
        """The points' initial states, shape (B, n_state): the cases' q and v, the controller's own."""
        x = np.zeros((len(self.cases), self.n_state))
        x[:, : self.n] = stack(self.cases, "initial", "q")
        x[:, self.n : 2 * self.n] = stack(self.cases, "initial", "v")
        x[:, 2 * self.n :] = self.controller_initial()
        return x

    def controller_initial(self) -> np.ndarray:
        """The controller states xi of every point at t = 0, zero unless a system says otherwise."""
        return np.zeros((len(self.cases), self.controller_states))

    def restarted(self, x: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The states x, shape (B, n_state), of times t, whole goal periods, as states of t = 0.

        The goal repeats each period, so they are the same states.
        """
        return np.array(x, dtype=float)

    def _accelerate(self, q, v, tau):
        net = tau - self.friction.torque(v)
        if self.dynamics == "batch":
            return self.batch.acceleration(q, v, net)
        return np.array([self.pinocchio.acceleration(q[i], v[i], net[i]) for i in range(len(q))])


class OPCLSystem(ArmSystem):
    """The 2-link arm, or any planar one, under the improved OPCL law (paper §2.2, §4)."""

    def __init__(self, cases: list[dict], dynamics: str = "batch"):
        super().__init__(cases, dynamics)
        c = {k: stack(cases, "controller", k) for k in cases[0]["controller"]}
        self.goal = HarmonicGoal(omega=c["omega"], A=c["A"], B=c["B"], offset=c["offset"], rate=c["rate"])
        self.law = ImprovedOPCL(
            goal=self.goal, model=self.batch, kp=c["kp"], kd=c["kd"], gain=c["gain"], limit=c["limit"]
        )
        self._one = [
            ImprovedOPCL(
                goal=HarmonicGoal(
                    *(
                        np.asarray(f)[i]
                        for f in (self.goal.omega, self.goal.A, self.goal.B, self.goal.offset, self.goal.rate)
                    )
                ),
                model=self.pinocchio,
                kp=c["kp"][i],
                kd=c["kd"][i],
                gain=c["gain"][i],
                limit=c["limit"][i],
            )
            for i in range(len(cases))
        ]
        self._friction_rows = [_friction_row(self.friction, i) for i in range(len(cases))]
        self.period = self.goal.period[:, 0]
        self._table = None

    def prepare(self, steps_per_period: int) -> None:
        """Tabulate the goal and its inverse dynamics at the 2 N half-step phases of a period.

        Only when they repeat from period to period: no rotation, or whole turns per period.
        """
        turns = self.goal.rate * self.period[:, None] / (2.0 * np.pi)
        self._table = None
        if self.dynamics == "batch" and np.all(np.abs(turns - np.round(turns)) < 1e-12):
            phases = np.arange(2 * steps_per_period)[:, None] * (0.5 * self.period / steps_per_period)
            g, g_dot, tau = self.law.open_loop(phases[..., None])
            self._table = (g - self.goal.rate * phases[..., None], g_dot, tau)

    def restarted(self, x: np.ndarray, t: np.ndarray) -> np.ndarray:
        """As `ArmSystem.restarted`, less the goal's turning rate times t.

        A giant rotation's angle has turned with its goal, and the arm is the same 2 pi on.
        """
        out = np.array(x, dtype=float)
        out[:, : self.n] -= self.goal.rate * np.asarray(t, dtype=float)[:, None]
        return out

    def rhs(self, t, x, phase=None):
        """The vector field x' of every point, shape (B, n_state); `phase` indexes the tabulated goal."""
        if self.dynamics == "pinocchio":
            return np.array([self.rhs_point(i, t[i], x[i]) for i in range(len(x))])
        n = self.n
        q, v = x[:, :n], x[:, n:]
        if phase is not None and self._table is not None:
            g0, g_dot, tau_ol = (part[phase % len(part)] for part in self._table)
            g = g0 + self.goal.rate * t[:, None]
            tau = self.law.limited(q, v, g, g_dot, tau_ol)
        else:
            tau = self.law.torque(t[:, None], q, v)
        return np.concatenate((v, self._accelerate(q, v, tau)), axis=1)

    def rhs_point(self, i: int, t: float, x: np.ndarray) -> np.ndarray:
        """The vector field of point i alone, x of shape (n_state,), by Pinocchio.

        It is the plain loop's body, and what DOP853 integrates.
        """
        n = self.n
        q, v = x[:n], x[n:]
        net = self._one[i].torque(t, q, v) - self._friction_rows[i].torque(v)
        return np.concatenate((v, self.pinocchio.acceleration(q, v, net)))

    def jacobian(self, i: int, t: float, x: np.ndarray) -> np.ndarray:
        """d f / d x of point i at (t, x), x of one point, by Pinocchio's ABA derivatives."""
        n = self.n
        q, v = x[:n], x[n:]
        law, friction = self._one[i], self._friction_rows[i]
        tau = law.torque(t, q, v) - friction.torque(v)
        dq, dv = law.torque_slopes(t, q, v)
        dv = dv - friction.slope(v)
        a_q, a_v, minv = pin.computeABADerivatives(self.model, self.pinocchio.data, q, v, tau)
        jac = np.zeros((2 * n, 2 * n))
        jac[:n, n:] = np.eye(n)
        jac[n:, :n] = a_q + minv * dq
        jac[n:, n:] = a_v + minv * dv
        return jac


def _friction_row(friction: StribeckFriction, i: int) -> StribeckFriction:
    """Point i's friction of a batch's (B, n) friction."""
    return StribeckFriction(
        *(
            np.asarray(getattr(friction, f))[i]
            for f in ("viscous", "coulomb", "static", "stribeck_velocity", "smoothing")
        )
    )


class NeuronSystem(ArmSystem):
    """The 2-link arm driven at joint 2 by two mutually inhibiting neurons (paper §2.1)."""

    controller_states = 4

    def __init__(self, cases: list[dict], dynamics: str = "batch"):
        super().__init__(cases, dynamics)
        c = {k: stack(cases, "controller", k)[:, 0] for k in cases[0]["controller"]}
        self.law = NeuronController(
            MatsuokaOscillator(tau_r=c["tau_r"], tau_a=c["tau_a"], beta=c["beta"], w=c["w"], s=c["s"]),
            feedback=c["feedback"],
            torque_gain=c["torque"],
            joint=self.n - 1,
        )
        self.period = np.ones(len(cases))  # no goal: a 1 s window for the integrator and the exponent

    def rhs_point(self, i: int, t: float, x: np.ndarray) -> np.ndarray:
        """The vector field of a one-point system, by batch arithmetic, for DOP853."""
        if len(self.cases) != 1:
            raise ValueError("rhs_point: the neuron system evaluates points one at a time only as a batch of one")
        return self.rhs(np.array([t]), x[None, :])[0]

    def controller_initial(self) -> np.ndarray:
        """The oscillator's initial state for every point."""
        return np.broadcast_to(self.law.oscillator.initial_state(), (len(self.cases), 4)).copy()

    def rhs(self, t, x, phase=None):
        """The vector field x' of every point, shape (B, n_state); the system is autonomous."""
        n = self.n
        q, v, xi = x[:, :n], x[:, n : 2 * n], x[:, 2 * n :]
        tau = self.law.torque(q, xi)
        return np.concatenate((v, self._accelerate(q, v, tau), self.law.rate(q, xi)), axis=1)


class MRACPDSystem(ArmSystem):
    """The 2-link arm, or any planar one, as the slave of per-joint reference models under MRAC-PD.

    The paper's (11)-(15), with r_j = A_j sin(omega t) and the section stroboscopic at r's period.
    xi = (q_m, q_m', k_0, k_1, k_2), all starting at 0.
    """

    def __init__(self, cases: list[dict], dynamics: str = "batch"):
        super().__init__(cases, dynamics)
        self.controller_states = 5 * self.n
        self.n_state = 2 * self.n + self.controller_states
        c = {k: stack(cases, "controller", k) for k in cases[0]["controller"]}
        p = np.array([lyapunov_p(z, w) for z, w in zip(c["zeta"][:, 0], c["omega_n"][:, 0])])
        self.law = MRACPD(
            zeta=c["zeta"],
            omega_n=c["omega_n"],
            rates=np.stack((c["rate_0"], c["rate_1"], c["rate_2"])),
            p=np.stack((p[:, 0, 1], p[:, 1, 1]), axis=-1)[:, None, :],
        )
        self.omega, self.amplitude = c["omega"], c["A"]
        self.period = 2.0 * np.pi / self.omega[:, 0]

    def rhs(self, t, x, phase=None):
        """The vector field x' of every point, shape (B, n_state)."""
        n = self.n
        q, v, q_m, v_m = x[:, :n], x[:, n : 2 * n], x[:, 2 * n : 3 * n], x[:, 3 * n : 4 * n]
        k = x[:, 4 * n :].reshape(len(x), 3, n).transpose(1, 0, 2)
        r = self.amplitude * np.sin(self.omega * t[:, None])
        tau = self.law.torque(r, q, v, k)
        rates = self.law.gain_rates(r, q_m, v_m, q, v).transpose(1, 0, 2).reshape(len(x), 3 * n)
        return np.concatenate(
            (v, self._accelerate(q, v, tau), v_m, self.law.model_acceleration(r, q_m, v_m), rates), axis=1
        )

    def rhs_point(self, i: int, t: float, x: np.ndarray) -> np.ndarray:
        """The vector field of a one-point system, by batch arithmetic, for DOP853."""
        if len(self.cases) != 1:
            raise ValueError("rhs_point: the MRAC-PD system evaluates points one at a time only as a batch of one")
        return self.rhs(np.array([t]), x[None, :])[0]


SYSTEM_CLASSES = {"opcl": OPCLSystem, "neuron": NeuronSystem, "mrac_pd": MRACPDSystem}


def build_system(cases: list[dict], dynamics: str = "batch"):
    """The system of a batch of checked cases.

    Parameters
    ----------
    cases : list of dict
        Checked cases (`config.check_case`), one per point, all of one system and one arm.
    dynamics : str
        "batch" for the vectorized `PlanarArmBatch`, "pinocchio" for a plain loop over the points.

    Returns
    -------
    ArmSystem
        An `OPCLSystem`, `NeuronSystem` or `MRACPDSystem` of B = len(cases) points.
    """
    return SYSTEM_CLASSES[cases[0]["system"]](cases, dynamics)
