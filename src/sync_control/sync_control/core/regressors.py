"""Slotine-Li regressors Y(q, q', q'_r, q''_r) of the manipulator models of book Ch.4-5.

Every regressor is linear in the parameter vector theta:

    Y(q, q', q'_r, q''_r) theta = H(q) q''_r + C(q, q') q'_r + F(q, q'_r)     (5.13-5.14)

with C the Christoffel Coriolis matrix, so that H' - 2C is skew-symmetric as the proofs of
Theorems 4.1 and 5.1 use, and F gravity plus viscous friction. With q'_r = q' and q''_r = q'' it
is the plant's inverse dynamics. Viscous friction enters as diag(q'_r) f_v, not diag(q') f_v:
the regressor is a function of the reference signals, the book's Y_i(x_i, x_i', u_i, u_i').

Regressors here: the Ch.4 CNC axis, the book's planar 2-link arm (5.35), the CRS A460's first
three joints (Sec 5.4, 12 parameters) and a general one from Pinocchio. `fit_theta` fits any of
them to a Pinocchio model by least squares, the "true" theta of a URDF. `REGRESSORS` maps a
scenario's `law.model.regressor` to its class; a new regressor registers with `register_regressor`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .registry import registrar


class Regressor(ABC):
    """A regressor Y(q, v, v_r, a_r) of shape (n_dof, n_params); `names` are the parameters' symbols."""

    name: ClassVar[str]
    n_dof: int
    names: tuple[str, ...]

    @classmethod
    def from_config(cls, robot: pin.Model | None, n_dof: int, friction: bool) -> Regressor:
        """The regressor of an agent, as the scenario's law.model asks for it.

        Parameters
        ----------
        robot : pinocchio.Model or None
            The agent's model from its URDF; None for an axis.
        n_dof : int
            The agent's DOF.
        friction : bool
            Whether to add viscous-friction columns; only the pinocchio regressor takes them.

        Returns
        -------
        Regressor
            The regressor.

        Raises
        ------
        ValueError
            If the regressor does not take friction columns, or needs a URDF and has none.
        """
        _no_friction_columns(friction)
        return cls()

    @property
    def n_params(self) -> int:
        """The number of parameters, the length of theta."""
        return len(self.names)

    @abstractmethod
    def __call__(self, q: np.ndarray, v: np.ndarray, v_r: np.ndarray, a_r: np.ndarray) -> np.ndarray:
        """Y with Y theta = H(q) a_r + C(q, v) v_r + F(q, v_r) (5.13-5.14).

        Parameters
        ----------
        q, v : numpy.ndarray
            The joint positions and velocities.
        v_r, a_r : numpy.ndarray
            The reference velocity q'_r and acceleration q''_r.

        Returns
        -------
        numpy.ndarray
            Y, of shape (n_dof, n_params).
        """


def _no_friction_columns(friction: bool) -> None:
    if friction:
        raise ValueError("friction: only the pinocchio regressor takes viscous columns (crs_a460 has its own fv1..fv3)")


REGRESSORS: dict[str, type[Regressor]] = {}


class TranslationMassRegressor(Regressor):
    """A mobile robot's translation (8.1): Y = [a_r,x, a_r,y, 0]^T, theta = [M].

    Y theta = M q''_r on x and y; the heading has its own loop. It is the formation laws' model,
    not a `law.model` choice.
    """

    name = "translation_mass"
    n_dof = 3
    names = ("M",)

    def __call__(self, q, v, v_r, a_r):
        return np.array([[a_r[0]], [a_r[1]], [0.0]])


# Class decorator: make a regressor buildable by its `name` (scenario `law.model.regressor`).
register_regressor = registrar(REGRESSORS)


@register_regressor
class AxisRegressor(Regressor):
    """Ch.4 CNC axes H_j x'' + C_j x' = tau_j, theta = [H_1, C_1, H_2, C_2, ...] (digest §3).

    Axis j's row is [a_r,j, v_r,j] in columns 2j, 2j+1; with c = 1 that is the book's [u', u].
    """

    name = "axis"

    @classmethod
    def from_config(cls, robot, n_dof, friction):
        _no_friction_columns(friction)
        return cls(n_dof)

    def __init__(self, n_dof: int):
        self.n_dof = n_dof
        self.names = tuple(name for j in range(1, n_dof + 1) for name in (f"H_{j}", f"C_{j}"))
        self._rows = np.arange(n_dof)

    def __call__(self, q, v, v_r, a_r):
        y = np.zeros((self.n_dof, 2 * self.n_dof))
        y[self._rows, 2 * self._rows] = a_r
        y[self._rows, 2 * self._rows + 1] = v_r
        return y


@register_regressor
class TwoLinkPlanarRegressor(Regressor):
    """The book's planar 2-link arm (5.34-5.35), without gravity or friction.

    With uniform rods,

        theta = [m1 l1^2/3 + m2 l1^2,  m2 l2^2/3,  m2 l1 l2 / 2]
        Y11 = a1,  Y12 = a1 + a2,  Y13 = (2 a1 + a2) cos q2 - q2' v1 sin q2 - (q1' + q2') v2 sin q2
        Y21 = 0,   Y22 = a1 + a2,  Y23 = a1 cos q2 + q1' v1 sin q2

    with v = z2 = q'_r and a = z1 = q''_r. The book prints q2' in Y23; the Christoffel C, and with
    it the skew-symmetry of H' - 2C, needs q1', which is used here. The tests compare the
    torques with Pinocchio's.
    """

    name = "two_link_planar"
    n_dof = 2
    names = ("m1 l1^2/3 + m2 l1^2", "m2 l2^2/3", "m2 l1 l2/2")

    def __call__(self, q, v, v_r, a_r):
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        a1, a2 = a_r
        return np.array(
            [
                [a1, a1 + a2, (2.0 * a1 + a2) * c2 - (v[1] * v_r[0] + (v[0] + v[1]) * v_r[1]) * s2],
                [0.0, a1 + a2, a1 * c2 + v[0] * v_r[0] * s2],
            ]
        )


@register_regressor
class CrsA460Regressor(Regressor):
    """The CRS A460's waist, shoulder and elbow (book Sec 5.4, Sun & Mills 1999), 12 parameters.

        theta = [w1 w2 w3 w4 w12 w13 w14 g21 g31 fv1 fv2 fv3]

    H11 = w12 + c2^2 w13 - 2 c2 s23 w1 + c23^2 w3,  H22 = w14 - 2 s3 w1,  H23 = w4 - s3 w1,
    H33 = w2,  H12 = H13 = 0;  F = [0, -c2 g21 + s23 g31, s23 g31] + diag(fv) q'_r   (5.29)

    with s23 = sin(q2 + q3) and so on. C is the Christoffel matrix of this H. It equals the book's
    print except C22 = -c3 w1 q3' and C23 = -c3 w1 (q2' + q3'); the print's -1/2 c3 w1 q3' and
    -1/2 c3 w1 q3' - c3 w1 q2' break the skew-symmetry of H' - 2C. With B = c2 s2 w13 +
    cos(2 q2 + q3) w1 + c23 s23 w3 and D = c23 s23 w3 + c2 c23 w1:
    C11 = -B q2' - D q3', C12 = -B q1', C13 = -D q1', C21 = B q1', C31 = D q1', C32 = c3 w1 q2'.
    Joint angles are the book's (Table 5.1); crs_a460_3dof.urdf in sync_sim documents the geometry.
    """

    name = "crs_a460"
    n_dof = 3
    names = ("w1", "w2", "w3", "w4", "w12", "w13", "w14", "g21", "g31", "fv1", "fv2", "fv3")

    def __call__(self, q, v, v_r, a_r):
        s2, c2 = np.sin(q[1]), np.cos(q[1])
        s3, c3 = np.sin(q[2]), np.cos(q[2])
        s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
        c2_23 = c2 * c23 - s2 * s23
        a1, a2, a3 = a_r
        z1, z2, z3 = v_r
        d1, d2, d3 = v
        cross2 = d2 * z1 + d1 * z2  # the symmetric products that multiply B in row 1
        cross3 = d3 * z1 + d1 * z3  # ... and D
        y = np.zeros((3, 12))
        y[0, 0] = -2.0 * c2 * s23 * a1 - c2_23 * cross2 - c2 * c23 * cross3
        y[1, 0] = -2.0 * s3 * a2 - s3 * a3 + c2_23 * d1 * z1 - c3 * d3 * z2 - c3 * (d2 + d3) * z3
        y[2, 0] = -s3 * a2 + c2 * c23 * d1 * z1 + c3 * d2 * z2
        y[2, 1] = a3
        y[0, 2] = c23 * c23 * a1 - c23 * s23 * (cross2 + cross3)
        y[1, 2] = y[2, 2] = c23 * s23 * d1 * z1
        y[1, 3], y[2, 3] = a3, a2
        y[0, 4] = a1
        y[0, 5] = c2 * c2 * a1 - c2 * s2 * cross2
        y[1, 5] = c2 * s2 * d1 * z1
        y[1, 6] = a2
        y[1, 7] = -c2
        y[1, 8] = y[2, 8] = s23
        y[0, 9], y[1, 10], y[2, 11] = z1, z2, z3
        return y


@register_regressor
class PinocchioRegressor(Regressor):
    """The Slotine-Li regressor of any Pinocchio model, from its joint torque regressor.

    Pinocchio's Y_p(q, v, a) gives Y_p theta = H a + C(q, v) v + g, theta the links' dynamic
    parameters [m, m c, I], 10 per joint. Its Coriolis matrix is the Christoffel one, whose
    bilinear form C(q, v) w is symmetric in (v, w), so by polarization

        Y(q, v, v_r, a_r) = Y_p(q, 0, a_r) + 1/4 [Y_p(q, v + v_r, 0) - Y_p(q, v - v_r, 0)]

    has Y theta = H a_r + C(q, v) v_r + g; gravity cancels in the difference. With `friction`,
    n_dof columns diag(v_r) for viscous coefficients follow; Pinocchio's inverse dynamics has
    none, and `theta` takes them from the URDF's joint damping.

    Parameters
    ----------
    model : pinocchio.Model
        The robot's model; kept, not copied.
    friction : bool
        Whether to add the viscous-friction columns.
    """

    name = "pinocchio"

    @classmethod
    def from_config(cls, robot, n_dof, friction):
        if robot is None:
            raise ValueError("robot_description: regressor pinocchio needs the robot's URDF, none was given")
        return cls(robot, friction)

    def __init__(self, model: pin.Model, friction: bool = False):
        self.model, self.data = model, model.createData()
        self.n_dof = model.nv
        self.friction = friction
        links = [model.names[j] for j in range(1, model.njoints)]
        names = [
            f"{link}.{p}"
            for link in links
            for p in ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
        ]
        if friction:
            names += [f"{link}.fv" for link in links]
        self.names = tuple(names)
        self._zero = np.zeros(model.nv)
        self._rows = np.arange(model.nv)

    def theta(self) -> np.ndarray:
        """The model's own parameters.

        Returns
        -------
        numpy.ndarray
            theta: each link's 10 dynamic parameters, then, with `friction`, the joints' damping
            as the viscous coefficients.
        """
        parts = [self.model.inertias[j].toDynamicParameters() for j in range(1, self.model.njoints)]
        if self.friction:
            parts.append(np.asarray(self.model.damping, dtype=float))
        return np.concatenate(parts)

    def __call__(self, q, v, v_r, a_r):
        m, d, zero = self.model, self.data, self._zero
        y = pin.computeJointTorqueRegressor(m, d, q, zero, a_r)
        y += 0.25 * (
            pin.computeJointTorqueRegressor(m, d, q, v + v_r, zero)
            - pin.computeJointTorqueRegressor(m, d, q, v - v_r, zero)
        )
        if not self.friction:
            return y
        friction = np.zeros((self.n_dof, self.n_dof))
        friction[self._rows, self._rows] = v_r
        return np.hstack((y, friction))


def inverse_dynamics(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The plant's torque H a + C v + g + diag(damping) v: Pinocchio's RNEA and the URDF's damping.

    Parameters
    ----------
    model : pinocchio.Model
        The robot's model.
    data : pinocchio.Data
        Its data, used as workspace.
    q, v, a : numpy.ndarray
        The joint positions, velocities and accelerations.

    Returns
    -------
    numpy.ndarray
        The joint torques.
    """
    return pin.rnea(model, data, q, v, a) + model.damping * v


def true_theta(regressor: Regressor, model: pin.Model, tolerance: float = 1e-8) -> np.ndarray:
    """The theta of a model in a regressor's parameters.

    Parameters
    ----------
    regressor : Regressor
        The regressor.
    model : pinocchio.Model
        The model.
    tolerance : float
        The largest torque residual of the fit that counts as exact.

    Returns
    -------
    numpy.ndarray
        theta: the model's own for a PinocchioRegressor, else `fit_theta`'s.

    Raises
    ------
    ValueError
        If the regressor's structure does not fit the model: a residual above `tolerance`, or a
        different number of DOF.
    """
    if isinstance(regressor, PinocchioRegressor):
        return regressor.theta()
    theta, residual = fit_theta(regressor, model)
    if residual > tolerance:
        raise ValueError(
            f"the regressor {type(regressor).__name__} does not fit this model "
            f"(torque residual {residual:.3g} > {tolerance})"
        )
    return theta


def fit_theta(
    regressor: Regressor, model: pin.Model, samples: int | None = None, seed: int = 0
) -> tuple[np.ndarray, float]:
    """The least-squares theta with Y(q, v, v, a) theta = `inverse_dynamics` at random states.

    Parameters
    ----------
    regressor : Regressor
        The regressor.
    model : pinocchio.Model
        The model, of the regressor's DOF.
    samples : int, optional
        The number of random states; 10 n_params by default.
    seed : int
        The random generator's seed.

    Returns
    -------
    tuple of (numpy.ndarray, float)
        theta and the largest torque residual. A residual at round-off says the regressor's
        structure is exact for this model; theta is then the model's true one.

    Raises
    ------
    ValueError
        If the regressor and the model differ in DOF.
    """
    if regressor.n_dof != model.nv:
        raise ValueError(f"regressor has {regressor.n_dof} DOF, the model {model.nv}")
    rng = np.random.default_rng(seed)
    samples = samples or 10 * regressor.n_params
    data = model.createData()
    rows, torques = [], []
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, model.nq)
        v, a = rng.normal(size=(2, model.nv))
        rows.append(regressor(q, v, v, a))
        torques.append(inverse_dynamics(model, data, q, v, a))
    y, tau = np.vstack(rows), np.concatenate(torques)
    theta = np.linalg.lstsq(y, tau, rcond=None)[0]
    return theta, float(np.max(np.abs(y @ theta - tau)))
