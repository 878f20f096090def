"""ground/telemetry.py: rpm (RPM, else VFR_HUD), the DVL altitude, NavErr, fences, the truth."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.telemetry import TelemetryTracker

MAX_RPM = 6000.0
RPM_TOL = 1e-3


def _from_vehicle(msg: mavlink.MAVLink_message) -> mavlink.MAVLink_message:
    return mavlink.MAVLink(None).parse_buffer(msg.pack(mavlink.MAVLink(None, 1, 1)))[0]


def _hud(throttle: int) -> mavlink.MAVLink_message:
    return _from_vehicle(mavlink.MAVLink_vfr_hud_message(1.5, 1.5, 90, throttle, 0.0, 0.0))


def test_rpm_falls_back_to_vfr_hud_throttle():
    t = TelemetryTracker(target_system=1, target_component=1, max_rpm=MAX_RPM)
    t.update(_hud(25))
    assert abs(t.snapshot().rpm - 1500.0) <= RPM_TOL
    assert t.snapshot().throttle_pct == 25.0


def test_rpm_message_wins_over_vfr_hud_and_keeps_sign():
    t = TelemetryTracker(target_system=1, target_component=1, max_rpm=MAX_RPM)
    t.update(_hud(25))
    t.update(_from_vehicle(mavlink.MAVLink_rpm_message(-1234.5, -1500.0)))
    assert abs(t.snapshot().rpm - -1234.5) <= RPM_TOL
    t.update(_hud(50))  # a later VFR_HUD does not overwrite the measured rpm
    assert abs(t.snapshot().rpm - -1234.5) <= RPM_TOL
    assert t.snapshot().throttle_pct == 50.0


def test_downward_distance_sensor_is_the_altitude_and_naverr_the_nav_error():
    t = TelemetryTracker(target_system=1, target_component=1, max_rpm=MAX_RPM)
    forward = mavlink.MAVLink_distance_sensor_message(0, 50, 3000, 700, 1, 0, 0, 25)
    t.update(_from_vehicle(forward))
    assert t.snapshot().altitude_m is None, "a forward rangefinder is not an altitude"
    down = mavlink.MAVLink_distance_sensor_message(0, 50, 3000, 1508, 1, 0, 25, 25)
    t.update(_from_vehicle(down))
    assert t.snapshot().altitude_m == 15.08
    t.update(_from_vehicle(mavlink.MAVLink_named_value_float_message(0, b"PilotGain", 0.5)))
    assert t.snapshot().nav_error_m is None
    t.update(_from_vehicle(mavlink.MAVLink_named_value_float_message(0, b"NavErr", 4.25)))
    assert t.snapshot().nav_error_m == 4.25


def test_fence_status_is_breached_and_the_breach_count():
    t = TelemetryTracker(target_system=1, target_component=1, max_rpm=MAX_RPM)
    assert (t.snapshot().fence_breached, t.snapshot().fence_breaches) == (None, None)
    t.update(_from_vehicle(mavlink.MAVLink_fence_status_message(1, 2, 3, 1500, 1)))
    assert (t.snapshot().fence_breached, t.snapshot().fence_breaches) == (True, 2)
    t.update(_from_vehicle(mavlink.MAVLink_fence_status_message(0, 2, 0, 1500, 1)))
    assert (t.snapshot().fence_breached, t.snapshot().fence_breaches) == (False, 2)


def test_simstate_is_the_truth_beside_the_estimate():
    t = TelemetryTracker(target_system=1, target_component=1, max_rpm=MAX_RPM)
    assert t.snapshot().true_lat_deg is None, "no SIMSTATE yet: no truth"
    pos = mavlink.MAVLink_global_position_int_message(0, 338100000, -1183900000, 0, -5000, 0,
                                                      0, 0, 9000)  # fmt: skip
    t.update(_from_vehicle(pos))
    sim = mavlink.MAVLink_simstate_message(0.0, 0.1, -1.5, 0, 0, -9.8, 0, 0, 0, 338100450,
                                           -1183899000)  # fmt: skip
    t.update(_from_vehicle(sim))
    snap = t.snapshot()
    got = (snap.true_lat_deg, snap.true_lon_deg, snap.true_heading_deg)
    want = (33.810045, -118.3899, 360.0 - 85.9436692696)
    assert all(abs(g - w) <= 1e-6 for g, w in zip(got, want, strict=True)), f"want {want} got {got}"
    est = (snap.lat_deg, snap.lon_deg)
    assert abs(est[0] - 33.81) <= 1e-9, f"want the estimate's 33.81 kept got {est}"
    assert abs(est[1] + 118.39) <= 1e-9, f"want the estimate's -118.39 kept got {est}"


def test_mission_current_gives_the_state_and_item_reached_the_last_seq():
    t = TelemetryTracker(target_system=1, target_component=1, max_rpm=MAX_RPM)
    assert (t.snapshot().mission_state, t.snapshot().mission_reached_seq) == (None, None)
    t.update(_from_vehicle(mavlink.MAVLink_mission_current_message(2, 7, 3, 1)))
    assert (t.snapshot().mission_seq, t.snapshot().mission_state) == (2, "ACTIVE")
    t.update(_from_vehicle(mavlink.MAVLink_mission_item_reached_message(2)))
    assert t.snapshot().mission_reached_seq == 2
    t.update(_from_vehicle(mavlink.MAVLink_mission_current_message(7, 7, 5, 1)))
    assert t.snapshot().mission_state == "COMPLETE"
    t.update(_from_vehicle(mavlink.MAVLink_mission_current_message(1, 0, 0, 0)))
    assert t.snapshot().mission_state is None, "want None where a vehicle reports UNKNOWN (0)"
