"""The deadline accounting (`core.deadlines`) as diagnostic_msgs/DiagnosticArray on /diagnostics.

/diagnostics is the standard topic of ROS diagnostics, which rqt_robot_monitor and the diagnostic
aggregator read. There is one DiagnosticStatus per source, an agent's commands for the sim or a
neighbour's signals for an agent: OK when every step had the newest data, WARN when some ran on
late data, ERROR when some was missed, older than the delay the start check found stable. Values
are strings, as KeyValue has them: counts, ages in ms, and whatever the node adds, like the sim's
tick jitter.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from sync_control.core.deadlines import AgeStats

from .convert import time_msg


def deadline_array(
    node: str, what: str, stats: AgeStats, dt_s: float, t_ns: int, run_id: str, extra: dict | None = None
) -> DiagnosticArray:
    """`node`'s accounting of `what` it waited for (e.g. "commands"), stamped with sim time t_ns."""
    msg = DiagnosticArray()
    msg.header.stamp = time_msg(t_ns)
    msg.header.frame_id = run_id
    for entry in stats.summary(dt_s):
        level = (
            DiagnosticStatus.ERROR
            if entry["missed"]
            else DiagnosticStatus.WARN
            if entry["late"]
            else DiagnosticStatus.OK
        )
        values = {k: v for k, v in entry.items() if k != "source"} | (extra or {})
        msg.status.append(
            DiagnosticStatus(
                level=level,
                name=f"{node}: {what} of {entry['source']}",
                hardware_id=entry["source"],
                message=f"{entry['late']} late, {entry['missed']} missed of {entry['steps']} steps; "
                f"age p50 {entry['age_p50_ms']:.1f} ms, p99 {entry['age_p99_ms']:.1f} ms",
                values=[KeyValue(key=k, value=f"{v:g}" if isinstance(v, float) else str(v)) for k, v in values.items()],
            )
        )
    return msg
