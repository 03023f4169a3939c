"""The synchronization laws, by name (`LAWS`): each module registers the laws it defines.

A new law is a new module here that decorates its class with `register_law`, plus its import below.
"""

from . import formation, manipulator, master_slave, multiaxis, pid, robust  # noqa: F401  (registration)
from .base import LAWS, Effort, LawState, Stateless, SynchronizationLaw, build_law, register_law

__all__ = ["LAWS", "Effort", "LawState", "Stateless", "SynchronizationLaw", "build_law", "register_law"]
