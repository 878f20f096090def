"""sitl/mavlink/nav_telemetry.py: what the vehicle knows in an ocean, on the wire (in process)."""

from __future__ import annotations

import itertools
import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.state import I_P, I_Q, I_R, I_X, I_Y, I_Z
from sitl.geo import lat_lon_e7
from sitl.mavlink.nav_telemetry import POS_SD_UNIT_M, ekf_flags, unhealthy_sensors
from sitl.mavlink.snapshot import NavView
from sitl.ocean import Health
from tests.sitl.sim_harness import Harness

SEAFLOOR_M = 25.0  # coastal_survey's flat shelf
ALTITUDE_TOL_M = 0.3  # DVL altitude noise (5 cm) + estimate depth error + 1 cm encoding
DEPTH_M = 10.0
DIVE_S = 60.0
GYRO_TOL_MRAD_S = 0.5  # rounding to whole mrad/s
E = mavlink
ALL = Health.DEPTH | Health.AHRS | Health.COMPASS | Health.DVL_BOTTOM | Health.DVL_WATER


def view(health: int, **kw: Any) -> NavView:
    base: dict[str, Any] = dict(
        health=health, has_sensors=True, pos_sd_m=2.0, altitude_m=None,
        altitude_range_m=(0.5, 30.0), altitude_sd_m=0.05, pressure_pa=None, gps_fitted=True,
        gps_lat_lon_e7=None, nav_error_m=0.0,
    )  # fmt: skip
    return NavView(**(base | kw))


def dived(seed: int = 3, environment: str = "coastal_survey") -> Harness:
    """Armed in GUIDED at 1500 rpm, 10 m depth, DIVE_S seconds after the dive order."""
    h = Harness(environment=environment, seed=seed)
    assert h.command(400, 1).result == 0
    assert h.command(176, 1, 4).result == 0
    assert h.command(178, 1, -1, 25).result == 0
    h.feed(E.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, 1, 0x0DFB, 0, 0, DEPTH_M, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    return h


def last(h: Harness, kind: str) -> Any:
    msgs = h.take(kind)
    assert msgs, f"want a {kind} got none"
    return msgs[-1]


def test_ekf_flags_follow_each_sensor():
    assert ekf_flags(view(0)) == 0
    assert ekf_flags(view(Health.AHRS)) == E.EKF_ATTITUDE
    assert ekf_flags(view(Health.DEPTH)) == E.EKF_POS_VERT_ABS
    dvl = E.EKF_VELOCITY_HORIZ | E.EKF_VELOCITY_VERT | E.EKF_POS_HORIZ_REL | (
        E.EKF_PRED_POS_HORIZ_REL)  # fmt: skip
    assert ekf_flags(view(Health.DVL_WATER)) == dvl
    assert ekf_flags(view(Health.DVL_BOTTOM)) == dvl | E.EKF_POS_VERT_AGL
    fix = E.EKF_POS_HORIZ_ABS | E.EKF_PRED_POS_HORIZ_ABS
    assert ekf_flags(view(Health.GPS)) == fix
    assert ekf_flags(view(Health.USBL)) == fix


def test_sys_status_health_follows_the_sensors():
    assert unhealthy_sensors(view(ALL)) == 0, "bottom lock, every sensor valid"
    bad = unhealthy_sensors(view(Health.DEPTH | Health.COMPASS))
    want = (E.MAV_SYS_STATUS_SENSOR_3D_GYRO | E.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | E.MAV_SYS_STATUS_AHRS | E.MAV_SYS_STATUS_SENSOR_GPS
            | E.MAV_SYS_STATUS_SENSOR_LASER_POSITION)  # fmt: skip
    assert bad == want, f"want AHRS, position and DVL unhealthy: {want:#x} got {bad:#x}"
    bad = unhealthy_sensors(view(ALL & ~Health.COMPASS & ~Health.DEPTH))
    want = E.MAV_SYS_STATUS_SENSOR_3D_MAG | E.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    assert bad == want, f"want mag and pressure unhealthy: {want:#x} got {bad:#x}"


def test_gps_fix_at_the_surface_and_none_under_water():
    h = dived()
    h.run(1.0)
    gps = last(h, "GPS_RAW_INT")
    assert (gps.fix_type, gps.satellites_visible) == (E.GPS_FIX_TYPE_3D_FIX, 10), (
        f"want a 3D fix at the surface got {gps.fix_type}, {gps.satellites_visible} sats"
    )
    ekf = last(h, "EKF_STATUS_REPORT")
    assert ekf.flags & E.EKF_POS_HORIZ_ABS, f"want POS_HORIZ_ABS with a fix got {ekf.flags:#x}"
    h.run(DIVE_S)
    gps = last(h, "GPS_RAW_INT")
    assert (gps.fix_type, gps.satellites_visible) == (E.GPS_FIX_TYPE_NO_FIX, 0), (
        f"want no fix at {h.core.state[I_Z]:.1f} m got {gps.fix_type}, "
        f"{gps.satellites_visible} sats at t={h.core.t:.1f}"
    )
    ekf = h.sim.message_now(E.MAVLINK_MSG_ID_EKF_STATUS_REPORT)
    assert not ekf.flags & E.EKF_POS_HORIZ_ABS, f"want no absolute fix got {ekf.flags:#x}"
    assert ekf.flags & E.EKF_POS_HORIZ_REL, f"want DVL dead reckoning got {ekf.flags:#x}"
    nav = h.core.estimate()
    want = nav.pos_sd_m / POS_SD_UNIT_M
    assert ekf.pos_horiz_variance == pytest.approx(want, rel=1e-6), (
        f"want pos_horiz_variance {want:.4f} got {ekf.pos_horiz_variance:.4f}"
    )
    status = last(h, "SYS_STATUS")
    assert status.onboard_control_sensors_health & E.MAV_SYS_STATUS_SENSOR_GPS, (
        "want the position bit healthy on DVL dead reckoning"
    )


def test_position_and_distance_sensor_report_the_estimate():
    h = dived()
    h.run(DIVE_S)
    nav, s = h.core.estimate(), h.core.state
    pos = h.sim.message_now(E.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
    want = lat_lon_e7(nav.north, nav.east, origin=h.core.origin)
    assert (pos.lat, pos.lon) == want, f"want the estimate {want} got {(pos.lat, pos.lon)}"
    truth = lat_lon_e7(float(s[I_X]), float(s[I_Y]), origin=h.core.origin)
    assert (pos.lat, pos.lon) != truth, "want the estimate, not the truth"
    err = math.hypot(nav.north - s[I_X], nav.east - s[I_Y])
    named = {m.name: m.value for m in h.sim.message_now(E.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT)}
    assert named["NavErr"] == pytest.approx(err, abs=1e-3), (
        f"want NavErr {err:.3f} m got {named.get('NavErr')}"
    )
    rng = h.sim.message_now(E.MAVLINK_MSG_ID_DISTANCE_SENSOR)
    want_cm = (SEAFLOOR_M - float(s[I_Z])) * 100.0
    assert rng.orientation == E.MAV_SENSOR_ROTATION_PITCH_270
    assert abs(rng.current_distance - want_cm) <= ALTITUDE_TOL_M * 100.0, (
        f"want {want_cm:.0f} cm (+- {ALTITUDE_TOL_M * 100:.0f}) got {rng.current_distance} at "
        f"t={h.core.t:.1f}"
    )
    assert (rng.min_distance, rng.max_distance) == (50, 3000), "the DVL's bottom-lock window"


def test_simstate_reports_the_truth_not_the_estimate():
    """SIMSTATE (ArduPilot's SITL ground truth): streamed compiled at 10 Hz, and from Python."""
    h = dived()
    h.run(DIVE_S)
    h.take()
    h.run(0.1)  # one EXTRA1 instant: the compiled framer's SIMSTATE
    streamed = last(h, "SIMSTATE")
    s, x = h.core.state, h.core.measurement
    truth = lat_lon_e7(float(s[I_X]), float(s[I_Y]), origin=h.core.origin)
    estimate = lat_lon_e7(float(x[I_X]), float(x[I_Y]), origin=h.core.origin)
    assert truth != estimate, "want a dive long enough for the estimate to drift"
    for msg in (streamed, h.sim.message_now(E.MAVLINK_MSG_ID_SIMSTATE)):
        assert (msg.lat, msg.lng) == truth, (
            f"want the true position {truth} got {(msg.lat, msg.lng)} (estimate {estimate}) at "
            f"t={h.core.t:.2f}"
        )
        for got, i in ((msg.xgyro, I_P), (msg.ygyro, I_Q), (msg.zgyro, I_R)):
            assert got == pytest.approx(float(s[i]), abs=1e-6), (
                f"want the true rate {float(s[i]):.6f} rad/s got {got} (AHRS {float(x[i]):.6f})"
            )
    imu = h.core.imu()
    assert imu is not None
    want_z = imu.accel[2]
    assert streamed.zacc == pytest.approx(want_z, abs=1e-4), (
        f"want the true specific force {want_z:.4f} m/s^2 got {streamed.zacc} at t={h.core.t:.2f}"
    )


def test_water_depth_on_request_at_2_hz_as_ardusubs_autotest_asks():
    """SET_MESSAGE_INTERVAL 500 ms: WATER_DEPTH every 0.5 s of simulated time, the DVL's."""
    h = dived()
    h.run(DIVE_S)
    assert h.command(511, E.MAVLINK_MSG_ID_WATER_DEPTH, 500_000).result == 0
    h.take()
    h.run(5.0)
    msgs = h.take("WATER_DEPTH")
    assert len(msgs) in (10, 11), f"want 10-11 in 5 s at 2 Hz got {len(msgs)} at t={h.core.t:.1f}"
    gaps = {b.time_boot_ms - a.time_boot_ms for a, b in itertools.pairwise(msgs[1:])}
    assert gaps == {500}, f"want every 500 ms of simulated time got gaps {gaps}"
    assert msgs[1].time_boot_ms % 500 == 0, "want the instants phase-locked to boot"
    m, s, x = msgs[-1], h.core.state, h.core.measurement
    want_m = SEAFLOOR_M - float(s[I_Z])
    assert abs(m.distance - want_m) <= ALTITUDE_TOL_M, (
        f"want the DVL altitude {want_m:.2f} m (+- {ALTITUDE_TOL_M}) got {m.distance:.2f} at "
        f"t={h.core.t:.1f}"
    )
    assert (m.id, m.healthy) == (0, 1), f"want rangefinder 0, healthy got {(m.id, m.healthy)}"
    assert m.alt == pytest.approx(-float(x[I_Z]), abs=1e-3), (
        f"want the estimated altitude {-float(x[I_Z]):.3f} m AMSL got {m.alt:.3f}"
    )
    assert m.temperature == 15.0, f"want the water's 15 degC got {m.temperature}"


def test_water_depth_without_bottom_lock_is_refused_with_a_reason():
    h = dived(environment="shelf_edge")
    h.run(1.0)  # at the surface: the DVL is out of the water
    ack = h.command(512, E.MAVLINK_MSG_ID_WATER_DEPTH)
    assert ack.result == E.MAV_RESULT_FAILED, f"want FAILED got {ack.result}"
    texts = [t.text for t in h.take("STATUSTEXT")]
    assert any("No WATER_DEPTH now" in t for t in texts), (
        f"want a STATUSTEXT saying why got {texts}"
    )


def test_imu_gyros_are_the_ahrs_readings():
    h = dived()
    h.run(DIVE_S)
    x = h.core.measurement
    imu = h.sim.message_now(E.MAVLINK_MSG_ID_RAW_IMU)
    s = h.core.state
    for got, i in ((imu.xgyro, I_P), (imu.ygyro, I_Q), (imu.zgyro, I_R)):
        assert abs(got - x[i] * 1000.0) <= GYRO_TOL_MRAD_S, (
            f"want the AHRS rate {x[i] * 1000:.2f} mrad/s got {got} (truth {s[i] * 1000:.2f})"
        )


def test_default_environment_sends_no_ocean_messages():
    h = Harness()
    h.run(2.0)
    assert not h.take("DISTANCE_SENSOR"), "no rangefinder without an ocean"
    names = {m.name for m in h.take("NAMED_VALUE_FLOAT")}
    assert "NavErr" not in names, f"want no NavErr in the default environment got {names}"


def test_no_bottom_lock_no_distance_sensor():
    h = dived(environment="shelf_edge")
    h.run(1.0)  # at the surface: the DVL is out of the water
    assert not h.take("DISTANCE_SENSOR"), "want no DISTANCE_SENSOR without bottom lock"
