"""Hysteresis on a node's RUNNING/DEGRADED status: a cause that comes and goes gives one DEGRADED.

A neighbour's data stale one step in two under load then gives one DEGRADED, not a status
message per step. DEGRADED is reported at once; RUNNING again only once nothing has asked for
DEGRADED for `hold_s`; a new DEGRADED detail at most every `hold_s`. Every other state, STARTING,
READY, DONE or FAILED, passes at once.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class StatusHysteresis:
    """The hysteresis of one node's status.

    Parameters
    ----------
    running, degraded : int
        The codes of RUNNING and DEGRADED (sync_msgs/NodeStatus).
    hold_s : float
        The hold time (s).
    shown : tuple of (int, str) or None
        The (state, detail) shown last; None before the first, or to let the next one pass.
    shown_at : float
        When it was shown (s).
    clear_since : float or None
        Since when RUNNING has been asked for while DEGRADED is shown (s).
    """

    running: int
    degraded: int
    hold_s: float = 0.5
    shown: tuple[int, str] | None = None
    shown_at: float = float("-inf")
    clear_since: float | None = None

    def offer(self, state: int, detail: str, now_s: float) -> tuple[int, str] | None:
        """The status to publish now for a requested one.

        Parameters
        ----------
        state : int
            The requested state.
        detail : str
            Its detail.
        now_s : float
            The time now (s), of a steady clock.

        Returns
        -------
        tuple of (int, str) or None
            (state, detail) to publish, or None to keep the shown one.
        """
        wanted = (state, detail)
        if wanted == self.shown:
            self.clear_since = None
            return None
        shown_state = self.shown[0] if self.shown else None
        if shown_state == self.degraded and state == self.running:
            if self.clear_since is None:
                self.clear_since = now_s
            if now_s - self.clear_since < self.hold_s:
                return None
        elif shown_state == self.degraded and state == self.degraded:
            self.clear_since = None
            if now_s - self.shown_at < self.hold_s:
                return None
        self.shown, self.shown_at, self.clear_since = wanted, now_s, None
        return wanted
