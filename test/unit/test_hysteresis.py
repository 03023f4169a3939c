"""Status hysteresis (`core.hysteresis`): one DEGRADED for a cause that comes and goes every step."""

from sync_control.core.hysteresis import StatusHysteresis

RUNNING, DEGRADED, DONE = 2, 3, 4


def test_a_flapping_cause_gives_one_degraded_and_one_running_after_the_hold():
    h = StatusHysteresis(RUNNING, DEGRADED, hold_s=0.5)
    shown = [h.offer(RUNNING, "", 0.0)]
    t = 0.0
    for k in range(1000):  # 1 s of a cause present every other 1 ms step
        t = 0.001 * k + 0.001
        shown.append(h.offer(DEGRADED, "stale", t) if k % 2 else h.offer(RUNNING, "", t))
    published = [s for s in shown if s is not None]
    assert published == [(RUNNING, ""), (DEGRADED, "stale")]
    # clear from now on: RUNNING again only after 0.5 s without a DEGRADED request
    assert h.offer(RUNNING, "", t + 0.1) is None
    assert h.offer(RUNNING, "", t + 0.49) is None
    assert h.offer(RUNNING, "", t + 0.61) == (RUNNING, "")


def test_a_new_reason_waits_the_hold_and_terminal_states_pass_at_once():
    h = StatusHysteresis(RUNNING, DEGRADED, hold_s=0.5)
    assert h.offer(DEGRADED, "a", 0.0) == (DEGRADED, "a")
    assert h.offer(DEGRADED, "b", 0.2) is None
    assert h.offer(DEGRADED, "b", 0.6) == (DEGRADED, "b")
    assert h.offer(DONE, "", 0.61) == (DONE, "")
