"""GUIDED goto over UDP: MISSION_ITEM_INT current = 2 (MAVProxy's guided) and DO_REPOSITION (QGC).

A real process at --speedup 50 (at max it sends its default streams faster than pymavlink
parses them, and replies wait behind a full socket buffer); every wait is in simulated time.
The vehicle flies to the point at the requested depth, says so, and circles it; the target is
echoed in POSITION_TARGET_GLOBAL_INT with x/y valid and in NAV_CONTROLLER_OUTPUT (wp_dist).
"""

from __future__ import annotations

import math

import pytest
from pymavlink import mavutil

from tests.sitl.sitl_client import vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

MODE_GUIDED, MODE_MANUAL = 4, 19
ACCEPTED, DENIED = 0, 2
MISSION_ACCEPTED, MISSION_ERROR = 0, 1
NORTH_M = 40.0
DEPTH_M = 6.0
LOITER_RADIUS_M = 15.0
RADIUS_TOL_M = 5.0
DEPTH_TOL_M = 0.6
REACH_SIM_S = 90.0
SPEEDUP = "50"  # ~2.5 s of wall time per test where the machine keeps up
E7_PER_M = 1e7 / 111_319.5  # ArduPilot's degE7 per metre of latitude


def _distance_m(a_lat, a_lon, b_lat, b_lon):
    dn = (a_lat - b_lat) / E7_PER_M
    de = (a_lon - b_lon) / E7_PER_M * math.cos(math.radians(a_lat * 1e-7))
    return math.hypot(dn, de)


@pytest.mark.slow
def test_guided_request_flies_there_and_circles():
    with vehicle(speedup=SPEEDUP) as v:
        v.heartbeat()
        start = v.wait("GLOBAL_POSITION_INT", sim_s=2.0)
        lat, lon = start.lat + round(NORTH_M * E7_PER_M), start.lon
        item = (v.conn.target_system, 1, 0, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, 16, 2,
                0, 0, 0, 0, 0, lat, lon, -DEPTH_M)  # fmt: skip
        v.mav.mission_item_int_send(*item)
        ack = v.wait("MISSION_ACK", sim_s=3.0)
        assert ack.type == MISSION_ERROR, "want MAV_MISSION_ERROR outside GUIDED, as ArduSub"
        assert v.set_mode(MODE_GUIDED) == 0
        assert v.arm() == 0
        v.mav.mission_item_int_send(*item)
        ack = v.wait("MISSION_ACK", sim_s=3.0)
        assert ack.type == MISSION_ACCEPTED
        pt = v.wait("POSITION_TARGET_GLOBAL_INT", sim_s=2.0)
        assert (pt.lat_int, pt.lon_int) == (lat, lon), "want the point echoed"
        assert pt.type_mask & 0b111 == 0, "want x, y and z valid"
        assert pt.alt == pytest.approx(-DEPTH_M)
        nco = v.wait("NAV_CONTROLLER_OUTPUT", sim_s=2.0)
        assert nco.wp_dist == pytest.approx(NORTH_M, abs=2.0)
        text = v.statustext_containing("Guided: reached target, loitering", sim_s=REACH_SIM_S)
        assert text is not None, f"want the point reached by t={v.t:.0f} s"
        for pos in v.sample("GLOBAL_POSITION_INT", 30.0)[::10]:
            r = _distance_m(pos.lat, pos.lon, lat, lon)
            assert abs(r - LOITER_RADIUS_M) < RADIUS_TOL_M, f"want on the circle got {r:.1f} m"
            assert -pos.relative_alt / 1000.0 == pytest.approx(DEPTH_M, abs=DEPTH_TOL_M)


def test_reposition_switches_to_guided_with_the_change_mode_flag():
    with vehicle(speedup=SPEEDUP) as v:
        v.heartbeat()
        here = v.wait("GLOBAL_POSITION_INT", sim_s=2.0)
        lat, lon = here.lat, here.lon + round(30.0 * E7_PER_M)

        def reposition(flags):
            v.drain()
            v.mav.command_int_send(v.conn.target_system, 1, 6, 192, 0, 0, -1, flags, 0,
                                   math.nan, lat, lon, -3.0)  # fmt: skip
            return v.wait("COMMAND_ACK", lambda m: m.command == 192, sim_s=3.0).result

        assert reposition(0) == DENIED, "want DENIED outside GUIDED without CHANGE_MODE"
        assert v.statustext_containing("GUIDED only") is not None
        assert reposition(1) == ACCEPTED
        hb = v.wait("HEARTBEAT", lambda m: m.custom_mode == MODE_GUIDED, sim_s=3.0)
        assert hb is not None, "want GUIDED"
        pt = v.wait("POSITION_TARGET_GLOBAL_INT", sim_s=2.0)
        assert (pt.lat_int, pt.lon_int) == (lat, lon)


#: ArduSub's "position only" type_mask: velocities, accelerations, yaw and yaw rate ignored.
POSITION_ONLY_MASK = 0x0DF8
WP_DIST_TOL_M = 2.0
CLOSING_SIM_S = 20.0
MIN_CLOSING_M = 10.0  # at least 0.5 m/s toward the point over 20 s


def _ahead(here, metres):
    """(lat, lon) degE7 of the point ``metres`` ahead of a GLOBAL_POSITION_INT, on its heading."""
    heading = math.radians(here.hdg / 100.0)
    lat = here.lat + metres * math.cos(heading) * E7_PER_M
    lon = here.lon + metres * math.sin(heading) * E7_PER_M / math.cos(math.radians(here.lat * 1e-7))
    return round(lat), round(lon)


def _armed_in_guided(v):
    """Arm in GUIDED; the vehicle's GLOBAL_POSITION_INT then (a fresh start: nothing queued)."""
    v.heartbeat()
    assert v.set_mode(MODE_GUIDED) == 0
    assert v.arm() == 0
    here = v.wait("GLOBAL_POSITION_INT", sim_s=2.0)
    v.drain()
    return here


def test_set_position_target_global_int_with_lat_lon_goes_there():
    with vehicle(speedup=SPEEDUP) as v:
        here = _armed_in_guided(v)
        lat, lon = _ahead(here, NORTH_M)  # ahead: the test times the approach, not a turn
        v.mav.set_position_target_global_int_send(
            0, v.conn.target_system, 1, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            POSITION_ONLY_MASK, lat, lon, -DEPTH_M, 0, 0, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip
        pt = v.wait("POSITION_TARGET_GLOBAL_INT", lambda m: m.type_mask & 0b11 == 0, sim_s=2.0)
        assert pt is not None, f"want the goal echoed with x/y valid by t={v.t:.1f} s"
        assert (pt.lat_int, pt.lon_int) == (lat, lon), "want the point echoed"
        assert pt.alt == pytest.approx(-DEPTH_M)
        first = v.wait("NAV_CONTROLLER_OUTPUT", sim_s=2.0)
        assert first.wp_dist == pytest.approx(NORTH_M, abs=WP_DIST_TOL_M), (
            f"want {NORTH_M} (± {WP_DIST_TOL_M}) m to go got {first.wp_dist} at t={v.t:.1f} s"
        )
        v.sample("NAV_CONTROLLER_OUTPUT", CLOSING_SIM_S)
        later = v.wait("NAV_CONTROLLER_OUTPUT", sim_s=2.0)
        closed = first.wp_dist - later.wp_dist
        assert closed >= MIN_CLOSING_M, (
            f"want >= {MIN_CLOSING_M} m closed in {CLOSING_SIM_S:.0f} s got {closed} at "
            f"t={v.t:.1f} s")  # fmt: skip


def test_set_position_target_local_ned_body_offset_is_ahead_of_the_vehicle():
    with vehicle(speedup=SPEEDUP) as v:
        here = _armed_in_guided(v)
        v.mav.set_position_target_local_ned_send(
            0, v.conn.target_system, 1, mavutil.mavlink.MAV_FRAME_BODY_OFFSET_NED,
            POSITION_ONLY_MASK, 30.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip
        pt = v.wait("POSITION_TARGET_GLOBAL_INT", lambda m: m.type_mask & 0b11 == 0, sim_s=2.0)
        assert pt is not None, f"want the goal echoed with x/y valid by t={v.t:.1f} s"
        got = _distance_m(pt.lat_int, pt.lon_int, *_ahead(here, 30.0))
        assert got < 1.0, f"want the point 30 m ahead (± 1 m) got {got:.2f} m off at t={v.t:.1f} s"


#: MAVSDK's offboard velocity NED: position, accelerations and yaw rate ignored, yaw used.
VELOCITY_MASK = 0x09C7
HEADING_TOL_DEG = 2.0


def test_a_streamed_ned_velocity_steers_and_times_out_when_it_stops():
    with vehicle(speedup=SPEEDUP) as v:
        _armed_in_guided(v)
        east = math.radians(90.0)
        for _ in range(3):  # a client streaming its velocity (1 Hz here)
            v.mav.set_position_target_local_ned_send(
                0, v.conn.target_system, 1, mavutil.mavlink.MAV_FRAME_LOCAL_NED,
                VELOCITY_MASK, 0, 0, 0, 0.0, 1.2, 0.0, 0, 0, 0, east, 0,
            )  # fmt: skip
            pt = v.wait("POSITION_TARGET_GLOBAL_INT", sim_s=1.0)
        assert pt is not None, f"want the targets echoed by t={v.t:.1f} s"
        got = math.degrees(pt.yaw)
        assert abs(got - 90.0) < HEADING_TOL_DEG, (
            f"want the course east (90 ± {HEADING_TOL_DEG} deg) got {got:.1f} at t={v.t:.1f} s"
        )
        text = v.statustext_containing("Velocity setpoint timed out", sim_s=5.0)
        assert text is not None, f"want the velocity timed out 3 s after the last by t={v.t:.1f} s"
        vfr = v.wait("VFR_HUD", lambda m: m.throttle == 0, sim_s=5.0)
        assert vfr is not None, f"want the propeller stopped (throttle 0) by t={v.t:.1f} s"
