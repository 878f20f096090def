"""sitl/mavlink/decode.py: wire messages -> typed SI setpoints (no sockets)."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.geo import GeoPoint, ned_of
from sitl.mavlink import decode

ANGLE_TOL_RAD = 1e-6
DEPTH_TOL_M = 1e-6
GOAL_TOL_M = 0.02  # degE7 steps are 1.1 cm
ORIGIN = GeoPoint(lat_deg=33.81, lon_deg=-118.39)


def wire(msg):
    """Encode with pymavlink and decode again, as the vehicle receives it."""
    tx = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    return mavlink.MAVLink(None).parse_buffer(msg.pack(tx))[0]


def global_int(mask, alt, frame=6, yaw=0.0, yaw_rate=0.0, lat_e7=0, lon_e7=0):
    return wire(
        mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, frame, mask, lat_e7, lon_e7, alt, 0, 0, 0, 0, 0, 0, yaw, yaw_rate
        )
    )


def global_setpoint(msg, home_alt_m=0.0):
    return decode.global_int_setpoint(msg, home_alt_m, origin=ORIGIN)


@pytest.mark.parametrize("mask", [0x0DFB, 0xFFF8, 0x0DF8])
def test_global_int_depth_masks_give_depth(mask):
    sp = global_setpoint(global_int(mask, -10.0))
    assert sp.depth == pytest.approx(10.0, abs=DEPTH_TOL_M), f"want 10 m got {sp.depth}"


def test_global_int_0xdfe_ignores_depth_and_says_why():
    sp = global_setpoint(global_int(0x0DFE, -10.0))
    assert sp.depth is None
    assert any("Z_IGNORE" in n for n in sp.ignored), sp.ignored


def test_global_int_absolute_frame_uses_surface_datum():
    sp = global_setpoint(global_int(0x0DFB, 95.0, frame=5), 100.0)
    assert sp.depth == pytest.approx(5.0, abs=DEPTH_TOL_M)


def test_global_int_terrain_frame_is_ignored():
    sp = global_setpoint(global_int(0x0DFB, -3.0, frame=11))
    assert sp.depth is None
    assert sp.ignored


def test_global_int_yaw_fields_when_unmasked():
    sp = global_setpoint(global_int(0x09FB, -2.0, yaw=1.0))
    assert sp.heading == pytest.approx(1.0, abs=ANGLE_TOL_RAD)
    assert sp.yaw_rate is None


def local(mask, z=0.0, yaw=0.0, yaw_rate=0.0, frame=1, vx=0.0):
    return wire(
        mavlink.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, frame, mask, 0, 0, z, vx, 0, 0, 0, 0, 0, yaw, yaw_rate
        )
    )


def test_local_ned_z_is_depth_and_yaw_is_heading():
    sp = decode.local_ned_setpoint(local(0x09FB, z=15.0, yaw=-2.0))
    assert sp.depth == pytest.approx(15.0)
    assert not sp.depth_is_offset
    assert sp.heading == pytest.approx(-2.0, abs=ANGLE_TOL_RAD)


@pytest.mark.parametrize(("frame", "offset"), [(1, False), (7, True), (8, True), (9, True),
                                               (12, True)])  # fmt: skip
def test_local_ned_z_is_an_offset_in_every_frame_but_local_ned(frame, offset):
    sp = decode.local_ned_setpoint(local(0x0DFB, z=2.0, frame=frame))
    assert sp.depth == pytest.approx(2.0)
    assert sp.depth_is_offset is offset, f"frame {frame}: want offset {offset} as ArduSub"


def test_local_ned_yaw_rate_only_when_yaw_ignored():
    sp = decode.local_ned_setpoint(local(0x05FF, yaw_rate=0.1))
    assert sp.heading is None
    assert sp.depth is None
    assert sp.yaw_rate == pytest.approx(0.1, abs=ANGLE_TOL_RAD)


def test_local_ned_body_vx_is_speed():
    sp = decode.local_ned_setpoint(local(0x0DF6 | 0x7, vx=1.2, frame=8))
    assert sp.speed == pytest.approx(1.2, abs=1e-6)


@pytest.mark.parametrize("mask", [0x0DF8, 0xFFF8])
def test_global_int_lat_lon_is_a_goal_about_the_origin(mask):
    lat, lon = 338_150_000, -1_183_870_000
    sp = global_setpoint(global_int(mask, -4.0, lat_e7=lat, lon_e7=lon))
    want = ned_of(lat * 1e-7, lon * 1e-7, origin=ORIGIN)
    assert sp.goal == pytest.approx((want.north, want.east), abs=GOAL_TOL_M), (
        f"want ({want.north:.2f}, {want.east:.2f}) m got {sp.goal}")  # fmt: skip
    assert sp.goal_frame == "ned"
    assert sp.depth == pytest.approx(4.0, abs=DEPTH_TOL_M)
    assert not sp.ignored, sp.ignored


def test_global_int_zero_lat_lon_is_no_goal():
    sp = global_setpoint(global_int(0x0DF8, -4.0))
    assert sp.goal is None
    assert sp.depth == pytest.approx(4.0, abs=DEPTH_TOL_M)
    assert not sp.ignored, sp.ignored


def test_global_int_goal_needs_both_x_and_y():
    sp = global_setpoint(global_int(0x0DF9, -4.0, lat_e7=338_150_000, lon_e7=-1_183_870_000))
    assert sp.goal is None
    assert any("only one of X_IGNORE and Y_IGNORE" in n for n in sp.ignored), sp.ignored
    assert sp.depth == pytest.approx(4.0, abs=DEPTH_TOL_M)


def test_global_int_bad_location_is_noted():
    sp = global_setpoint(global_int(0x0DF8, -4.0, lat_e7=950_000_000, lon_e7=1))
    assert sp.goal is None
    assert any("bad location 95.0000000" in n for n in sp.ignored), sp.ignored


@pytest.mark.parametrize(("frame", "want"), [(1, "ned"), (7, "offset"), (8, "body"),
                                              (9, "body"), (12, "body")])  # fmt: skip
def test_local_ned_x_y_is_a_goal_in_its_frame(frame, want):
    msg = local(0x0DF8, z=3.0, frame=frame)
    msg.x, msg.y = 40.0, -12.5
    sp = decode.local_ned_setpoint(wire(msg))
    assert sp.goal == pytest.approx((40.0, -12.5), abs=1e-5)
    assert sp.goal_frame == want, f"frame {frame}: want {want} got {sp.goal_frame}"


#: Velocity only (ArduSub's guided_set_velocity): position, acceleration and yaw rate ignored.
VELOCITY_MASK = 0x09C7


@pytest.mark.parametrize("frame", [1, 7])
def test_local_ned_velocity_in_a_local_frame_is_a_velocity(frame):
    msg = local(VELOCITY_MASK, frame=frame, vx=0.8)
    msg.vy = -0.6
    sp = decode.local_ned_setpoint(wire(msg))
    assert sp.velocity == pytest.approx((0.8, -0.6), abs=1e-6)
    assert sp.goal is None
    assert sp.speed is None, "want NED vx as part of the velocity, not the speed"
    assert not sp.ignored, sp.ignored


def test_global_int_velocity_is_a_velocity_and_vz_is_noted():
    msg = global_int(VELOCITY_MASK, 0.0)
    msg.vx, msg.vy, msg.vz = 1.0, 0.5, 0.2
    sp = global_setpoint(wire(msg))
    assert sp.velocity == pytest.approx((1.0, 0.5), abs=1e-6)
    assert sp.ignored == ("vz ignored (set a depth instead)",)


def test_one_velocity_axis_alone_is_noted():
    sp = decode.local_ned_setpoint(local(VELOCITY_MASK | 0x10, vx=1.0))
    assert sp.velocity is None
    assert any("only one of VX_IGNORE and VY_IGNORE" in n for n in sp.ignored), sp.ignored


def test_mavsdk_offboard_mask_with_zero_x_y_is_depth_and_heading():
    sp = decode.local_ned_setpoint(local(0x09F8, z=3.0, yaw=0.5))
    assert sp.goal is None
    assert sp.depth == pytest.approx(3.0)
    assert sp.heading == pytest.approx(0.5, abs=ANGLE_TOL_RAD)


def test_local_ned_non_finite_x_y_is_noted():
    msg = local(0x0DF8, z=3.0)
    msg.x, msg.y = float("nan"), 1.0
    sp = decode.local_ned_setpoint(wire(msg))
    assert sp.goal is None
    assert any("x/y is not finite" in n for n in sp.ignored), sp.ignored


def quat(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, spp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [
        cr * cp * cy + sr * spp * sy,
        sr * cp * cy - cr * spp * sy,
        cr * spp * cy + sr * cp * sy,
        cr * cp * sy - sr * spp * cy,
    ]


def attitude(q, mask=0x07, body_yaw_rate=0.0):
    return wire(
        mavlink.MAVLink_set_attitude_target_message(0, 1, 1, mask, q, 0, 0, body_yaw_rate, 0.5)
    )


def test_attitude_target_pitch_and_heading_from_quaternion():
    sp = decode.attitude_setpoint(attitude(quat(0.0, math.radians(10), math.radians(30))))
    assert sp.pitch == pytest.approx(math.radians(10), abs=1e-5)
    assert sp.heading == pytest.approx(math.radians(30), abs=1e-5)
    assert sp.yaw_rate is None


def test_attitude_target_body_yaw_rate_replaces_heading_when_unmasked():
    sp = decode.attitude_setpoint(attitude(quat(0, 0.1, 0), mask=0x03, body_yaw_rate=0.05))
    assert sp.yaw_rate == pytest.approx(0.05, abs=1e-6)
    assert sp.heading is None


def test_attitude_ignore_bit_drops_everything():
    sp = decode.attitude_setpoint(attitude(quat(0, 0.1, 0), mask=0x80))
    assert sp.pitch is None
    assert sp.ignored


def test_nan_depth_is_rejected_with_a_note():
    sp = global_setpoint(global_int(0x0DFB, float("nan")))
    assert sp.depth is None
    assert any("finite" in n for n in sp.ignored)


def test_manual_control_normalisation():
    m = wire(mavlink.MAVLink_manual_control_message(1, 500, 0, 1000, -250, 0))
    inp = decode.manual_control(m)
    assert inp is not None
    assert (inp.forward, inp.vertical, inp.yaw) == pytest.approx((0.5, 1.0, -0.25))


def test_manual_control_out_of_range_is_none():
    m = wire(mavlink.MAVLink_manual_control_message(1, 2000, 0, 500, 0, 0))
    assert decode.manual_control(m) is None


def test_manual_control_buttons_lateral_and_extensions():
    m = wire(mavlink.MAVLink_manual_control_message(1, 0, -500, 500, 0, 0x0041, 0x0002, 0b01,
                                                     300, 700))  # fmt: skip
    inp = decode.manual_control(m)
    assert inp.lateral == -0.5
    assert inp.buttons == (1 << 0) | (1 << 6) | (1 << 17), "buttons | buttons2 << 16"
    assert inp.pitch == pytest.approx(0.3), "s counts: extension bit 0 set"
    assert inp.roll == 0.0, "t does not: extension bit 1 clear"


def _override(*chans):
    chans = list(chans) + [0] * (18 - len(chans))
    return wire(mavlink.MAVLink_rc_channels_override_message(1, 1, *chans))


def test_rc_override_zero_and_uint16_max_follow_the_spec():
    values, notes = decode.rc_channels_override(
        _override(1600, 0, 65535, 1400, 0, 0, 0, 0, 0, 65535, 65534, 1700)
    )
    assert values[:4] == (1600, 0, None, 1400), "1-8: 0 releases, UINT16_MAX leaves"
    assert values[8:12] == (None, None, 0, 1700), "9-18: 0/UINT16_MAX leave, UINT16_MAX-1 releases"
    assert notes == ()
    values, notes = decode.rc_channels_override(_override(3000))
    assert values[0] is None
    assert notes == ("chan1 3000 us outside 800..2200",)
