"""Declared fields: each field of a scenario mapping or CLI option says once what it is.

A `Field` holds a field's meaning, type, unit, range and default. Its reader (`Field.read`)
checks a value against it, and its `doc` is the line the format reference prints, so a range is
written in one place only. `check_number` is the one number check of the stack: fields, gains
(`core.params.ParameterSpec`) and command-line options (`Field.parse`) all go through it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from numbers import Real

import numpy as np

REQUIRED = "required"
"""The default of a field that must be given."""

KINDS = ("number", "integer", "flag", "text", "choice", "numbers", "mapping", "list", "any")


def is_number(value) -> bool:
    """Tell whether `value` is a finite real number (a boolean is not one: YAML's true is 1)."""
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


def format_bound(bound: float | str) -> str:
    """A range bound as the messages and the format show it: 1e-5, 3600, 1000000, 1e12, n."""
    if isinstance(bound, str):
        return bound
    if not math.isfinite(bound) or (float(bound).is_integer() and abs(bound) <= 1e6):
        return f"{bound:g}" if not math.isfinite(bound) else str(int(bound))
    if 1e-4 <= abs(bound) < 1e7:
        return f"{bound:.12g}"
    mantissa, _, exponent = f"{bound:.12e}".partition("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def range_text(low, high, open_low: bool = False, open_high: bool = False) -> str:
    """A range in interval notation: [1e-05, 1], (0, 3600], [0, inf)."""
    low_text = "-inf" if low is None else format_bound(low)
    high_text = "inf" if high is None else format_bound(high)
    left = "(" if open_low or low is None else "["
    right = ")" if open_high or high is None else "]"
    return f"{left}{low_text}, {high_text}{right}"


def check_number(
    value,
    where: str,
    low: float | None = None,
    high: float | None = None,
    open_low: bool = False,
    open_high: bool = False,
    integer: bool = False,
    unit: str = "",
    magnitude: bool = False,
) -> float:
    """Check one number against its range.

    Parameters
    ----------
    value : object
        The value to check.
    where : str
        What the value is, for the message (a dotted path or an option).
    low, high : float or None
        The range's bounds; None for no bound.
    open_low, open_high : bool
        Whether a bound itself is outside the range.
    integer : bool
        Whether the value must be a whole number.
    unit : str
        The value's unit, for the message.
    magnitude : bool
        Whether the range bounds |value| instead of the value.

    Returns
    -------
    float
        The value as a float.

    Raises
    ------
    ValueError
        One line naming `where`, the value and the allowed range.
    """
    what = "an integer" if integer else "a finite number"
    if not is_number(value):
        raise ValueError(f"{where}: expected {what}, got {value!r}")
    size = abs(value) if magnitude else value
    below = low is not None and (size <= low if open_low else size < low)
    above = high is not None and (size >= high if open_high else size > high)
    if below or above:
        shown = str(value)
        units = f" {unit}" if unit not in ("", "1") else ""  # "1": dimensionless
        allowed = range_text(low, high, open_low, open_high)
        raise ValueError(f"{where}: {shown} outside the allowed range {'|x| in ' if magnitude else ''}{allowed}{units}")
    if integer and not float(value).is_integer():
        raise ValueError(f"{where}: {value!r} is not an integer")
    return float(value)


def field_path(path: str, name) -> str:
    """The dotted path of field `name` under `path` ("" for the top level).

    A name that is not printable text (a newline in it) shows as its repr, so that a message stays
    one line.
    """
    shown = name if isinstance(name, str) and name.isprintable() else repr(name)
    return f"{path}.{shown}" if path else shown


def check_fields(value, fields: Mapping, path: str, owner: str = "") -> Mapping:
    """Check that `value` is a mapping of declared fields only.

    Parameters
    ----------
    value : object
        The mapping as read from YAML.
    fields : mapping
        The declared fields, by name.
    path : str
        The mapping's dotted path ("" for the scenario itself).
    owner : str
        Whose fields they are when that depends on a choice ("model diff_drive").

    Returns
    -------
    Mapping
        `value` itself.

    Raises
    ------
    ValueError
        Naming the first unknown field by its dotted path and listing the allowed ones.
    """
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{path or 'the scenario'}: expected a mapping of {', '.join(fields)}, got {type(value).__name__} {value!r}"
        )
    # By their text: YAML keys may be numbers, None or booleans, which do not sort with strings.
    unknown = sorted((k for k in value if k not in fields), key=str)
    if unknown:
        whose = f" for {owner}" if owner else ""
        raise ValueError(f"{field_path(path, unknown[0])}: unknown field{whose}; allowed: {', '.join(fields)}")
    return value


def one_of(table: Mapping, value, path: str):
    """table[value] for a name (or a number, like a branch's 1 or -1) of `table`, else a ValueError
    naming `path` and the names.
    """
    names = ", ".join(map(repr, table))
    if value is None:
        raise ValueError(f"{path}: missing; one of {names}")
    # isinstance first: a list or a mapping cannot even be looked up (unhashable); a boolean is no
    # choice, though YAML's true equals 1.
    if isinstance(value, bool) or not isinstance(value, (str, int, float)) or value not in table:
        raise ValueError(f"{path}: {value!r} is not one of {names}")
    return table[value]


@dataclass(frozen=True)
class Field:
    """One declared field: its meaning, type, unit, range and default.

    A bound may be a number or the name of a value known only when the scenario is read (``"dt"``,
    ``"n"``); the reader is then given it in `bounds`. The choices of a choice field may be a
    registry (a dict filled as its modules register), read when a value is checked.

    `size` makes a numbers field a list of exactly that many numbers (each checked by itself, so a
    message names the entry) and a list field a list of that many entries; it may be a name given
    in `bounds` like a bound (``"n"``: one per agent). `entry` is what each entry of a list field
    is: every entry is checked against it.
    """

    meaning: str
    kind: str = "any"
    unit: str = ""
    low: float | str | None = None
    high: float | str | None = None
    open_low: bool = False
    open_high: bool = False
    default: object = None
    choices: tuple | Mapping = ()
    magnitude: bool = False
    size: int | str | None = None
    entry: Field | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Field kind {self.kind!r}: not one of {', '.join(KINDS)}")
        if self.kind == "choice" and not isinstance(self.choices, (tuple, Mapping)):
            raise ValueError("a choice field needs its choices: a tuple or a registry")
        if (self.size is not None and self.kind not in ("numbers", "list")) or (
            self.entry is not None and self.kind != "list"
        ):
            raise ValueError("only a numbers or list field has a size, only a list field an entry")

    @property
    def required(self) -> bool:
        """Whether the field must be given."""
        return self.default is REQUIRED

    def range(self) -> str:
        """The allowed range as text, or "" for a field without one."""
        if self.low is None and self.high is None:
            return ""
        text = range_text(self.low, self.high, self.open_low, self.open_high)
        return f"|x| in {text}" if self.magnitude else text

    def details(self) -> list[str]:
        """What the format shows in parentheses after the meaning: size, type, unit, range."""
        details = [part for part in (self.unit, self.range()) if part]
        if self.kind == "integer":
            details.insert(0, "an integer")
        if self.kind == "choice":
            details.insert(0, " | ".join(map(str, self.choices)))
        if self.size is not None:
            details.insert(0, f"{self.size} {'numbers' if self.kind == 'numbers' else 'entries'}")
        return details

    def doc(self) -> str:
        """The field's line in the format reference: meaning (size, unit, range), default, entry."""
        details = self.details()
        text = self.meaning + (f" ({', '.join(details)})" if details else "")
        if self.required:
            text += "; required"
        elif self.default is not None:
            text += f", default {_shown(self.default)}"
        return text + (f"; each: {self.entry.doc()}" if self.entry is not None else "")

    def bounds(self, given: Mapping[str, float] | None = None) -> tuple[float | None, float | None]:
        """The numeric bounds, named ones taken from `given`."""
        return _resolve(self.low, given), _resolve(self.high, given)

    def _size(self, given: Mapping[str, float] | None) -> int | None:
        return None if self.size is None else int(_resolve(self.size, given))

    def _about(self) -> str:
        """The meaning and unit, for a message on the field's shape."""
        return self.meaning + (f", {self.unit}" if self.unit else "")

    def check(self, value, where: str, bounds: Mapping[str, float] | None = None):
        """Check a given value (not None) against the field.

        Parameters
        ----------
        value : object
            The value as read from YAML.
        where : str
            The field's dotted path, for the message.
        bounds : mapping, optional
            The values of named bounds (``{"dt": 0.001}``).

        Returns
        -------
        object
            The value: a float for a number, an int for an integer, a float array for numbers,
            a list of the checked entries for a list with an `entry`, else as given.

        Raises
        ------
        ValueError
            One line naming `where` and what is allowed.
        """
        if self.kind in ("number", "integer"):
            low, high = self.bounds(bounds)
            number = check_number(
                value,
                where,
                low,
                high,
                self.open_low,
                self.open_high,
                integer=self.kind == "integer",
                unit=self.unit,
                magnitude=self.magnitude,
            )
            return int(number) if self.kind == "integer" else number
        if self.kind == "numbers":
            return self.check_array(value, where, bounds)
        if self.kind == "flag" and not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        if self.kind == "text" and not isinstance(value, str):
            raise ValueError(f"{where}: expected text, got {value!r}")
        if self.kind == "choice":
            one_of(dict.fromkeys(self.choices), value, where)
        if self.kind == "mapping" and not isinstance(value, Mapping):
            raise ValueError(f"{where}: expected a mapping, got {value!r}")
        if self.kind == "list":
            return self._check_list(value, where, bounds)
        return value

    def _check_list(self, value, where: str, bounds: Mapping[str, float] | None) -> list:
        if not isinstance(value, list):
            raise ValueError(f"{where}: expected a list, got {value!r}")
        size = self._size(bounds)
        if size is not None and len(value) != size:
            raise ValueError(f"{where}: expected a list of {size} entries ({self._about()}), got {value!r}")
        if self.entry is None:
            return value
        return [self.entry.check(v, f"{where}.{i}", bounds) for i, v in enumerate(value)]

    def check_array(self, value, where: str, bounds: Mapping[str, float] | None = None) -> np.ndarray:
        """A number or a list of numbers (of `size` numbers, if it has one), each in the field's
        range, as a float array.
        """
        low, high = self.bounds(bounds)
        size = self._size(bounds)
        if size is not None:
            if not isinstance(value, list) or len(value) != size:
                raise ValueError(f"{where}: expected {size} finite numbers ({self._about()}), got {value!r}")
            checked = [self._check_entry(v, f"{where}.{i}", low, high) for i, v in enumerate(value)]
            return np.array(checked, dtype=float)
        array = number_array(value, where)
        for index, entry in np.ndenumerate(array):
            self._check_entry(
                float(entry), where if array.ndim == 0 else f"{where}.{'.'.join(map(str, index))}", low, high
            )
        return array

    def _check_entry(self, value, where: str, low: float | None, high: float | None) -> float:
        """One number of a numbers field."""
        return check_number(
            value, where, low, high, self.open_low, self.open_high, unit=self.unit, magnitude=self.magnitude
        )

    def read(self, section: Mapping, name: str, path: str = "", bounds: Mapping[str, float] | None = None):
        """Read field `name` of `section` (at dotted `path`), its default where it is absent.

        Returns the checked value (see `check`), or the default, which is not checked.
        Raises a ValueError naming the field when it is required and absent, or not allowed.
        """
        where = f"{path}.{name}" if path else name
        value = section.get(name)
        if value is None:
            if self.required and self.kind == "choice":
                one_of(dict.fromkeys(self.choices), None, where)
            if self.required:
                allowed = ", ".join(self.details()) or ("" if self.kind == "any" else self.kind)
                raise ValueError(f"{where}: missing ({self.meaning}{'; ' + allowed if allowed else ''})")
            return self.default
        return self.check(value, where, bounds)

    def read_text(self, text: str, where: str, also: tuple = ()):
        """A number or integer field's value given as text (a command-line option, an environment
        variable), checked like a value read from YAML.

        `also` are values allowed besides the range (0 for "no limit"). Returns an int for an
        integer field, else a float. Raises a ValueError of one line naming `where` and what is
        allowed: for text that is no number, nan or inf as for a value outside the range.
        """
        if self.kind not in ("number", "integer"):
            raise TypeError(f"{where}: a {self.kind} field is not read from text")
        try:
            value = int(text, 10) if self.kind == "integer" else float(text)
        except (TypeError, ValueError):
            value = None
        if value is None or not is_number(value):
            allowed = " ".join(part for part in (self.range(), self.unit) if part)
            others = "".join(f" or {_shown(x)}" for x in also)
            what = "an integer" if self.kind == "integer" else "a finite number"
            raise ValueError(f"{where}: expected {what}{' in ' + allowed if allowed else ''}{others}, got {text!r}")
        if value in also:
            return value
        try:
            return self.check(value, where)
        except ValueError as err:
            if not also:
                raise
            raise ValueError(f"{err}; also allowed: {', '.join(map(_shown, also))}") from None

    def parse(self, option: str, also: tuple = ()):
        """An argparse `type` for a command-line option declared by this field (see `read_text`).

        A bad value is one argparse error (exit 2) naming `option`, which argparse prefixes, and
        the range.
        """
        import argparse

        def parse(text: str):
            try:
                return self.read_text(text, option, also)
            except ValueError as err:
                raise argparse.ArgumentTypeError(str(err).removeprefix(f"{option}: ")) from None

        return parse


Fields = Mapping[str, Field]
"""A mapping's declared fields: name -> its `Field`."""


def read_fields(
    section, fields: Fields, path: str = "", bounds: Mapping[str, float] | None = None, owner: str = ""
) -> dict:
    """Read every declared field of a mapping, in declaration order.

    Parameters
    ----------
    section : object
        The mapping as read from YAML (None: an empty one).
    fields : Fields
        Its declared fields.
    path : str
        Its dotted path ("" for the scenario itself).
    bounds : mapping, optional
        Values of named bounds; each number read is added, so a field may be bounded by one before
        it (the run's duration by its dt).
    owner : str
        Whose fields they are, for the unknown-field message (`check_fields`).

    Returns
    -------
    dict
        Each field's checked value, or its default where it is absent.
    """
    section = {} if section is None else check_fields(section, fields, path, owner)
    known = dict(bounds or {})
    values = {}
    for name, field in fields.items():
        values[name] = field.read(section, name, path, known)
        if is_number(values[name]):
            known[name] = values[name]
    return values


def _resolve(bound, given: Mapping[str, float] | None):
    """A bound (or a size) as a number: a named one taken from `given`."""
    if isinstance(bound, str):
        if not given or bound not in given:
            raise KeyError(f"the bound {bound!r} of this field is known only while a scenario is read")
        return float(given[bound])
    return bound


def _shown(value) -> str:
    """A default as the format shows it: YAML's words for booleans, none for an empty list."""
    if isinstance(value, (list, tuple)) and not value:
        return "none"
    if value == "":
        return '""'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def number_array(value, path: str, inf_ok: bool = False) -> np.ndarray:
    """A number or nested lists of numbers as a float array.

    Every entry must be a finite number (or inf, if `inf_ok`) and the lists of equal length; a
    string is not a list of characters and a boolean is not 1. Callers check the shape.
    Raises a ValueError naming `path` otherwise.
    """

    def entries(v):
        if isinstance(v, (list, tuple)):
            for x in v:
                yield from entries(x)
        else:
            yield v

    def ok(x) -> bool:
        return is_number(x) or (inf_ok and isinstance(x, Real) and not isinstance(x, bool) and math.isinf(x))

    if not all(ok(x) for x in entries(value)):
        raise ValueError(f"{path}: expected {'numbers' if inf_ok else 'finite numbers'}, got {value!r}")
    try:
        return np.array(value, dtype=float)
    except ValueError:
        raise ValueError(f"{path}: expected lists of equal length, got {value!r}") from None
