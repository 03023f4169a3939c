"""Sample times: t_k = k * dt with dt an integer number of nanoseconds.

Stamps are exact integers (k * dt_ns), and every node and the in-process reference turn them into
seconds the same way, so a lockstep run and the reference evaluate plans and disturbances at
bit-identical times.

The sim publishes /clock every `clock_stride` steps: every step up to 1 kHz, every few steps at
shorter periods, as simulators publish their clock at a bounded rate. Nothing steps by /clock:
agents take their time from their data's stamps, and the planner publishes far enough ahead.
"""

CLOCK_MIN_PERIOD_NS = 1_000_000  # /clock at most every 1 ms of sim time


def step_time(k: int, dt_ns: int) -> float:
    """t_k = k dt.

    Parameters
    ----------
    k : int
        The step.
    dt_ns : int
        The period (ns).

    Returns
    -------
    float
        t_k (s), computed the same way by every node.
    """
    return k * dt_ns * 1e-9


def clock_stride(dt_ns: int) -> int:
    """The steps between two /clock messages: the fewest that span at least CLOCK_MIN_PERIOD_NS.

    Parameters
    ----------
    dt_ns : int
        The period (ns).

    Returns
    -------
    int
        4 at the Ch.3 axes' 0.25 ms, 1 at 1 ms and longer periods.
    """
    return max(1, -(-CLOCK_MIN_PERIOD_NS // dt_ns))
