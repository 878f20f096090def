"""The ground station's heartbeat, heard or missed: ArduSub's GCS failsafe (FS_GCS_ENABLE).

A HEARTBEAT from the ground station (``MAV_GCS_SYSID``) is heard by ``heard``; the run loop
calls ``MavlinkVehicle.check_failsafes`` a few times a second, which asks ``check``: after
``FS_GCS_TIMEOUT`` of silence, while armed, the failsafe triggers (a CRITICAL text and the
action ``FS_GCS_ENABLE`` names: warn only, disarm, hold depth, surface) and clears when the
heartbeat returns (``sitl.vehicle.failsafe.gcs_transition`` decides). The silence is
measured in wall time, or in simulated time with ``sim_clock`` (lock-step tests).
"""

from __future__ import annotations

from collections.abc import Callable

from sitl.core import Simulation
from sitl.vehicle import Mode, Severity
from sitl.vehicle.failsafe import ACTION_TEXT, GcsAction, Transition, gcs_transition

#: The failsafe's name in the core's set of failsafes in force.
GCS_FAILSAFE = "gcs"


class GcsWatch:
    """When the ground station was last heard (wall and simulated time), and the check."""

    def __init__(self) -> None:
        self.wall: float | None = None
        self.t: float | None = None

    def heard(self, *, wall_now: float, t: float) -> None:
        """A HEARTBEAT from the ground station now (wall s, simulated s)."""
        self.wall, self.t = wall_now, t

    def forget(self) -> None:
        """A reboot: wait for a heartbeat again."""
        self.wall = self.t = None

    def check(self, sim: Simulation, *, wall_now: float, gcs_sysid: Callable[[], int]) -> None:
        """Trigger, clear or reset the failsafe on ``sim`` (its events say so)."""
        fs = sim.settings.gcs_failsafe
        last = self.t if fs.sim_clock else self.wall
        now = sim.t if fs.sim_clock else wall_now
        active = GCS_FAILSAFE in sim.failsafes
        change = gcs_transition(fs, silence_s=None if last is None else now - last,
                                is_active=active, is_armed=sim.armed)  # fmt: skip
        if change is Transition.TRIGGERED:
            sim.set_failsafe(GCS_FAILSAFE, active=True)
            sim.notify(f"MYGCS: {gcs_sysid()}, heartbeat lost: {ACTION_TEXT[fs.action]}",
                       Severity.CRITICAL)  # fmt: skip
            if fs.action is GcsAction.DISARM:
                sim.disarm()
            elif fs.action in (GcsAction.DEPTH_HOLD, GcsAction.SURFACE):
                sim.set_mode(Mode.ALT_HOLD if fs.action is GcsAction.DEPTH_HOLD else Mode.SURFACE)
        elif change is Transition.CLEARED:
            sim.set_failsafe(GCS_FAILSAFE, active=False)
            sim.notify("GCS Failsafe Cleared", Severity.NOTICE)
        elif change is Transition.RESET:
            sim.set_failsafe(GCS_FAILSAFE, active=False)
