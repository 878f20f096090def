"""ArduSub-style GCS failsafe: FS_GCS_ENABLE / FS_GCS_TIMEOUT, timed in wall time by default.

Armed only after a HEARTBEAT from the ground station sysid (MAV_GCS_SYSID) has been seen; acts
only while armed. The timeout runs on the wall clock so that a speed-up does not trip it
(FS_GCS_SIMTIME = 1 uses simulated time instead). Actions: 1 warn, 2 disarm, 3 depth hold
(ALT_HOLD), 4 surface (SURFACE). A STATUSTEXT announces the failsafe and its clearing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sitl.paramdefs import FS_GCS_ACTIONS
from sitl.vehicle import Mode

if TYPE_CHECKING:
    from sitl.sim import Sim


def check_gcs(sim: Sim) -> None:
    """Run the GCS-failsafe check once (the loop calls this a few times per second)."""
    h = sim.handlers
    action = int(sim.params.get("FS_GCS_ENABLE"))
    sim_clock = sim.params.get("FS_GCS_SIMTIME") == 1.0
    last = sim.last_gcs_heartbeat_t if sim_clock else sim.last_gcs_heartbeat_wall
    if last is None or action == 0:
        h.failsafe_active = False
        return
    now = sim.t if sim_clock else sim.wall_now
    lost = now - last > sim.params.get("FS_GCS_TIMEOUT")
    if lost and not h.failsafe_active and sim.vehicle.armed:
        h.failsafe_active = True
        gcs = int(sim.params.get("MAV_GCS_SYSID"))
        sim.statustext(f"MYGCS: {gcs}, heartbeat lost: {FS_GCS_ACTIONS[action]}", 2)
        if action == 2:
            sim.vehicle.arm(False, sim.s)
        elif action in (3, 4):
            sim.vehicle.set_mode(Mode.ALT_HOLD if action == 3 else Mode.SURFACE, sim.s)
    elif not lost and h.failsafe_active:
        h.failsafe_active = False
        sim.statustext("GCS Failsafe Cleared", 5)
