"""Registries: plain dicts of names to classes, filled by the modules that define the classes."""

from __future__ import annotations

from collections.abc import Callable


def registrar(table: dict, key: str = "name") -> Callable[[type], type]:
    """A class decorator that files each class in `table` under its attribute `key`."""

    def register(cls: type) -> type:
        table[getattr(cls, key)] = cls
        return cls

    return register
