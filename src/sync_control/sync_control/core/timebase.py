"""Sample times: t_k = k * dt with dt an integer number of nanoseconds.

Stamps are exact integers (k * dt_ns), and every node and the in-process reference turn them into
seconds the same way, so a lockstep run and the reference evaluate plans and disturbances at
bit-identical times.
"""


def step_time(k: int, dt_ns: int) -> float:
    """t_k in seconds."""
    return k * dt_ns * 1e-9
