"""Locking a node process's memory, when its launcher asks (the scenario's `scheduling.lock_memory`).

A step of a realtime loop must not wait for a page to come in: the process locks what it has and
what it will map (mlockall) before it creates its nodes.
"""

from __future__ import annotations

import ctypes
import os

LOCK_MEMORY_ENV = "SYNC_LOCK_MEMORY"
"""Set to 1 in the environment of a process that must lock its memory."""
MCL_CURRENT, MCL_FUTURE = 1, 2  # <sys/mman.h>


def lock_memory() -> None:
    """Lock this process's memory, present and future (mlockall), if its launcher asked (LOCK_MEMORY_ENV).

    Raises
    ------
    OSError
        If the OS refuses.
    """
    if os.environ.get(LOCK_MEMORY_ENV) != "1":
        return
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, f"mlockall: {os.strerror(errno)}")
