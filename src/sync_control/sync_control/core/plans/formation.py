"""n mobile robots keeping a time-varying formation (book Ch.8)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..fields import REQUIRED, Field, Fields, check_number, read_fields
from ..signals import Desired
from .base import read_plan, register_plan
from .shapes import BISECTIONS, CHECK_POINTS, SHAPES, SINGULAR_BELOW, ShapeSample


@register_plan
class FormationPlan:
    """n mobile robots keeping a time-varying formation (book Ch.8), x and y rings coupled by c_i = A_i^-1.

    Per robot x^d = [x_d, y_d, 0] and c = [c_x, c_y, 1]: the heading is not coupled. Without a guard,
    a schedule with a robot within 1e-3 of a shape axis is refused. With the guard p_min, c inverts
    g(u) = sign(u) max(|u|, p_min), sign(0) = +1, for each entry u of A_i, while q^d stays exact: a
    clamped component has c = +-1/p_min and c' = c'' = 0, and where a robot crosses an axis its c
    component changes sign, so w = c e jumps by 2 e / p_min.
    """

    kind = "formation"
    fields: Fields = {
        "shape": Field(
            "the shape schedule (a registered shape, below; each adds its own fields)",
            "choice",
            choices=SHAPES,
            default=REQUIRED,
        ),
        "center": Field("[x, y] added to every robot's target", "numbers", "m", size=2, default=[0.0, 0.0]),
        "guard": Field(
            f"none: a robot within {SINGULAR_BELOW:g} of a shape axis is refused; or a mapping {{p_min}} (below)",
            default="none",
        ),
    }
    guard_fields: Fields = {
        "p_min": Field(
            "c inverts sign(u) max(|u|, p_min) for each entry u of A_i",
            "number",
            "",
            0.0,
            0.5,
            open_low=True,
            default=REQUIRED,
        ),
    }

    @classmethod
    def parts(cls) -> dict[str, Fields]:
        """The format's sections of the guard mapping and of the fields each shape adds.

        Returns
        -------
        dict
            Fields by section title.
        """
        return {"guard": cls.guard_fields, **{f"with shape {kind}": shape.fields for kind, shape in SHAPES.items()}}

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> FormationPlan:
        """The plan of a `plan` mapping of kind formation.

        Parameters
        ----------
        config : dict
            The `plan` mapping: `fields` and the nested mappings of `parts`.
        start : sequence of float
            Every robot's initial [x, y, theta], concatenated: 3 per robot.

        Returns
        -------
        FormationPlan
            The plan.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        if len(start) == 0 or len(start) % 3:
            raise ValueError(
                f"plan: a formation needs robots with 3 state DOF [x, y, theta] each, got {len(start)} start values"
            )
        n = len(start) // 3
        shape = SHAPES[cls.fields["shape"].read(config, "shape", "plan")]
        values = read_plan(config, {**cls.fields, **shape.fields}, f"shape {shape.kind}", {"n": n})
        guard = values["guard"]
        if guard == "none":
            p_min = None
        elif isinstance(guard, Mapping):
            p_min = read_fields(guard, cls.guard_fields, "plan.guard")["p_min"]
        else:
            allowed = cls.guard_fields["p_min"].range()
            raise ValueError(f"plan.guard: need none or {{p_min: <a number in {allowed}>}}, got {guard!r}")
        center = values["center"]
        return cls(shape(*(values[name] for name in shape.fields)), p_min, (float(center[0]), float(center[1])))

    def __init__(self, shape_schedule, p_min: float | None, center: tuple[float, float] = (0.0, 0.0)):
        """A formation of `shape_schedule`, one of `SHAPES`, with the guard `p_min` and the centre `center`.

        `p_min` None refuses singular c_i; `center` (m) is added to every q^d.
        """
        self.shape_schedule = shape_schedule
        self.p_min = p_min
        self.center = center
        self._n = len(shape_schedule.angles(0.0))
        if p_min is None:
            self._refuse_singular()

    @property
    def n(self) -> int:
        return self._n

    @property
    def horizon(self) -> float:
        """Span (s) of the motion: 5 tau_m for a superellipse, 8 s for the s(t)-driven shapes.

        The shapes approach their final form asymptotically, so x^d never rests exactly.
        """
        return self.shape_schedule.horizon

    def desired(self, index: int, t: float) -> Desired:
        """x^d, x^d', x^d'' and c, c', c'' of one robot at t.

        Parameters
        ----------
        index : int
            The robot, 1-based.
        t : float
            Time (s).

        Returns
        -------
        Desired
            [x, y, theta] entries (m, m, rad and rates); c = [c_x, c_y, 1].
        """
        p = self.shape_schedule.point(index - 1, t)
        cx, cx_dot, cx_ddot = self._inverse(p.ax, p.ax_dot, p.ax_ddot)
        cy, cy_dot, cy_ddot = self._inverse(p.ay, p.ay_dot, p.ay_ddot)
        rows = np.array(
            (
                (p.x + self.center[0], p.y + self.center[1], 0.0),
                (p.x_dot, p.y_dot, 0.0),
                (p.x_ddot, p.y_ddot, 0.0),
                (cx, cy, 1.0),
                (cx_dot, cy_dot, 0.0),
                (cx_ddot, cy_ddot, 0.0),
            )
        )
        return Desired(*rows)

    def guard_active(self, index: int, t: float) -> tuple[bool, bool]:
        """Whether the guard clamps one robot's x and y component of c at t.

        Parameters
        ----------
        index : int
            The robot, 1-based.
        t : float
            Time (s).

        Returns
        -------
        tuple of bool
            For the x and the y component; both False without a guard.
        """
        if self.p_min is None:
            return False, False
        p = self.shape_schedule.point(index - 1, t)
        return abs(p.ax) < self.p_min, abs(p.ay) < self.p_min

    def shape(self, t: float) -> ShapeSample:
        """The shape at t, with the centre, for the planner's message.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        ShapeSample
            The shape's kind, parameters, every robot's angle and the centre.
        """
        shape = self.shape_schedule
        return ShapeSample(shape.kind, shape.parameters(t), tuple(shape.angles(t)), self.center)

    def outline(self, t: float, points: int = 200) -> np.ndarray:
        """The closed curve of the shape at t.

        Parameters
        ----------
        t : float
            Time (s).
        points : int
            The number of points, at least 3.

        Returns
        -------
        numpy.ndarray
            `points` x 2 (m), centre added; the last point equals the first.
        """
        theta = np.linspace(0.0, 2.0 * math.pi, int(check_number(points, "outline.points", 3, integer=True)))
        return self.shape_schedule.outline(t, theta) + np.asarray(self.center)

    def _inverse(self, u: float, u_dot: float, u_ddot: float) -> tuple[float, float, float]:
        """c = 1/g(u), c', c'' of one entry u of A_i: c' = -u' c^2, c'' = (2 u'^2 c - u'') c^2."""
        if self.p_min is not None and abs(u) < self.p_min:
            return (1.0 if u >= 0.0 else -1.0) / self.p_min, 0.0, 0.0
        c = 1.0 / u
        return c, -u_dot * c * c, (2.0 * u_dot * u_dot * c - u_ddot) * c * c

    def _refuse_singular(self) -> None:
        """ValueError at the first time some robot comes within 1e-3 of a shape axis, an entry of A_i.

        A_i is sampled on [0, horizon] (`CHECK_POINTS`), then at 2, 4, ..., 64 horizons, by when
        every schedule is at its final shape. An entry that changed sign since t = 0 crossed 0; the
        first time of either is found by bisection.
        """
        horizon = self.shape_schedule.horizon
        times = [*np.linspace(0.0, horizon, CHECK_POINTS), *(horizon * 2.0**k for k in range(1, 7))]
        for index in range(self.n):

            def entries(t: float, index=index) -> tuple[float, float]:
                p = self.shape_schedule.point(index, t)
                return p.ax, p.ay

            positive = tuple(u > 0.0 for u in entries(0.0))

            def singular(u: float, axis: int, positive=positive) -> bool:
                return abs(u) < SINGULAR_BELOW or (u > 0.0) != positive[axis]

            regular_t = None
            for t in times:
                for axis, u in enumerate(entries(t)):
                    if singular(u, axis):
                        if regular_t is not None:
                            low, high = regular_t, t
                            for _ in range(BISECTIONS):
                                middle = 0.5 * (low + high)
                                low, high = (low, middle) if singular(entries(middle)[axis], axis) else (middle, high)
                            t, u = high, entries(high)[axis]
                        self._refuse(index, axis, t, u)
                regular_t = t

    def _refuse(self, index: int, axis: int, t: float, value: float) -> None:
        shape = self.shape_schedule
        fields = (shape.start_angles,) if t == 0.0 else tuple(dict.fromkeys((shape.start_angles, shape.final_angles)))
        raise ValueError(
            f"{', '.join(f'plan.{f}.{index}' for f in fields)}: robot {index + 1} is on the shape's "
            f"{'yx'[axis]} axis at t = {t:.3f} s ({shape.entry_names[axis]} = {value:.2g}; "
            f"c_i = A_i^-1 is singular there); move it off the axis or give plan.guard: {{p_min: ...}}"
        )
