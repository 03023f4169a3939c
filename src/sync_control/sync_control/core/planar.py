"""Planar serial arms, vectorized over a batch of states: the sweeps' dynamics (paper eqs (1)-(2)).

The same dynamics as Pinocchio's, M(q) q'' + C(q, q') q' + g(q) = tau, for arrays of states of
shape (..., n), one numpy operation per term for all points together.

The arm is read from its Pinocchio model and must be planar: every joint revolute about z and,
after the first, whose placement (the arm's mount) may be any, every joint placement a
translation in the x-y plane and a rotation about z. Gravity is taken into the first joint's
frame, where its x-y part does work and its z part none. Then with phi_j the absolute angle of
link j, o_j the position of joint j and c_j = o_j + s_j link j's centre of mass,

    M_kl = sum_{j >= max(k, l)} m_j (c_j - o_k) . (c_j - o_l) + I_j      (I_j about the centre, z)

and C q' + g is the recursive Newton-Euler pass with q'' = 0 (Featherstone 2008, Table 5.1) in its
planar form. Every function is analytic in (q, q'), so complex inputs give exact directional
derivatives by the complex step (`sync_tools.analysis.systems`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def _cross(ax, ay, bx, by):
    """The z component of a x b for planar vectors."""
    return ax * by - ay * bx


class PlanarArmBatch:
    """Forward dynamics of one planar arm for a batch of states, the leading axes being the batch.

    Parameters
    ----------
    model : pinocchio.Model
        The arm; it must be planar (module docstring).

    Raises
    ------
    ValueError
        A joint that is not revolute about z or not placed in the x-y plane.
    """

    def __init__(self, model: pin.Model):
        if model.nq != model.nv:
            raise ValueError(f"planar arm: {model.name!r} has nq {model.nq} != nv {model.nv}")
        n = model.nv
        self.n_dof = n
        offsets, angles, masses, levers, inertias = [], [], [], [], []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.shortname() != "JointModelRZ":
                raise ValueError(
                    f"planar arm: joint {model.names[j]!r} is {joint.shortname()}, need revolute joints about z"
                )
            placement = model.jointPlacements[j]
            if j == 1:
                mount = placement.rotation
                placement = pin.SE3.Identity()
            rotation, translation = placement.rotation, placement.translation
            if abs(translation[2]) > 1e-12 or abs(rotation[2, 2] - 1.0) > 1e-12:
                raise ValueError(f"planar arm: joint {model.names[j]!r} is not placed in the x-y plane")
            offsets.append(translation[:2])
            angles.append(np.arctan2(rotation[1, 0], rotation[0, 0]))
            inertia = model.inertias[j]
            masses.append(inertia.mass)
            levers.append(inertia.lever[:2])
            inertias.append(inertia.inertia[2, 2])
        self.offsets = np.array(offsets)  # (n, 2), p_j in the parent frame
        self.angles = np.array(angles)  # (n,), the placement's rotation about z
        self.masses = np.array(masses)
        self.levers = np.array(levers)  # (n, 2), the centre of mass in link j's frame
        self.inertias = np.array(inertias)  # (n,), I_zz about the centre of mass
        self.gravity = (mount.T @ model.gravity.linear)[:2]
        if n == 2:
            self._two_link_constants()

    def _two_link_constants(self) -> None:
        """The constants of a 2-link arm's closed form.

        With theta = q_2 + a_2 and h(theta) = o_2 . d_2, the elbow vector times link 2's lever,
        = P cos theta + Q sin theta: M_11 = k_11 + 2 m_2 h, M_12 = k_12 + m_2 h, M_22 = k_22 and,
        from the Christoffel symbols, C q' = m_2 h'(theta) (2 q_1' q_2' + q_2'^2, -q_1'^2).
        """
        (p2x, p2y), (s1x, s1y), (s2x, s2y) = self.offsets[1], self.levers[0], self.levers[1]
        m1, m2 = self.masses
        i1, i2 = self.inertias
        self._p = p2x * s2x + p2y * s2y
        self._q = p2y * s2x - p2x * s2y
        s2sq = s2x * s2x + s2y * s2y
        self._k11 = m1 * (s1x * s1x + s1y * s1y) + i1 + m2 * (p2x * p2x + p2y * p2y + s2sq) + i2
        self._k12 = m2 * s2sq + i2
        self._k22 = m2 * s2sq + i2

    def _kinematics(self, q):
        """Per link: the absolute angle, the joint position o_j, the placement r_j and the lever s_j.

        r_j = o_j - o_{j-1} and s_j = c_j - o_j in world axes; a list over links of arrays (...).
        """
        phi_prev = np.zeros_like(q[..., 0])
        ox, oy = np.zeros_like(phi_prev), np.zeros_like(phi_prev)
        out = []
        for j in range(self.n_dof):
            c, s = np.cos(phi_prev), np.sin(phi_prev)
            px, py = self.offsets[j]
            rx, ry = c * px - s * py, s * px + c * py
            ox, oy = ox + rx, oy + ry
            phi = phi_prev + self.angles[j] + q[..., j]
            c, s = np.cos(phi), np.sin(phi)
            lx, ly = self.levers[j]
            out.append((phi, ox, oy, rx, ry, c * lx - s * ly, s * lx + c * ly))
            phi_prev = phi
        return out

    def mass_matrix(self, q, links=None):
        """The mass matrix M(q).

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles (rad), (..., n); real or complex.
        links : list or None
            The kinematics of q, if already computed by another call at the same q.

        Returns
        -------
        numpy.ndarray
            M(q) (kg m^2), (..., n, n).
        """
        n = self.n_dof
        links = links or self._kinematics(q)
        m = np.zeros(q.shape + (n,), dtype=q.dtype)
        for j in range(n):
            _, ox, oy, _, _, sx, sy = links[j]
            cx, cy = ox + sx, oy + sy
            # c_j - o_k for every joint k <= j
            arms = [(cx - links[k][1], cy - links[k][2]) for k in range(j + 1)]
            for k in range(j + 1):
                for l in range(k, j + 1):
                    m[..., k, l] += (
                        self.masses[j] * (arms[k][0] * arms[l][0] + arms[k][1] * arms[l][1]) + self.inertias[j]
                    )
        for k in range(n):
            for l in range(k):
                m[..., k, l] = m[..., l, k]
        return m

    def bias(self, q, v, links=None):
        """C(q, q') q' + g(q), by Newton-Euler with q'' = 0.

        Parameters
        ----------
        q, v : numpy.ndarray
            Joint angles and rates (rad, rad/s), (..., n).
        links : list or None
            The kinematics of q, if already computed by another call at the same q.

        Returns
        -------
        numpy.ndarray
            The bias torques (N m), (..., n).
        """
        n = self.n_dof
        links = links or self._kinematics(q)
        gx, gy = self.gravity
        # forward: angular rates w_j and the centres' accelerations a_cj
        w_prev = np.zeros_like(v[..., 0])
        ax, ay = np.zeros_like(w_prev), np.zeros_like(w_prev)
        forces = []
        for j in range(n):
            _, _, _, rx, ry, sx, sy = links[j]
            w2_prev = w_prev * w_prev
            ax, ay = ax - w2_prev * rx, ay - w2_prev * ry  # joint j's origin
            w = w_prev + v[..., j]
            w2 = w * w
            acx, acy = ax - w2 * sx, ay - w2 * sy  # centre of link j
            forces.append((self.masses[j] * (acx - gx), self.masses[j] * (acy - gy)))
            w_prev = w
        # backward: force F_j and moment N_j (about o_j) that link j-1 exerts on link j
        fx, fy = np.zeros_like(w_prev), np.zeros_like(w_prev)
        moment = np.zeros_like(w_prev)
        tau = np.zeros(v.shape, dtype=np.result_type(q, v))
        for j in reversed(range(n)):
            _, _, _, _, _, sx, sy = links[j]
            if j + 1 < n:
                rx, ry = links[j + 1][3], links[j + 1][4]
                moment = moment + _cross(rx, ry, fx, fy)
            mfx, mfy = forces[j]
            moment = moment + _cross(sx, sy, mfx, mfy)
            fx, fy = fx + mfx, fy + mfy
            tau[..., j] = moment
        return tau

    def acceleration(self, q, v, tau):
        """The forward dynamics q'' = M(q)^-1 (tau - C q' - g); closed form for a 2-link arm.

        Parameters
        ----------
        q, v : numpy.ndarray
            Joint angles and rates (rad, rad/s), (..., n).
        tau : numpy.ndarray
            Joint torques (N m), (..., n).

        Returns
        -------
        numpy.ndarray
            q'' (rad/s^2), (..., n).
        """
        if self.n_dof == 2:
            return self._two_link_acceleration(q, v, tau)
        links = self._kinematics(q)
        rhs = tau - self.bias(q, v, links)
        m = self.mass_matrix(q, links)
        return np.linalg.solve(m, rhs[..., None])[..., 0]

    def _two_link_acceleration(self, q, v, tau):
        """`acceleration` of a 2-link arm in closed form (`_two_link_constants`)."""
        q1, q2, v1, v2 = q[..., 0], q[..., 1], v[..., 0], v[..., 1]
        phi1 = q1 + self.angles[0]
        theta = q2 + self.angles[1]
        c1, s1, ct, st = np.cos(phi1), np.sin(phi1), np.cos(theta), np.sin(theta)
        m1, m2 = self.masses
        h = self._p * ct + self._q * st
        h_dot = self._q * ct - self._p * st
        a, b, d = self._k11 + 2.0 * m2 * h, self._k12 + m2 * h, self._k22
        # gravity: g_i = -sum_j m_j g . (z x (c_j - o_i)), with g . (z x r) = g_y r_x - g_x r_y
        (p2x, p2y), (l1x, l1y), (l2x, l2y) = self.offsets[1], self.levers[0], self.levers[1]
        gx, gy = self.gravity
        c2, s2 = c1 * ct - s1 * st, s1 * ct + c1 * st  # of phi_2 = phi_1 + theta
        c1x, c1y = c1 * l1x - s1 * l1y, s1 * l1x + c1 * l1y
        ox, oy = c1 * p2x - s1 * p2y, s1 * p2x + c1 * p2y
        dx, dy = c2 * l2x - s2 * l2y, s2 * l2x + c2 * l2y
        g2 = -m2 * (gy * dx - gx * dy)
        g1 = -m1 * (gy * c1x - gx * c1y) - m2 * (gy * (ox + dx) - gx * (oy + dy))
        r1 = tau[..., 0] - m2 * h_dot * (2.0 * v1 * v2 + v2 * v2) - g1
        r2 = tau[..., 1] + m2 * h_dot * v1 * v1 - g2
        det = a * d - b * b
        out = np.empty(np.broadcast_shapes(q.shape, tau.shape), dtype=np.result_type(q, v, tau))
        out[..., 0] = (d * r1 - b * r2) / det
        out[..., 1] = (a * r2 - b * r1) / det
        return out
