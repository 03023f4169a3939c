"""Registries: plain dicts of names to classes, filled by the modules that define the classes."""

from __future__ import annotations

from collections.abc import Callable


def registrar(table: dict, key: str = "name") -> Callable[[type], type]:
    """A class decorator that files each class in a registry under one of its attributes.

    Parameters
    ----------
    table : dict
        The registry.
    key : str
        The class attribute whose value names the class in it.

    Returns
    -------
    callable
        The decorator; it returns the class unchanged.
    """

    def register(cls: type) -> type:
        table[getattr(cls, key)] = cls
        return cls

    return register
