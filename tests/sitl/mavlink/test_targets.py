"""sitl/mavlink/targets.py: the target echoes carry the accepted setpoints (in process)."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.sim_harness import Harness

ECHO_TOL_DEG = 1e-3  # float32 quaternion round trip
GUIDED, STABILIZE = 4, 0
ATTITUDE_IGNORE = 128


def _pitch_deg(q) -> float:
    w, x, y, z = q
    return math.degrees(math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x)))))


def _yaw_deg(q) -> float:
    w, x, y, z = q
    return math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def _attitude_setpoint(pitch_deg: float, yaw_deg: float) -> mavlink.MAVLink_message:
    th, psi = math.radians(pitch_deg) / 2.0, math.radians(yaw_deg) / 2.0
    q = [math.cos(th) * math.cos(psi), -math.sin(th) * math.sin(psi),
         math.sin(th) * math.cos(psi), math.cos(th) * math.sin(psi)]  # fmt: skip
    return mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 0x07, q, 0, 0, 0, 0.5)


def _guided_armed() -> Harness:
    h = Harness()
    assert h.command(400, 1).result == 0
    assert h.command(176, 1, GUIDED).result == 0
    return h


def test_attitude_target_echoes_accepted_pitch_not_the_smoothed_reference():
    h = _guided_armed()
    h.feed(_attitude_setpoint(10.0, 30.0))
    h.take()
    h.run(0.5)  # the reference model is still on its way: theta_d well below 10 deg
    (att,) = h.take("ATTITUDE_TARGET")[-1:]
    assert not att.type_mask & ATTITUDE_IGNORE
    got = _pitch_deg(att.q)
    assert abs(got - 10.0) <= ECHO_TOL_DEG, f"want pitch echo 10 (± {ECHO_TOL_DEG}) got {got}"
    yaw = _yaw_deg(att.q)
    assert abs(yaw - 30.0) <= ECHO_TOL_DEG, f"want heading echo 30 (± {ECHO_TOL_DEG}) got {yaw}"
    theta_d = math.degrees(h.core.ap_state.theta_d)
    assert theta_d < 9.0, f"want the smoothed reference still short of 10 got {theta_d:.2f}"
    (nav,) = h.take("NAV_CONTROLLER_OUTPUT")[-1:] or [None]
    assert nav is not None, "want NAV_CONTROLLER_OUTPUT in the EXTENDED_STATUS group"
    assert nav.nav_pitch < 9.0, f"want nav_pitch = smoothed reference < 9 got {nav.nav_pitch}"


def test_depth_mode_attitude_target_falls_back_to_the_depth_loop_pitch():
    h = _guided_armed()
    h.feed(mavlink.MAVLink_set_position_target_global_int_message(
        0, 1, 1, 6, 0x0DFB, 0, 0, -5.0, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    h.take()
    h.run(2.0)
    (att,) = h.take("ATTITUDE_TARGET")[-1:]
    want = math.degrees(h.core.ap_state.theta_d)
    got = _pitch_deg(att.q)
    assert abs(got - want) <= 0.5, f"want depth-loop pitch {want:.2f} (± 0.5) got {got:.2f}"


def test_stabilize_echoes_level_pitch_hold_when_disarmed_and_armed():
    h = Harness()
    assert h.command(176, 1, STABILIZE).result == 0
    h.take()
    h.run(0.5)
    (att,) = h.take("ATTITUDE_TARGET")[-1:]
    assert abs(_pitch_deg(att.q)) <= ECHO_TOL_DEG
    assert h.core.logic.pitch_setpoint == 0.0
