"""Whether a run is inside its guarantees: the theorems' conditions and the sampled loop's stability.

Two checks, both on the law code the agents run:

1. Conditions. Each law class declares its theorem's conditions (`SynchronizationLaw.conditions`),
   evaluated with every agent's gains, the plant bounds over the run's path (`PlantBounds`) and
   the coupling c, c' along the plan (`CheckSpec.coupling`).
2. The sampled loop. `closed_loop` linearizes plants, laws and the ring exchange, with steps of
   delay on neighbour data and on commands, about the loop's equilibrium at operating points
   along the plan (`sync_tools.check` builds them). A point is stable when no eigenvalue leaves
   the unit circle by more than `NEUTRAL`, once the conserved directions the laws declare (the
   ring's summed integrals) are taken out.

Discontinuous terms (sign(E') in (3.26), `SynchronizationLaw.linearizable`) and saturation are
not linearized; the run-time watch (`core.monitor`) reports what they do.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .conditions import Condition
from .laws import SynchronizationLaw
from .signals import AgentState, Desired, SyncSignal
from .specs import AgentSpec, build_stepper, freeze, thaw
from .topology import Topology

NEUTRAL = 1e-6
"""How far an eigenvalue's modulus may lie from 1 and count as a neutral mode, not an unstable one."""


@dataclass(frozen=True)
class PlantBounds:
    """One agent's plant over the run's path, as the theorems' conditions use it.

    Parameters
    ----------
    inertia_min, inertia_max : tuple of float
        The range of the inertia matrix's diagonal, per DOF.
    viscous_min, viscous_max : tuple of float
        The range of the viscous coefficient, per DOF.
    outside : mapping
        Plant terms the theorems' plant models leave out: kind -> one line on it.
    task_inertia_rate : float
        The largest lambda_max(sym(H_s diag(-c'/c))) along the path, H_s the inertia in the law's
        task space (Theorems 4.1, 5.1).
    """

    inertia_min: tuple[float, ...]
    inertia_max: tuple[float, ...]
    viscous_min: tuple[float, ...]
    viscous_max: tuple[float, ...]
    outside: Mapping = field(default_factory=dict)
    task_inertia_rate: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "outside", freeze(self.outside))


@dataclass(frozen=True)
class AgentPoint:
    """One agent at an operating point.

    Parameters
    ----------
    q, v : tuple of float
        The plant's state.
    law_state : tuple of float
        The law's state (`LawState.vector`).
    desired : tuple of tuple of float
        x, x_dot, x_ddot, c, c_dot, c_ddot.
    phi, gamma : tuple of tuple of float
        The plant's one-period Jacobians: [q; v](k+1) = Phi [q; v](k) + Gamma tau(k), linearized.
    velocity_estimate : tuple of float
        For an agent measured through encoders, (g, r) of the velocity its law sees,
        v^_k = g (q_k - q_{k-1}) + r v^_{k-1}, g in 1/s; empty for the exact velocity.
    """

    q: tuple[float, ...]
    v: tuple[float, ...]
    law_state: tuple[float, ...]
    desired: tuple[tuple[float, ...], ...]
    phi: tuple[tuple[float, ...], ...]
    gamma: tuple[tuple[float, ...], ...]
    velocity_estimate: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for name in ("q", "v", "law_state", "desired", "phi", "gamma"):
            object.__setattr__(self, name, freeze(np.asarray(getattr(self, name), dtype=float)))
        object.__setattr__(self, "velocity_estimate", tuple(float(x) for x in self.velocity_estimate))


@dataclass(frozen=True)
class OperatingPoint:
    """All agents at step k of the plan, at the loop's equilibrium there."""

    k: int
    agents: tuple[AgentPoint, ...]


@dataclass(frozen=True)
class CheckSpec:
    """What the checks need besides the laws.

    Parameters
    ----------
    points : tuple of OperatingPoint
        The operating points along the plan.
    bounds : tuple of PlantBounds
        Per agent.
    coupling, coupling_rate : array_like
        c and c' along the plan, samples x agents x DOF.
    neighbour_delay_steps, command_delay_steps : int
        The delays the run must tolerate on neighbour data and on commands (steps; 0 in lockstep).
    max_delay_steps : int
        How far the delay scans of `stable_delays` go.
    reference_failure : str or None
        How the in-process run of the scenario failed; None if it finished.
    reference_steps : int
        The steps of the in-process run.
    allow_unproven : tuple of str
        The scenario's allow_unproven: a violation that starts with one of these may stand
        ("" allows all).
    motion : array_like
        Per agent the largest |x^d'| and |x^d''| along the plan, agents x 2 x DOF.
    """

    points: tuple[OperatingPoint, ...]
    bounds: tuple[PlantBounds, ...]
    coupling: tuple[tuple[tuple[float, ...], ...], ...]
    coupling_rate: tuple[tuple[tuple[float, ...], ...], ...]
    neighbour_delay_steps: int = 0
    command_delay_steps: int = 0
    max_delay_steps: int = 4
    reference_failure: str | None = None
    reference_steps: int = 0
    allow_unproven: tuple[str, ...] = ()
    motion: tuple[tuple[tuple[float, ...], ...], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "motion", freeze(np.asarray(self.motion, dtype=float)))
        object.__setattr__(self, "coupling", freeze(np.asarray(self.coupling, dtype=float)))
        object.__setattr__(self, "coupling_rate", freeze(np.asarray(self.coupling_rate, dtype=float)))
        object.__setattr__(self, "allow_unproven", tuple(self.allow_unproven))

    @property
    def delays(self) -> tuple[int, int]:
        """The run's delays (steps): neighbour data, commands."""
        return self.neighbour_delay_steps, self.command_delay_steps

    def allowed(self, violation: str) -> bool:
        """Whether the scenario's allow_unproven lets a violation stand.

        Parameters
        ----------
        violation : str
            A line of `CheckReport.violations`.

        Returns
        -------
        bool
            True if it starts with one of `allow_unproven`.
        """
        return any(violation.startswith(prefix) for prefix in self.allow_unproven)


@dataclass(frozen=True)
class SampledMargin:
    """The sampled loop's stability over the operating points, at one pair of delays.

    Parameters
    ----------
    delays : tuple of int
        Neighbour data and command delays (steps).
    rho : float
        The largest |eigenvalue| outside the neutral band over the points; 0 if there is none.
    k : int
        The step of the point where it is.
    unstable_points : int
        How many points had an eigenvalue of modulus beyond 1 + NEUTRAL.
    points : int
        How many points were checked.
    neutral : int
        The number of neutral modes at the worst point.
    """

    delays: tuple[int, int]
    rho: float
    k: int
    unstable_points: int
    points: int
    neutral: int

    @property
    def stable(self) -> bool:
        """Whether no point had an eigenvalue beyond 1 + NEUTRAL."""
        return self.unstable_points == 0

    def describe(self) -> str:
        """The margin as one line of the report.

        Returns
        -------
        str
            The delays, the spectral radius, its step, the neutral modes and the verdict.
        """
        verdict = "stable" if self.stable else f"UNSTABLE at {self.unstable_points} of {self.points} points"
        neutral = f", {self.neutral} neutral mode(s)" if self.neutral else ""
        delay = (
            ""
            if self.delays == (0, 0)
            else (f", neighbour data {self.delays[0]} and commands {self.delays[1]} step(s) old")
        )
        return f"sampled loop{delay}: spectral radius {self.rho:.6f} (worst at step {self.k}{neutral}): {verdict}"


def _signal_vector(s: SyncSignal) -> np.ndarray:
    return np.concatenate((s.e, s.w, s.w_dot, s.z))


def _signal_from(vec: np.ndarray, n: int, nz: int) -> SyncSignal:
    return SyncSignal(e=vec[:n], w=vec[n : 2 * n], w_dot=vec[2 * n : 3 * n], z=vec[3 * n : 3 * n + nz])


def _desired(values) -> Desired:
    x, x_dot, x_ddot, c, c_dot, c_ddot = (np.array(v, dtype=float) for v in values)
    return Desired(x=x, x_dot=x_dot, x_ddot=x_ddot, c=c, c_dot=c_dot, c_ddot=c_ddot)


class _Agent:
    """One agent's law at one operating point as functions of vectors, for central differences."""

    def __init__(self, law: SynchronizationLaw, point: AgentPoint):
        self.law = law.linearizable()
        self.m = law.n_dof
        self.template = law.initial_state()
        self.desired = _desired(point.desired)
        self.x0 = np.concatenate((point.q, point.v, point.law_state))
        own = self.signal(self.x0)
        self.nz = own.z.size
        # tau's size: the plant's actuators (a differential drive's two wheels for three DOF)
        self.ne = self.law.effort(
            self.template.from_vector(np.asarray(point.law_state, dtype=float)),
            self.split(self.x0)[0],
            self.desired,
            own,
            own,
            own,
        ).tau.size

    def split(self, x: np.ndarray):
        m = self.m
        return AgentState(q=x[:m].copy(), v=x[m : 2 * m].copy()), self.template.from_vector(x[2 * m :])

    def signal(self, x: np.ndarray) -> SyncSignal:
        own, state = self.split(x)
        return self.law.signal(state, own, self.desired)

    def step(self, x: np.ndarray, pred: SyncSignal | None, succ: SyncSignal | None) -> np.ndarray:
        """[tau; next law state] from this agent's x and its neighbours' signals."""
        own, state = self.split(x)
        sig = self.law.signal(state, own, self.desired)
        effort = self.law.effort(state, own, self.desired, sig, pred, succ)
        return np.concatenate((effort.tau, self.law.update(state, effort).vector()))


def _jacobian(f, x0: np.ndarray) -> np.ndarray:
    """Central differences of f at x0, step 1e-6 relative (floor 1e-6)."""
    columns = []
    for j in range(x0.size):
        h = 1e-6 * max(1.0, abs(x0[j]))
        up, down = x0.copy(), x0.copy()
        up[j] += h
        down[j] -= h
        columns.append((f(up) - f(down)) / (2.0 * h))
    return np.column_stack(columns) if columns else np.zeros((np.size(f(x0)), 0))


def _fingerprint(law: SynchronizationLaw) -> tuple:
    """What a law's linearization depends on besides the point: its class, gains and period."""
    return (
        type(law).__name__,
        getattr(law, "dt", None),
        tuple((name, tuple(v)) for name, v in sorted(law.gains.as_dict().items())),
    )


def _agent_blocks(agents: list[_Agent], i: int, topology: Topology):
    """Agent i's Jacobians by central differences, i 0-based.

    d sigma_i / d x_i, and those of [tau_i; next law state] with respect to x_i and to each
    neighbour's signal ({j: block}).
    """
    a = agents[i]
    s_jac = _jacobian(lambda x: _signal_vector(a.signal(x)), a.x0)
    j_p, j_s = topology.predecessor(i + 1), topology.successor(i + 1)
    # n = 2 on a ring: predecessor and successor are one agent, whose signal enters once.
    unique = list(dict.fromkeys(j for j in (j_p, j_s) if j is not None))
    sizes = {j: _signal_vector(agents[j - 1].signal(agents[j - 1].x0)).size for j in unique}

    def f(u):
        x, rest, vals = u[: a.x0.size], u[a.x0.size :], {}
        for j in unique:
            b = agents[j - 1]
            vals[j], rest = _signal_from(rest[: sizes[j]], b.m, b.nz), rest[sizes[j] :]
        return a.step(x, vals.get(j_p), vals.get(j_s))

    u0 = np.concatenate([a.x0] + [_signal_vector(agents[j - 1].signal(agents[j - 1].x0)) for j in unique])
    jac = _jacobian(f, u0)
    blocks, col = {}, a.x0.size
    for j in unique:
        blocks[j] = jac[:, col : col + sizes[j]]
        col += sizes[j]
    return s_jac, jac[:, : a.x0.size], blocks


def closed_loop(
    laws: list[SynchronizationLaw],
    topology: Topology,
    point: OperatingPoint,
    delays: tuple[int, int] = (0, 0),
    cache: dict | None = None,
) -> np.ndarray:
    """The linearized closed loop over one period at an operating point.

    The loop's state is Z = [x(k); sigma(k-1..k-dn); tau(k-1..k-dc)] with x every agent's
    [q; v; law state], then [q_{k-1}; v^_{k-1}] of each agent measured through encoders; sigma
    is every agent's published signal [e; w; w'; z] and tau every command.

    Parameters
    ----------
    laws : list of SynchronizationLaw
        Every agent's law, agent 1 first.
    topology : Topology
        Who couples with whom.
    point : OperatingPoint
        Where to linearize.
    delays : tuple of int
        dn, dc: neighbour signals and commands are this many steps old.
    cache : dict, optional
        Kept by the caller: an agent's Jacobians are reused while its own and its neighbours'
        laws (class, gains, period) are unchanged, so a live change of one agent's gains
        relinearizes three agents, not the ring.

    Returns
    -------
    numpy.ndarray
        A with Z(k+1) = A Z(k).
    """
    agents = [_Agent(law, p) for law, p in zip(laws, point.agents)]
    prints = [_fingerprint(law) for law in laws]
    x_size = [a.x0.size for a in agents]
    x_at = np.concatenate(([0], np.cumsum(x_size)))
    s_size = [_signal_vector(a.signal(a.x0)).size for a in agents]
    s_at = np.concatenate(([0], np.cumsum(s_size)))
    m_at = np.concatenate(([0], np.cumsum([a.ne for a in agents])))
    nx, ns, nt = x_at[-1], s_at[-1], m_at[-1]
    S = np.zeros((ns, nx))  # sigma = S x
    Tx = np.zeros((nt, nx))  # tau = Tx x + Tn sigma_used
    Tn = np.zeros((nt, ns))
    Ux = np.zeros((nx, nx))  # next law state (in x's layout) = Ux x + Un sigma_used
    Un = np.zeros((nx, ns))
    plant = np.zeros((nx, nx))  # next [q; v] (in x's layout) = plant x + Gamma tau_applied
    gamma = np.zeros((nx, nt))
    for i, a in enumerate(agents):
        xi, m, ne = slice(x_at[i], x_at[i + 1]), a.m, a.ne
        key = (id(point), i, prints[i], tuple(prints[j - 1] for j in topology.neighbours(i + 1)))
        blocks = cache.get(key) if cache is not None else None
        if blocks is None:
            blocks = _agent_blocks(agents, i, topology)
            if cache is not None:
                cache[key] = blocks
        s_jac, x_jac, neighbour_jac = blocks
        S[s_at[i] : s_at[i + 1], xi] = s_jac
        law_rows = slice(x_at[i] + 2 * m, x_at[i + 1])
        Tx[m_at[i] : m_at[i + 1], xi] = x_jac[:ne]
        Ux[law_rows, xi] = x_jac[ne:]
        for j, jac in neighbour_jac.items():
            Tn[m_at[i] : m_at[i + 1], s_at[j - 1] : s_at[j]] += jac[:ne]
            Un[law_rows, s_at[j - 1] : s_at[j]] += jac[ne:]
        phi, g = np.array(point.agents[i].phi), np.array(point.agents[i].gamma)
        plant_rows = slice(x_at[i], x_at[i] + 2 * m)
        plant[plant_rows, x_at[i] : x_at[i] + 2 * m] = phi
        gamma[plant_rows, m_at[i] : m_at[i + 1]] = g
    sensed = [
        (x_at[i], a.m, p.velocity_estimate) for i, (a, p) in enumerate(zip(agents, point.agents)) if p.velocity_estimate
    ]
    if sensed:
        S, Tx, Ux, Un, plant, gamma = _through_encoders(sensed, S, Tx, Ux, Un, plant, gamma)
    return _assemble(S, Tx, Tn, Ux, Un, plant, gamma, *delays)


def _through_encoders(sensed, S, Tx, Ux, Un, plant, gamma):
    """The loop's matrices with the `sensed` agents' laws seeing their encoders' velocity.

    `sensed` holds (offset of the agent's [q; v] in x, its DOF, (g, r)); the law sees
    v^_k = g (q_k - q_{k-1}) + r v^_{k-1} for v. x grows by [q_{k-1}; v^_{k-1}] per sensed agent,
    after every agent's [q; v; law state]; the laws see P x and the plants move the true q, v.
    """
    nx = S.shape[1]
    extra = 2 * sum(m for _, m, _ in sensed)
    P = np.eye(nx, nx + extra)  # the laws' [q; v^; law state] from the grown x
    memory = np.zeros((extra, nx + extra))  # [q_k; v^_k], the next step's [q_{k-1}; v^_{k-1}]
    row = 0
    for at, m, (g, r) in sensed:
        eye, q, v = np.eye(m), slice(at, at + m), slice(at + m, at + 2 * m)
        q_prev, v_prev = slice(nx + row, nx + row + m), slice(nx + row + m, nx + row + 2 * m)
        P[v, v] = 0.0
        P[v, q], P[v, q_prev], P[v, v_prev] = g * eye, -g * eye, r * eye
        memory[row : row + m, q] = eye
        memory[row + m : row + 2 * m] = P[v]
        row += 2 * m

    def grown(a: np.ndarray) -> np.ndarray:
        return np.vstack((a, np.zeros((extra, a.shape[1]))))

    plant = np.vstack((np.hstack((plant, np.zeros((nx, extra)))), memory))
    return S @ P, Tx @ P, grown(Ux @ P), grown(Un), plant, grown(gamma)


def _assemble(S, Tx, Tn, Ux, Un, plant, gamma, neighbour_delay: int, command_delay: int) -> np.ndarray:
    """A of Z(k+1) = A Z(k), Z = [x(k); sigma(k-1..k-dn); tau(k-1..k-dc)].

    Each agent uses its neighbours' signals of k - dn, and the plants get the commands of k - dc.
    """
    nx, ns, nt = S.shape[1], S.shape[0], Tx.shape[0]
    dn, dc = neighbour_delay, command_delay
    size = nx + dn * ns + dc * nt
    A = np.zeros((size, size))
    # sigma_used = S x (dn = 0) or the buffered sigma(k - dn); likewise tau_applied.
    sig_used = np.zeros((ns, size))
    if dn == 0:
        sig_used[:, :nx] = S
    else:
        sig_used[:, nx + (dn - 1) * ns : nx + dn * ns] = np.eye(ns)
    tau_now = Tx @ np.eye(nx, size) + Tn @ sig_used
    tau_applied = tau_now if dc == 0 else np.eye(nt, size, nx + dn * ns + (dc - 1) * nt)
    A[:nx] = (plant + Ux) @ np.eye(nx, size) + Un @ sig_used + gamma @ tau_applied
    if dn:
        A[nx : nx + ns, :nx] = S
        for j in range(1, dn):
            A[nx + j * ns : nx + (j + 1) * ns, nx + (j - 1) * ns : nx + j * ns] = np.eye(ns)
    if dc:
        start = nx + dn * ns
        A[start : start + nt] = tau_now
        for j in range(1, dc):
            A[start + j * nt : start + (j + 1) * nt, start + (j - 1) * nt : start + j * nt] = np.eye(nt)
    return A


def _invariants(laws: list[SynchronizationLaw], size: int) -> np.ndarray:
    """Row vectors l with l A = l that the laws declare (the ring's summed integrals), in Z's layout."""
    rows = []
    offsets = np.cumsum([0] + [2 * law.n_dof + law.initial_state().vector().size for law in laws])
    for direction in laws[0].ring_invariants():
        row = np.zeros(size)
        for law, start in zip(laws, offsets):
            row[start + 2 * law.n_dof : start + 2 * law.n_dof + direction.size] = direction
        rows.append(row)
    return np.array(rows).reshape(len(rows), size)


def point_spectrum(laws, topology, point, delays: tuple[int, int] = (0, 0), cache: dict | None = None) -> np.ndarray:
    """The moduli of the closed loop's eigenvalues at a point, the conserved directions taken out.

    A conserved direction is a row l with l A = l that the laws declare (`ring_invariants`: the
    ring's summed integrals) and A keeps to round-off; A is restricted to their complement.

    Parameters
    ----------
    laws, topology, point, delays, cache
        As for `closed_loop`.

    Returns
    -------
    numpy.ndarray
        |eigenvalues|.
    """
    A = closed_loop(laws, topology, point, delays, cache)
    rows = _invariants(laws, A.shape[0])
    scale = 1e-7 * max(1.0, float(np.abs(A).max()))
    rows = rows[[float(np.abs(r @ A - r).max()) <= scale for r in rows]] if rows.size else rows
    if rows.size:
        # The complement of the conserved directions is invariant under A (l A = l); restrict to it.
        basis = np.linalg.svd(rows)[2][rows.shape[0] :].T
        A = basis.T @ A @ basis
    return np.abs(np.linalg.eigvals(A))


def sampled_margin(
    laws: list[SynchronizationLaw],
    topology: Topology,
    check: CheckSpec,
    delays: tuple[int, int] | None = None,
    cache: dict | None = None,
) -> SampledMargin:
    """The sampled loop's stability over every operating point of a check.

    Parameters
    ----------
    laws : list of SynchronizationLaw
        Every agent's law.
    topology : Topology
        Who couples with whom.
    check : CheckSpec
        The operating points and the run's delays.
    delays : tuple of int, optional
        Neighbour data and command delays (steps); the check's by default.
    cache : dict, optional
        Jacobians kept between calls (`closed_loop`).

    Returns
    -------
    SampledMargin
        The worst point and the count of unstable ones.
    """
    delays = check.delays if delays is None else delays
    worst, worst_k, unstable, neutral = 0.0, 0, 0, 0
    for point in check.points:
        mags = point_spectrum(laws, topology, point, delays, cache)
        outside_band = mags[np.abs(mags - 1.0) > NEUTRAL]
        rho = float(outside_band.max()) if outside_band.size else 0.0
        unstable += bool(np.any(mags > 1.0 + NEUTRAL))
        if rho >= worst:
            worst, worst_k, neutral = rho, point.k, int(np.sum(np.abs(mags - 1.0) <= NEUTRAL))
    return SampledMargin(delays, worst, worst_k, unstable, len(check.points), neutral)


def stable_delays(laws, topology, check: CheckSpec, cache: dict | None = None) -> tuple[int | None, int | None]:
    """The largest delays up to which the sampled loop is stable, each scanned from 0.

    Parameters
    ----------
    laws, topology : list of SynchronizationLaw, Topology
        As for `sampled_margin`.
    check : CheckSpec
        The points, the run's delays and `max_delay_steps`, the scans' end.
    cache : dict, optional
        Jacobians kept between calls (`closed_loop`).

    Returns
    -------
    tuple of (int or None, int or None)
        The largest neighbour-data delay, at the run's command delay, and the largest command
        delay, at the run's neighbour delay, such that every delay up to it is stable; None
        where the loop is unstable even at 0.
    """
    found = []
    for vary in (0, 1):
        best = None
        for d in range(check.max_delay_steps + 1):
            delays = list(check.delays)
            delays[vary] = d
            if not sampled_margin(laws, topology, check, tuple(delays), cache).stable:
                break
            best = d
        found.append(best)
    return found[0], found[1]


@dataclass
class CheckReport:
    """The conditions and the sampled loop of a run, with what is outside the theorems' models.

    Parameters
    ----------
    conditions : list of Condition
        Every condition of the law's theorem, evaluated.
    margin : SampledMargin or None
        The sampled loop at the run's delays; None if not checked.
    outside : list of str
        The plant terms the theorems' models leave out, "agent i: ...".
    reference_failure : str or None
        How the in-process run failed; None if it finished.
    reference_steps : int
        The in-process run's steps.
    extra : list of str
        Lines the caller adds to the report.
    delay_limits : tuple or None
        Realtime: the largest stable neighbour-data and command delays (steps, `stable_delays`),
        for the run-time watch.
    """

    conditions: list[Condition]
    margin: SampledMargin | None
    outside: list[str]
    reference_failure: str | None = None
    reference_steps: int = 0
    extra: list[str] = field(default_factory=list)
    delay_limits: tuple[int | None, int | None] | None = None

    def violations(self) -> list[str]:
        """What takes the run outside its guarantees; allow_unproven is not applied here.

        Returns
        -------
        list of str
            One line each: a condition that does not hold, an unstable sampled loop, a failed
            in-process run.
        """
        found = [c.describe() for c in self.conditions if not c.holds]
        if self.margin is not None and not self.margin.stable:
            found.append(self.margin.describe())
        if self.reference_failure:
            found.append(f"in-process run: {self.reference_failure}")
        return found

    @property
    def proven(self) -> bool:
        """Whether there is no violation."""
        return not self.violations()

    def lines(self) -> list[str]:
        """The report as text.

        Returns
        -------
        list of str
            The conditions, the sampled loop, the in-process run, `extra`, what is outside the
            models, and the verdict last.
        """
        out = (
            ["conditions:"]
            + [f"  {c.describe()}" for c in self.conditions]
            + (["  (this law declares none)"] if not self.conditions else [])
        )
        if self.margin is not None:
            out.append(self.margin.describe())
        if self.reference_failure:
            out.append(f"in-process run: {self.reference_failure}")
        elif self.reference_steps:
            out.append(f"in-process run: {self.reference_steps} steps with the run-time watch on, nothing found")
        out += self.extra
        if self.outside:
            out.append("outside the theorems' plant models (not checked; the run-time watch reports their effects):")
            out += [f"  {o}" for o in self.outside]
        verdict = self.violations()
        out.append(
            "verdict: inside its guarantees"
            if not verdict
            else f"verdict: OUTSIDE its guarantees ({len(verdict)} violation(s))"
        )
        return out


@dataclass
class ConditionContext:
    """What a law's conditions are evaluated with: every agent's law, the topology, the check data."""

    laws: list[SynchronizationLaw]
    topology: Topology
    check: CheckSpec


def check_run(
    laws: list[SynchronizationLaw],
    topology: Topology,
    check: CheckSpec,
    with_margin: bool = True,
    cache: dict | None = None,
) -> CheckReport:
    """Check a run: every condition of the ring's law, and the sampled loop at the run's delays.

    Parameters
    ----------
    laws : list of SynchronizationLaw
        Every agent's law; agent 1's class declares the conditions and what its model covers.
    topology : Topology
        Who couples with whom.
    check : CheckSpec
        What the checks need besides the laws.
    with_margin : bool
        Whether to check the sampled loop too (only if `check` has points).
    cache : dict, optional
        Jacobians kept between calls (`closed_loop`).

    Returns
    -------
    CheckReport
        The report, without `extra` and `delay_limits`.
    """
    context = ConditionContext(laws, topology, check)
    conditions = type(laws[0]).conditions(context)
    covered = laws[0].model_covers()
    outside = [
        f"agent {i}: {text}"
        for i, b in enumerate(check.bounds, start=1)
        for kind, text in b.outside.items()
        if kind not in covered
    ]
    margin = sampled_margin(laws, topology, check, cache=cache) if with_margin and check.points else None
    return CheckReport(conditions, margin, outside, check.reference_failure, check.reference_steps)


class LiveCheck:
    """The checks of a running ring, for live gain changes.

    It holds every agent's spec and accepted gains, the run's CheckSpec and a Jacobian cache;
    each agent's law is rebuilt from its spec and its accepted gains.

    Parameters
    ----------
    agents : tuple of AgentSpec
        Every agent's spec, agent 1 first.
    check : CheckSpec
        The start check's data.
    topology : Topology
        Who couples with whom.
    """

    def __init__(self, agents: tuple[AgentSpec, ...], check: CheckSpec, topology: Topology):
        self.agents, self.check, self.topology = agents, check, topology
        self.gains = [thaw(a.gains) for a in agents]
        self._laws: list[SynchronizationLaw] | None = None
        self.cache: dict = {}
        self._current: CheckReport | None = None

    @property
    def laws(self) -> list[SynchronizationLaw]:
        """Every agent's law with its accepted gains, built at the first use."""
        if self._laws is None:
            self._laws = [self._law(i, self.gains[i - 1]) for i in range(1, len(self.agents) + 1)]
        return self._laws

    def _law(self, index: int, gains: dict) -> SynchronizationLaw:
        return build_stepper(dataclasses.replace(self.agents[index - 1], gains=gains)).law

    def report(self, laws: list[SynchronizationLaw] | None = None) -> CheckReport:
        """The check with other laws, or with the ring's current ones.

        Parameters
        ----------
        laws : list of SynchronizationLaw, optional
            The laws to check; None for the ring's current laws, whose report is kept until a
            change is accepted.

        Returns
        -------
        CheckReport
            The conditions and the sampled loop at the run's delays.
        """
        if laws is not None:
            return check_run(laws, self.topology, self.check, cache=self.cache)
        if self._current is None:
            self._current = check_run(self.laws, self.topology, self.check, cache=self.cache)
        return self._current

    def candidate(self, index: int, changes: dict) -> list[SynchronizationLaw]:
        """Every agent's law with one agent's gains changed.

        Parameters
        ----------
        index : int
            The agent, 1..n.
        changes : dict
            Gain name -> new value (a number, or one per DOF).

        Returns
        -------
        list of SynchronizationLaw
            The ring's laws, agent `index`'s rebuilt with the changes.

        Raises
        ------
        ValueError
            If a value is refused by its `ParameterSpec`.
        """
        laws = list(self.laws)
        laws[index - 1] = self._law(index, {**self.gains[index - 1], **changes})
        return laws

    def accept(self, index: int, changes: dict) -> None:
        """Record that an agent now runs with changed gains.

        Parameters
        ----------
        index : int
            The agent, 1..n.
        changes : dict
            Gain name -> accepted value.
        """
        self.gains[index - 1] = {**self.gains[index - 1], **changes}
        if self._laws is not None:
            self._laws[index - 1] = self._law(index, self.gains[index - 1])
        self._current = None

    def refusal(self, index: int, changes: dict) -> str | None:
        """Why a live change of one agent's gains must be refused, or None.

        A change is refused for the violations it adds: a condition that held breaks, or the
        sampled loop becomes unstable. Violations that allow_unproven lets stand, and conditions
        only a ring-wide change can meet (`Condition.uniform`), do not refuse it.

        Parameters
        ----------
        index : int
            The agent, 1..n.
        changes : dict
            Gain name -> proposed value.

        Returns
        -------
        str or None
            The added violations, joined by "; "; None if there are none.

        Raises
        ------
        ValueError
            If a value is refused by its `ParameterSpec`.
        """
        before = self.report()
        after = self.report(self.candidate(index, changes))
        broken = {c.key for c in before.conditions if not c.holds}
        new = [c.describe() for c in after.conditions if not c.holds and not c.uniform and c.key not in broken]
        if after.margin is not None and not after.margin.stable and (before.margin is None or before.margin.stable):
            new.append(after.margin.describe())
        return "; ".join(v for v in new if not self.check.allowed(v)) or None
