"""Declared fields: each field of a scenario mapping or CLI option says once what it is.

A `Field` holds a field's meaning, kind, unit, range and default. `Field.read` checks a value
against it and `Field.doc` is its line in the format reference, so a range is written once. A
mapping declares its fields as `Fields`, a dict of name to `Field` in the order they are read::

    FIELDS: Fields = {
        "dt": Field("the control period", "number", "s", 1e-5, 1.0, default=REQUIRED),
        "duration": Field("the run's length", "number", "s", "dt", 3600.0, default=REQUIRED),
        "axes": Field("world axes", "list", size="n", entry=Field("an axis", "integer", "", 0, 2)),
    }
    values = read_fields(section, FIELDS, "plan", {"n": 2})

The kinds, and what `Field.check` accepts and returns:

- number: a finite real number, as a float; integer: a whole number, as an int;
- numbers: a number or nested lists of numbers, as a float array; with `size`, a list of exactly
  `size` numbers;
- list: a list, of `size` entries if given, each checked against `entry` if given;
- flag: true or false; text: a string; mapping: a mapping; any: anything, as given;
- choice: one of `choices`, as given; the choices are a tuple or a registry dict, read when a
  value is checked.

A boolean is never a number. The range [low, high] applies to every number; None is no bound,
`open_low` / `open_high` exclude a bound and `magnitude` bounds |x| instead of x. A bound or a
size may be a name ("dt", "n") whose value the reader is given in `bounds`; `read_fields` adds
every number it reads, so a field may be bounded by one declared before it. An absent field, or
one given as null, takes its `default` unchecked; `default=REQUIRED` makes it required. Every
error is a ValueError of one line that names the field's dotted path.

`check_number` is the one number check of the stack: fields, gains (`core.params.ParameterSpec`)
and command-line options (`Field.parse`) all go through it.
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
"""The kinds of field (module docstring)."""


def is_number(value) -> bool:
    """Whether `value` is a finite real number; a boolean is not one, though YAML's true equals 1.

    Parameters
    ----------
    value : object
        The value to test.

    Returns
    -------
    bool
        True for a finite int, float or numpy number that is not a bool.
    """
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


def _is_real(value) -> bool:
    """A real number, finite or not (a boolean is not one)."""
    return isinstance(value, Real) and not isinstance(value, bool)


def _admits_inf(low, high, open_low: bool, open_high: bool) -> bool:
    """Whether a range includes an infinity: a bound at +-inf that is not open."""
    return (high == math.inf and not open_high) or (low == -math.inf and not open_low)


def format_bound(bound: float | str) -> str:
    """A range bound as the messages and the format show it: 1e-5, 3600, 1000000, 1e12, inf, n.

    Parameters
    ----------
    bound : float or str
        A number, or the name of a bound known when a scenario is read (shown as it is).

    Returns
    -------
    str
        Whole numbers up to 1e6 in digits, 1e-4 <= |x| < 1e7 in up to 12 significant digits,
        others as a mantissa and exponent without padding (1e-5, 1.5e7).
    """
    if isinstance(bound, str):
        return bound
    if not math.isfinite(bound) or (float(bound).is_integer() and abs(bound) <= 1e6):
        return f"{bound:g}" if not math.isfinite(bound) else str(int(bound))
    if 1e-4 <= abs(bound) < 1e7:
        return f"{bound:.12g}"
    mantissa, _, exponent = f"{bound:.12e}".partition("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def range_text(low, high, open_low: bool = False, open_high: bool = False) -> str:
    """A range in interval notation: [1e-5, 1], (0, 3600], [0, inf).

    Parameters
    ----------
    low, high : float, str or None
        The bounds (`format_bound`); None for no bound, shown as an open -inf or inf.
    open_low, open_high : bool
        Whether a bound itself is outside the range.

    Returns
    -------
    str
        The interval.
    """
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
    allowed: str | None = None,
) -> float:
    """Check one number against its range.

    Parameters
    ----------
    value : object
        The value to check.
    where : str
        What the value is, for the message (a dotted path or an option).
    low, high : float or None
        The range's bounds; None for no bound. An infinite bound that is not open admits that
        infinity (high = inf: the range (0, inf] of a limit that may be absent).
    open_low, open_high : bool
        Whether a bound itself is outside the range.
    integer : bool
        Whether the value must be a whole number.
    unit : str
        The value's unit, for the message.
    magnitude : bool
        Whether the range bounds |value| instead of the value.
    allowed : str, optional
        The range as the message shows it, where it says more than `low` and `high` (a named
        bound with its value: ``[0, load_mass_kg = 12]``).

    Returns
    -------
    float
        The value as a float.

    Raises
    ------
    ValueError
        One line naming `where`, the value and the allowed range.
    """
    infinite = _admits_inf(low, high, open_low, open_high)
    what = "an integer" if integer else "a number" if infinite else "a finite number"
    if not (is_number(value) or (infinite and _is_real(value) and math.isinf(value))):
        raise ValueError(f"{where}: expected {what}, got {value!r}")
    size = abs(value) if magnitude else value
    # No bound: any finite value; an infinite one only where the other bound admits it.
    below = (size <= low if open_low else size < low) if low is not None else size == -math.inf
    above = (size >= high if open_high else size > high) if high is not None else size == math.inf
    if below or above:
        shown = str(value)
        units = f" {unit}" if unit not in ("", "1") else ""  # "1": dimensionless
        allowed = allowed or range_text(low, high, open_low, open_high)
        raise ValueError(f"{where}: {shown} outside the allowed range {'|x| in ' if magnitude else ''}{allowed}{units}")
    if integer and not float(value).is_integer():
        raise ValueError(f"{where}: {value!r} is not an integer")
    return float(value)


def field_path(path: str, name) -> str:
    """The dotted path of field `name` under `path`.

    Parameters
    ----------
    path : str
        The path of the mapping ("" for the top level).
    name : object
        The field's name or a list index; one that is not printable text shows as its repr, so
        that a message stays one line.

    Returns
    -------
    str
        "path.name", or the name alone at the top level.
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
        If `value` is not a mapping, or naming the first unknown field by its dotted path and
        listing the allowed ones.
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
    """The entry of `table` that `value` names.

    Parameters
    ----------
    table : mapping
        The choices by name; a name may be a number, like a branch's 1 or -1.
    value : object
        The name given; None if it is absent.
    path : str
        The dotted path of the value, for the message.

    Returns
    -------
    object
        table[value].

    Raises
    ------
    ValueError
        Naming `path` and the names, if `value` is absent, a boolean, not a str or number, or not
        a name of `table`.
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
    """One declared field: its meaning, kind, unit, range and default (module docstring).

    Parameters
    ----------
    meaning : str
        What the field is, as the format reference prints it.
    kind : str
        One of `KINDS`.
    unit : str
        The unit of its numbers ("" for none).
    low, high : float, str or None
        The range's bounds; a name ("dt", "n") is a value given in `bounds` when it is read.
    open_low, open_high : bool
        Whether a bound itself is outside the range.
    default : object
        The value of an absent field, not checked; `REQUIRED` for a field that must be given.
    choices : tuple or mapping
        A choice field's choices: a tuple, or a registry dict read when a value is checked.
    magnitude : bool
        Whether the range bounds |x| instead of x.
    size : int, str or None
        The number of numbers of a numbers field, or of entries of a list field; may be a name
        like a bound ("n": one per agent).
    entry : Field or None
        What every entry of a list field is checked against.

    one_for_all : bool
        For a numbers field with a size: a single number stands for every entry.

    Raises
    ------
    ValueError
        On an unknown kind, a choice field whose choices are neither a tuple nor a mapping, a
        size on a field that is neither numbers nor list, or an entry on one that is no list.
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
    one_for_all: bool = False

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
        """The allowed range as text, or "" for a field without one.

        Returns
        -------
        str
            `range_text` of the bounds as declared (names shown as names), prefixed "|x| in "
            for a magnitude.
        """
        if self.low is None and self.high is None:
            return ""
        text = range_text(self.low, self.high, self.open_low, self.open_high)
        return f"|x| in {text}" if self.magnitude else text

    def details(self) -> list[str]:
        """What the format shows in parentheses after the meaning.

        Returns
        -------
        list of str
            In this order, those that apply: the size ("3 numbers", "n entries"), "an integer" or
            the choices ("a | b"), the unit and the range.
        """
        details = [part for part in (self.unit, self.range()) if part]
        if self.size is not None:
            one, many = ("number", "numbers") if self.kind == "numbers" else ("entry", "entries")
            per = f"one {one} per {self.size}" if isinstance(self.size, str) else f"{self.size} {many}"
            details.insert(0, f"one number or {per}" if self.one_for_all else per)
        if self.kind == "integer":
            details.insert(0, "an integer")
        if self.kind == "choice":
            details.insert(0, " | ".join(map(str, self.choices)))
        return details

    def doc(self) -> str:
        """The field's line in the format reference.

        Returns
        -------
        str
            The meaning, its `details` in parentheses, then "; required" or ", default x", then
            "; each: " and the entry's line for a list field with an entry.
        """
        details = self.details()
        text = self.meaning + (f" ({', '.join(details)})" if details else "")
        if self.required:
            text += "; required"
        elif self.default is not None:
            text += f", default {_shown(self.default)}"
        return text + (f"; each: {self.entry.doc()}" if self.entry is not None else "")

    def bounds(self, given: Mapping[str, float] | None = None) -> tuple[float | None, float | None]:
        """The numeric bounds, named ones taken from `given`.

        Parameters
        ----------
        given : mapping, optional
            The values of named bounds.

        Returns
        -------
        tuple of (float or None, float or None)
            low and high; None where there is no bound.

        Raises
        ------
        KeyError
            If a bound is a name that `given` does not hold.
        """
        return _resolve(self.low, given), _resolve(self.high, given)

    def count(self, given: Mapping[str, float] | None = None) -> int | None:
        """How many entries a sized field takes.

        Parameters
        ----------
        given : mapping, optional
            The values of named sizes and bounds.

        Returns
        -------
        int or None
            The size, a named one taken from `given`; None for a field of any length.
        """
        return None if self.size is None else int(_resolve(self.size, given))

    def _about(self) -> str:
        """The meaning and unit, for a message on the field's shape."""
        return self.meaning + (f", {self.unit}" if self.unit else "")

    def _allowed(self, low, high) -> str | None:
        """The range with its named bounds' values, [0, load_mass_kg = 12]; None if none is named."""
        if not isinstance(self.low, str) and not isinstance(self.high, str):
            return None

        def shown(bound, value):
            return f"{bound} = {value:g}" if isinstance(bound, str) else bound

        return range_text(shown(self.low, low), shown(self.high, high), self.open_low, self.open_high)

    def check(self, value, where: str, bounds: Mapping[str, float] | None = None):
        """Check a value that is given (not None) against the field.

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
        KeyError
            If a bound or the size is a name that `bounds` does not hold.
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
                allowed=self._allowed(low, high),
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
        size = self.count(bounds)
        if size is not None and len(value) != size:
            raise ValueError(f"{where}: expected a list of {size} entries ({self._about()}), got {value!r}")
        if self.entry is None:
            return value
        return [self.entry.check(v, f"{where}.{i}", bounds) for i, v in enumerate(value)]

    def check_array(self, value, where: str, bounds: Mapping[str, float] | None = None) -> np.ndarray:
        """Check a numbers field's value: a number or nested lists of numbers, each in range.

        Parameters
        ----------
        value : object
            The value as read from YAML; with a `size` n, a list of n numbers (a single number
            standing for all where `one_for_all`, or where n is 1).
        where : str
            The field's dotted path; a message on one entry names it (where.1).
        bounds : mapping, optional
            The values of named bounds and of a named size.

        Returns
        -------
        numpy.ndarray
            The numbers as a float array, of the value's shape (0-d for a number); with a size
            n, of n entries.

        Raises
        ------
        ValueError
            One line naming `where` or the entry and what is allowed.
        """
        low, high = self.bounds(bounds)
        allowed = self._allowed(low, high)
        n = self.count(bounds)
        if n is None:
            array = number_array(value, where, _admits_inf(low, high, self.open_low, self.open_high))
            for index, entry in np.ndenumerate(array):
                path = where if array.ndim == 0 else f"{where}.{'.'.join(map(str, index))}"
                self._check_entry(float(entry), path, low, high, allowed)
            return array
        listed = isinstance(value, (list, tuple, np.ndarray))
        if (not listed or len(value) == 1) and (self.one_for_all or n == 1):
            single = value[0] if listed else value
            return np.full(n, self._check_entry(single, where, low, high, allowed))
        if not listed or len(value) != n:
            per = f" (one per {self.size})" if isinstance(self.size, str) else ""
            need = f"one number or {n}" if self.one_for_all and n != 1 else f"{n} number{'s' if n != 1 else ''}"
            raise ValueError(f"{where}: need {need}{per}, got {value!r}")
        return np.array([self._check_entry(v, f"{where}.{i}", low, high, allowed) for i, v in enumerate(value)])

    def _check_entry(self, value, where: str, low: float | None, high: float | None, allowed: str | None) -> float:
        """One number of a numbers field."""
        return check_number(
            value,
            where,
            low,
            high,
            self.open_low,
            self.open_high,
            unit=self.unit,
            magnitude=self.magnitude,
            allowed=allowed,
        )

    def read(self, section: Mapping, name: str, path: str = "", bounds: Mapping[str, float] | None = None):
        """Read field `name` of a mapping, its default where it is absent or null.

        Parameters
        ----------
        section : mapping
            The mapping as read from YAML.
        name : str
            The field's name in it.
        path : str
            The mapping's dotted path ("" for the top level).
        bounds : mapping, optional
            The values of named bounds (`check`).

        Returns
        -------
        object
            The checked value (`check`), or the default, which is not checked (a sized numbers
            field's default number is given as one entry each).

        Raises
        ------
        ValueError
            Naming the field when it is required and absent, or its value is not allowed.
        """
        where = f"{path}.{name}" if path else name
        value = section.get(name)
        if value is None:
            if self.required and self.kind == "choice":
                one_of(dict.fromkeys(self.choices), None, where)
            if self.required:
                allowed = ", ".join(self.details()) or ("" if self.kind == "any" else self.kind)
                raise ValueError(f"{where}: missing ({self.meaning}{'; ' + allowed if allowed else ''})")
            if self.kind == "numbers" and self.size is not None and _is_real(self.default):
                # A sized field's default number stands for each entry (0: one zero per DOF).
                return np.full(self.count(bounds), float(self.default))
            return self.default
        return self.check(value, where, bounds)

    def read_text(self, text: str, where: str, also: tuple = ()):
        """A number or integer field's value given as text, checked like a value read from YAML.

        Parameters
        ----------
        text : str
            The text, from a command-line option or an environment variable.
        where : str
            The option's or variable's name, for the message.
        also : tuple
            Values allowed besides the range, returned as they are (0 for "no limit").

        Returns
        -------
        int or float
            An int for an integer field, else a float.

        Raises
        ------
        ValueError
            One line naming `where` and what is allowed, for text that is no number (nan, inf,
            "1.5" for an integer) as for a value outside the range.
        TypeError
            If the field is neither a number nor an integer field.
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
        """An argparse `type` for a command-line option declared by this field.

        Parameters
        ----------
        option : str
            The option's name ("--rate").
        also : tuple
            Values allowed besides the range (`read_text`).

        Returns
        -------
        callable
            text -> value as `read_text` gives it; a bad value raises argparse.ArgumentTypeError,
            which argparse reports as one error naming the option (exit 2).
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
        Values of named bounds; each field's number, read or default, is added under its name, so
        a field may be bounded by one before it (the run's duration by its dt).
    owner : str
        Whose fields they are, for the unknown-field message (`check_fields`).

    Returns
    -------
    dict
        Each field's checked value, or its default where it is absent.

    Raises
    ------
    ValueError
        One line naming the first field that is unknown, missing or not allowed.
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
    """A number or nested lists of numbers as a float array; callers check the shape.

    Parameters
    ----------
    value : object
        The value as read from YAML, or a numpy array (read as its lists).
    path : str
        Its dotted path, for the message.
    inf_ok : bool
        Whether inf and -inf are allowed besides finite numbers.

    Returns
    -------
    numpy.ndarray
        The value as a float array.

    Raises
    ------
    ValueError
        Naming `path`, if an entry is no number (a string, a boolean) or the lists differ in
        length.
    """
    if isinstance(value, np.ndarray):
        value = value.tolist()

    def entries(v):
        if isinstance(v, (list, tuple)):
            for x in v:
                yield from entries(x)
        else:
            yield v

    def ok(x) -> bool:
        return is_number(x) or (inf_ok and _is_real(x) and math.isinf(x))

    if not all(ok(x) for x in entries(value)):
        raise ValueError(f"{path}: expected {'numbers' if inf_ok else 'finite numbers'}, got {value!r}")
    try:
        return np.array(value, dtype=float)
    except ValueError:
        raise ValueError(f"{path}: expected lists of equal length, got {value!r}") from None
