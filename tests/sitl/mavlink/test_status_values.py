"""sitl/mavlink/status_values.py: MAVLink's numbers, and unset targets as NaN."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.state import I_PSI, I_Z
from sitl.mavlink import status_values as sv
from sitl.vehicle.modes import Mode

NAN = math.nan


def test_the_constants_are_mavlinks():
    want = {
        "MAV_TYPE_SUBMARINE": mavlink.MAV_TYPE_SUBMARINE,
        "MAV_AUTOPILOT_ARDUPILOTMEGA": mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        "MAV_MODE_FLAG_GUIDED_ENABLED": mavlink.MAV_MODE_FLAG_GUIDED_ENABLED,
        "MAV_MODE_FLAG_SAFETY_ARMED": mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
        "MAV_STATE_STANDBY": mavlink.MAV_STATE_STANDBY,
        "MAV_STATE_ACTIVE": mavlink.MAV_STATE_ACTIVE,
        "MAV_STATE_CRITICAL": mavlink.MAV_STATE_CRITICAL,
        "MISSION_STATE_NO_MISSION": mavlink.MISSION_STATE_NO_MISSION,
        "MISSION_STATE_NOT_STARTED": mavlink.MISSION_STATE_NOT_STARTED,
        "MISSION_STATE_ACTIVE": mavlink.MISSION_STATE_ACTIVE,
        "MISSION_STATE_COMPLETE": mavlink.MISSION_STATE_COMPLETE,
        "MAV_FRAME_LOCAL_NED": mavlink.MAV_FRAME_LOCAL_NED,
        "MAV_FRAME_GLOBAL_RELATIVE_ALT_INT": mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    }
    got = {name: getattr(sv, name) for name in want}
    assert got == want, f"want pymavlink's values got {got}"
    flags = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
             | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)  # fmt: skip
    assert flags == sv.BASE_MODE_FLAGS, f"want {flags} got {sv.BASE_MODE_FLAGS}"


def test_heartbeat_is_critical_in_a_failsafe_and_guided_flags_in_auto():
    assert sv.heartbeat_values(int(Mode.AUTO), True, False)[2:5] == (217, 3, 4)
    assert sv.heartbeat_values(int(Mode.MANUAL), False, True)[2:5] == (81, 19, 5)


def test_unset_targets_are_ignored_in_the_mask_and_sent_as_zero():
    s = [0.0] * 15
    s[I_Z], s[I_PSI] = 7.0, math.radians(30.0)
    local = sv.position_target_local_ned_values(5, s, NAN, NAN, 0.1)
    assert local[2] == sv.TARGET_MASK_BASE | 4 | 1024, f"want z and yaw ignored got {local[2]}"
    assert (local[5], local[12], local[13]) == (0.0, 0.0, 0.1), f"got {local}"
    nav = sv.nav_controller_output_values(s, NAN, NAN, NAN, NAN, False, 0.0, 0.0, 0.0)
    assert nav == (0.0, 0.0, 30, 30, 0, 0.0, 0.0, 0.0), f"want the heading now got {nav}"
    guided = sv.nav_controller_output_values(s, 5.0, 0.1, 0.0, 1.5, True, -math.pi / 2, 1e6, 3.0)
    assert guided[2:] == (0, 270, 65535, 2.0, 1.5, 3.0), f"want the guidance's got {guided}"
