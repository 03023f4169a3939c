"""Joint friction: the Stribeck model with an explicit smoothing of sgn (nonlinear-dynamics paper §4.2).

    tau_f(q') = [F_c + (F_s - F_c) exp(-(q'/v_s)^2)] tanh(q'/eps) + F_v q'

F_v viscous (N m s/rad), F_c Coulomb (N m), F_s static (N m, the break-away level at q' -> 0),
v_s the Stribeck velocity (rad/s) and eps the width that smooths sgn(q') into tanh(q'/eps).
eps is a recorded parameter, never implicit: Poincare maps and Lyapunov exponents depend on it,
and the vector field is only Lipschitz (so fixed-step and adaptive integrators only converge) for
eps > 0.

Every function is plain numpy arithmetic on broadcastable arrays and analytic in q', so it
works on a batch of sweep points and on complex numbers (the complex-step tangents of
`sync_tools.analysis`). Parameters are arrays (one per joint, or per sweep point and joint).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StribeckFriction:
    """Per-joint Stribeck friction; every field broadcasts against the velocity it is applied to."""

    viscous: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    stribeck_velocity: np.ndarray
    smoothing: np.ndarray

    @classmethod
    def of(cls, viscous=0.0, coulomb=0.0, static=None, stribeck_velocity=0.1, smoothing=0.05) -> StribeckFriction:
        """The model with F_s = F_c (no Stribeck peak) unless `static` is given; ValueError names a bad field."""
        values = {
            "viscous": viscous,
            "coulomb": coulomb,
            "static": coulomb if static is None else static,
            "stribeck_velocity": stribeck_velocity,
            "smoothing": smoothing,
        }
        arrays = {}
        for name, value in values.items():
            a = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name}: need finite numbers, got {value!r}")
            positive = name in ("stribeck_velocity", "smoothing")
            if np.any(a <= 0.0) if positive else np.any(a < 0.0):
                raise ValueError(f"{name}: need numbers {'> 0' if positive else '>= 0'}, got {value!r}")
            arrays[name] = a
        return cls(**arrays)

    def torque(self, v):
        """tau_f(q') (same shape as the broadcast of v and the parameters)."""
        peak = self.coulomb + (self.static - self.coulomb) * np.exp(-((v / self.stribeck_velocity) ** 2))
        return peak * np.tanh(v / self.smoothing) + self.viscous * v

    def slope(self, v):
        """d tau_f / d q', for the variational equations."""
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
