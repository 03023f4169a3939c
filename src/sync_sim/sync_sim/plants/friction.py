"""Joint friction: the Stribeck model with an explicit smoothing of sgn (nonlinear-dynamics paper §4.2).

    tau_f(q') = [F_c + (F_s - F_c) exp(-(q'/v_s)^2)] tanh(q'/eps) + F_v q'

F_v viscous (N m s/rad), F_c Coulomb (N m), F_s static (N m), the break-away level at q' -> 0,
v_s the Stribeck velocity (rad/s) and eps > 0 the width that smooths sgn(q') into tanh(q'/eps).
eps is a recorded parameter, never implicit: Poincare maps and Lyapunov exponents depend on it.

Every function is plain numpy arithmetic on broadcastable arrays and analytic in q', so it works
on a batch of sweep points and on complex numbers, as the complex-step tangents of
`sync_tools.analysis` need. Parameters are arrays, one per joint or per sweep point and joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sync_control.core.fields import Field, Fields, read_fields

FRICTION_FIELDS: Fields = {
    "viscous": Field("viscous friction F_v", "numbers", "N m s/rad", 0.0, default=0.0),
    "coulomb": Field("Coulomb friction F_c", "numbers", "N m", 0.0, default=0.0),
    "static": Field("Stribeck break-away friction F_s; default F_c (no peak)", "numbers", "N m", 0.0),
    "stribeck_velocity": Field(
        "Stribeck velocity v_s of exp(-(q'/v_s)^2)", "numbers", "rad/s", 0.0, open_low=True, default=0.1
    ),
    "smoothing": Field(
        "smoothing width eps of sgn(q') ~ tanh(q'/eps)", "numbers", "rad/s", 0.0, open_low=True, default=0.05
    ),
}
"""The model's parameters, each a number or an array (per joint, or per sweep point and joint)."""


@dataclass(frozen=True)
class StribeckFriction:
    """Per-joint Stribeck friction; every field broadcasts against the velocity it is applied to."""

    viscous: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    stribeck_velocity: np.ndarray
    smoothing: np.ndarray

    @classmethod
    def of(cls, **parameters) -> StribeckFriction:
        """The model of `FRICTION_FIELDS` given by name, the unset ones at their defaults.

        F_s = F_c, no Stribeck peak, unless `static` is given. A bad field is a ValueError naming it.
        """
        values = read_fields(parameters, FRICTION_FIELDS, owner="Stribeck friction")
        if values["static"] is None:
            values["static"] = values["coulomb"]
        return cls(**{name: np.asarray(value, dtype=float) for name, value in values.items()})

    def torque(self, v):
        """tau_f(q') at v = q', in the shape of v broadcast with the parameters."""
        peak = self.coulomb + (self.static - self.coulomb) * np.exp(-((v / self.stribeck_velocity) ** 2))
        return peak * np.tanh(v / self.smoothing) + self.viscous * v

    def slope(self, v):
        """d tau_f / d q' at v = q', for the variational equations."""
        x = v / self.stribeck_velocity
        bump = np.exp(-x * x)
        peak = self.coulomb + (self.static - self.coulomb) * bump
        t = np.tanh(v / self.smoothing)
        d_peak = (self.static - self.coulomb) * bump * (-2.0 * x / self.stribeck_velocity)
        return d_peak * t + peak * (1.0 - t * t) / self.smoothing + self.viscous

    def config(self) -> dict:
        """The fields as lists (what `of` takes back)."""
        return {
            "viscous": self.viscous.tolist(),
            "coulomb": self.coulomb.tolist(),
            "static": self.static.tolist(),
            "stribeck_velocity": self.stribeck_velocity.tolist(),
            "smoothing": self.smoothing.tolist(),
        }
