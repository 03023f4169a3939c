"""Command-line options that take a number, each declared once by a `Field`.

Every CLI of sync_tools and sync_bench adds such an option by `add_option`: the field's meaning,
unit, range and default are the option's help, its default and its check, so a range is written
in the declaration only. A bad value is one argparse error line naming the option and what is
allowed (`Field.parse`), exit code 2.
"""

from __future__ import annotations

import argparse

from sync_control.core.fields import Field


def add_option(parser, field: Field, *flags: str, also: tuple = (), **kwargs) -> argparse.Action:
    """Add the option `flags` (or a positional argument) declared by `field` to `parser`.

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
        Where the option goes.
    field : Field
        Its declaration: a number or an integer field.
    *flags : str
        Its names ("-n", "--times"), or a positional argument's name.
    also : tuple
        Values allowed besides the field's range (0 for "no limit"); the meaning says what they do.
    **kwargs
        The rest of `add_argument` (metavar, nargs, const, dest); a default given here replaces the
        field's (argparse.SUPPRESS for a subcommand's copy of a global option). No help: it is the
        field's doc line.

    Returns
    -------
    argparse.Action
        The added action.
    """
    positional = not flags[0].startswith("-")
    if field.required and not positional:
        kwargs.setdefault("required", True)
    elif not field.required:
        default = field.default
        kwargs.setdefault("default", list(default) if isinstance(default, tuple) else default)
    return parser.add_argument(
        *flags, type=field.parse(max(flags, key=len), also), help=field.doc().replace("%", "%%"), **kwargs
    )
