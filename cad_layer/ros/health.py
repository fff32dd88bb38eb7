"""The level and message of the node's /diagnostics summaries, from its counters (no rospy here,
so that the rules are tested without a roscore)."""

from __future__ import annotations

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels

# Counters that mean a cloud was used worse than it could be (WARN), from the node and the runtime.
FAULTS = ("wrong_frame", "malformed", "empty", "no_sensor_height", "no_pose", "failed", "expired",
          "time_jumps", "pose_jumps")  # fmt: skip


def diagnosis(arrived: int, stopped: bool, period: dict) -> tuple[int, str]:
    """The level and message of one summary: STALE before the first cloud or once clouds stopped
    arriving, else from the counts of its period (since the last summary): ERROR when clouds came
    but none was published, WARN when any was dropped or degraded, OK otherwise."""
    if arrived == 0:
        return STALE, "waiting for clouds"
    if stopped:
        return STALE, "input stopped"
    faults = ", ".join(f"{name} {period[name]}" for name in FAULTS if period.get(name, 0) > 0)
    if period.get("arrived", 0) > 0 and period.get("published", 0) == 0 and faults:
        return ERROR, f"nothing published: {faults}"
    if faults:
        return WARN, f"running; in the last period: {faults}"
    return OK, "running"
