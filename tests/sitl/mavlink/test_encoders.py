"""sitl/mavlink/encoders.py (in process): RPM in EXTRA3, EXTENDED_SYS_STATE on request, RPM_MAX."""

from __future__ import annotations

import struct
from dataclasses import replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.framing import frame, message
from sitl.mavlink.streams import GROUPS
from tests.sitl.sim_harness import Harness

RPM_TOL = 1e-3  # float32 on the wire (rpm)
EXTRA3 = 12
ON_GROUND, IN_AIR = 1, 2
SET_MESSAGE_INTERVAL, REQUEST_MESSAGE = 511, 512


def test_rpm_streams_in_extra3_with_state_and_command():
    h = Harness()
    assert 226 in GROUPS[EXTRA3][1]
    assert h.command(400, 1).result == 0
    assert h.command(176, 1, 4).result == 0  # GUIDED
    assert h.command(178, 1, -1, 25).result == 0  # 25 % of 6000 rpm
    h.run(0.01)  # the k = 0 slot of every stream
    h.take()
    h.run(0.98)  # ends at k = 99, a send step
    msgs = h.take("RPM")
    assert len(msgs) == 3, f"want 3 RPM in 0.98 s (EXTRA3 at 3 Hz) got {len(msgs)}"
    last = msgs[-1]
    assert abs(last.rpm2 - 1500.0) <= RPM_TOL, f"want command 1500 rpm got {last.rpm2}"
    n = float(h.core.s[14])
    assert abs(last.rpm1 - n) <= 1.0, f"want the propeller state {n:.1f} got {last.rpm1}"
    assert 0.0 < last.rpm1 < 1500.0, f"want the lagging propeller speed in (0, 1500) got {n}"


def test_extended_sys_state_on_request_maps_landed_state():
    h = Harness()
    assert h.command(REQUEST_MESSAGE, 245).result == mavlink.MAV_RESULT_ACCEPTED
    (ess,) = h.take("EXTENDED_SYS_STATE")
    assert (ess.vtol_state, ess.landed_state) == (0, ON_GROUND), "floating, disarmed"
    ack = h.command(SET_MESSAGE_INTERVAL, 245, 100_000)  # 10 Hz, as MAVSDK asks at arming
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert not h.take("STATUSTEXT"), "want no warning for 245"
    assert h.command(400, 1).result == 0
    h.take()
    h.run(1.0)
    msgs = h.take("EXTENDED_SYS_STATE")
    assert len(msgs) in (10, 11), f"want 10 (+1 at once) EXTENDED_SYS_STATE in 1 s got {len(msgs)}"
    assert {m.landed_state for m in msgs} == {IN_AIR}, "armed = under way"


def test_extended_sys_state_not_streamed_by_default():
    h = Harness()
    h.run(2.0)
    assert not h.take("EXTENDED_SYS_STATE")


def test_rpm_max_parameter_is_the_read_only_throttle_scale():
    h = Harness()
    h.feed(mavlink.MAVLink_param_request_read_message(1, 1, b"RPM_MAX", -1))
    (pv,) = h.take("PARAM_VALUE")
    assert (pv.param_value, pv.param_type) == (6000.0, 9)
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"NDI_RPM_MAX", 5000.0, 9))
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"RPM_MAX", 100.0, 9))
    refused = h.take("PARAM_VALUE")[-1]
    assert refused.param_value == 5000.0, "want the live limit echoed, set refused"
    assert any("read-only" in t.text for t in h.take("STATUSTEXT"))


def test_surface_depth_decides_the_gnss_fix():
    h = Harness()
    h.core.s[8] = 0.3  # m: within the default 50 cm
    assert h.sim.message_now(24).fix_type == 3
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"SURFACE_DEPTH", -20.0, 9))
    assert h.sim.message_now(24).fix_type == 1, "want no fix below SURFACE_DEPTH -20 cm"


LONG_MISSION_S = 30 * 24 * 3600.0  # a month of simulated time: past every uint32 us wrap


def test_every_message_packs_after_a_month_of_simulated_time():
    """Timestamps in uint32 fields wrap as ArduPilot's do; none stops the telemetry.

    SERVO_OUTPUT_RAW's time_usec is a uint32 of microseconds: unwrapped, it overflowed after
    71.6 simulated minutes and ended a --speedup max run with a struct.error.
    """
    h = Harness()
    sn = h.sim.snapshot()
    ms = round(LONG_MISSION_S * 1000)
    sn = replace(sn, time_boot_ms=ms, unix_usec=sn.unix_usec + ms * 1000)
    for msg_id, encode in ENCODERS.items():
        out = encode(sn)
        for values in out if isinstance(out, list) else () if out is None else (out,):
            try:
                frame(msg_id, values, 0, 1, 1)
            except struct.error as exc:
                raise AssertionError(f"want message {msg_id} packed at t={LONG_MISSION_S:.0f} s "
                                     f"got {exc}") from None  # fmt: skip
    servo = message(36, ENCODERS[mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW](sn))
    assert servo.time_usec == ms * 1000 % (1 << 32), (
        f"want time_usec {ms * 1000 % (1 << 32)} (wrapped) got {servo.time_usec}"
    )


def test_fence_status_and_the_geofence_bits_follow_the_fence():
    from tests.sitl.sim_harness import flying

    geofence = mavlink.MAV_SYS_STATUS_GEOFENCE
    h = flying(1.0)  # armed in GUIDED at 1500 rpm, heading north
    h.run(1.0)
    msgs = h.take()
    assert not [m for m in msgs if m.get_type() == "FENCE_STATUS"], "want none without a fence"
    sys = [m for m in msgs if m.get_type() == "SYS_STATUS"][-1]
    assert sys.onboard_control_sensors_present & geofence
    assert not sys.onboard_control_sensors_enabled & geofence
    for name, value in (("FENCE_TYPE", 2.0), ("FENCE_RADIUS", 30.0), ("FENCE_ENABLE", 1.0)):
        h.feed(mavlink.MAVLink_param_set_message(1, 1, name.encode(), value, 9))
    h.take()
    breach = None
    for _ in range(60):  # 30 m at up to 2 m/s
        h.run(1.0)
        msgs = h.take()
        status = [m for m in msgs if m.get_type() == "FENCE_STATUS"]
        assert status, f"want FENCE_STATUS with a fence on at t={h.core.t} s"
        if status[-1].breach_status:
            breach = (status[-1], [m for m in msgs if m.get_type() == "SYS_STATUS"][-1], msgs)
            break
    assert breach is not None, f"want a breach of the 30 m circle by t={h.core.t} s"
    fs, sys, msgs = breach
    assert (fs.breach_count, fs.breach_type) == (1, mavlink.FENCE_BREACH_BOUNDARY)
    assert 0 < fs.breach_time <= h.core.t * 1000
    assert sys.onboard_control_sensors_enabled & geofence
    assert not sys.onboard_control_sensors_health & geofence, "want the geofence unhealthy"
    texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    assert any(t.startswith("Circle fence breached") for t in texts), texts
    assert h.command(mavlink.MAV_CMD_DO_FENCE_ENABLE, 0).result == 0
    h.run(1.0)
    msgs = h.take()
    assert not [m for m in msgs if m.get_type() == "FENCE_STATUS"], "want none once switched off"
    sys = [m for m in msgs if m.get_type() == "SYS_STATUS"][-1]
    assert sys.onboard_control_sensors_health & geofence, "want healthy again"
    assert h.command(mavlink.MAV_CMD_DO_FENCE_ENABLE, 3).result == 2, "want p1 0/1/2 only"
