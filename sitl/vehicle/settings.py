"""The vehicle's settings beyond the autopilot gains, typed (the MAVLink parameters map here)."""

from __future__ import annotations

from dataclasses import dataclass, field

from sitl.ocean.contact import ContactAction
from sitl.vehicle.failsafe import BatteryFailsafe, GcsFailsafe, LeakAction
from sitl.vehicle.fence import FenceSettings
from sitl.vehicle.pilot import PilotSettings

#: Mission cruise speed through the water (m/s), ArduSub's WPNAV_SPEED default 150 cm/s.
DEFAULT_CRUISE_SPEED_M_S = 1.5


@dataclass(frozen=True, slots=True, kw_only=True)
class Settings:
    """Vehicle settings (SI).

    Attributes:
        cruise_speed_m_s: AUTO's speed through the water unless a mission item sets one.
        gcs_failsafe: What a lost ground-station link does.
        battery_failsafe: The BATT_* thresholds and actions.
        pilot: RC overrides, joystick gain and buttons, the pilot failsafe, pilot speeds.
        surface_depth_m: Shallower than this the vehicle counts as at the surface (m):
            GNSS fix, floating (SURFACE_DEPTH, ArduSub's -10 cm; here -50 cm, a hull radius
            plus waves).
        on_bottom_contact: What the vehicle does when its hull touches the seafloor
            (FS_BOTTOM_ENABLE: record, warn, or abort to the surface as a REMUS does).
        surftrak_ceiling_m: SURFTRAK never holds shallower than this depth (m; SURFTRAK_DEPTH,
            ArduSub's -50 cm).
        circle_radius_m: The circle CIRCLE and POSHOLD fly (m; CIRCLE_RADIUS, ArduSub's
            10 m; no less than the vehicle's turning circle).
        circle_clockwise: Their direction seen from above (the sign of CIRCLE_RATE).
        fence: The geofence (FENCE_*, ``sitl.vehicle.fence``).
        mission_restart: Entering AUTO restarts the mission from item 1 (MIS_RESTART = 1);
            False: it resumes at its current item (ArduSub's default).
        leak_action: What a leak a detector reports does (FS_LEAK_ENABLE, ArduSub's 1: warn).
    """

    cruise_speed_m_s: float = DEFAULT_CRUISE_SPEED_M_S
    gcs_failsafe: GcsFailsafe = field(default_factory=GcsFailsafe)
    battery_failsafe: BatteryFailsafe = field(default_factory=BatteryFailsafe)
    pilot: PilotSettings = field(default_factory=PilotSettings)
    surface_depth_m: float = 0.5
    on_bottom_contact: ContactAction = ContactAction.SURFACE
    surftrak_ceiling_m: float = 0.5
    circle_radius_m: float = 10.0
    circle_clockwise: bool = True
    fence: FenceSettings = field(default_factory=FenceSettings)
    mission_restart: bool = False
    leak_action: LeakAction = LeakAction.WARN
