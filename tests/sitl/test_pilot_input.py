"""Pilot input over UDP: RC_CHANNELS_OVERRIDE, MANUAL_CONTROL buttons, the pilot failsafe.

A real process at --speedup 20. What the ArduSub clients do (MAVProxy's ``rc``, the Blue
Robotics ``set_rc_channel_pwm`` example, QGC's gamepad) and what they see: the overrides in
RC_CHANNELS, the fins and propeller in SERVO_OUTPUT_RAW (servo1 stern plane, servo2 rudder,
servo3 propeller), arming and modes from buttons, the gain in NAMED_VALUE_FLOAT PilotGain.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from tests.sitl.reliability import set_param, wait_wall
from tests.sitl.sitl_client import Vehicle, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]

IGNORE, RELEASE = 65535, 0
MODE_ALT_HOLD, MODE_MANUAL = 2, 19
BTN_DISARM, BTN_ARM, BTN_DEPTH_HOLD, BTN_MANUAL, BTN_GAIN_UP = 4, 6, 2, 1, 11
PWM_TOL = 2  # us


def _override(v: Vehicle, chans: dict[int, int]) -> None:
    raw = [chans.get(i, IGNORE) for i in range(1, 9)]
    v.mav.rc_channels_override_send(v.conn.target_system, 1, *raw)


def _servo(v: Vehicle, cond, sim_s: float = 3.0):
    return v.wait("SERVO_OUTPUT_RAW", cond, sim_s=sim_s)


@pytest.fixture(scope="module")
def sitl() -> Iterator[Vehicle]:
    with vehicle(speedup="20") as v:
        v.heartbeat()
        yield v


@pytest.fixture
def v(sitl: Vehicle) -> Vehicle:
    """The module's vehicle: disarmed in MANUAL, overrides released, gain 0.5, no old texts."""
    sitl.mav.rc_channels_override_send(sitl.conn.target_system, 1, *([RELEASE] * 8))
    assert sitl.command(400, 0) == 0
    assert sitl.set_mode(MODE_MANUAL) == 0
    assert set_param(sitl, "JS_GAIN_DEFAULT", 0.5) == 0.5  # applied at once
    sitl.drain()
    sitl.texts.clear()
    return sitl


def _press(v: Vehicle, button: int) -> None:
    v.mav.manual_control_send(v.conn.target_system, 0, 0, 500, 0, 1 << button)
    v.mav.manual_control_send(v.conn.target_system, 0, 0, 500, 0, 0)


def test_rc_override_drives_the_outputs_and_is_echoed_then_released_and_expires(v: Vehicle):
    assert v.arm() == 0  # MANUAL: the channels pass through
    _override(v, {5: 1900, 3: 1100})  # forward full, throttle full down (dive)
    out = _servo(v, lambda m: m.servo3_raw >= 1900 - PWM_TOL)
    assert out is not None, "want the propeller at full ahead (servo3 1900 us)"
    assert abs(out.servo1_raw - 1900) <= PWM_TOL, "want the stern plane full dive (+)"
    rc = v.wait("RC_CHANNELS", lambda m: m.chan5_raw == 1900, sim_s=2.0)
    assert rc is not None
    assert rc.chan3_raw == 1100
    _override(v, {4: 1700})  # UINT16_MAX elsewhere: the other overrides stay
    out = _servo(v, lambda m: m.servo2_raw < 1500 - 100)
    assert out is not None, "want the rudder to starboard (-) for yaw right"
    assert out.servo3_raw >= 1900 - PWM_TOL
    v.mav.rc_channels_override_send(v.conn.target_system, 1, *([RELEASE] * 8))
    assert _servo(v, lambda m: abs(m.servo3_raw - 1500) <= PWM_TOL) is not None, "0 releases"
    _override(v, {5: 1700})
    assert _servo(v, lambda m: m.servo3_raw > 1600) is not None
    t_set = v.t
    back = _servo(v, lambda m: abs(m.servo3_raw - 1500) <= PWM_TOL, sim_s=6.0)
    assert back is not None, "want the override to expire (RC_OVERRIDE_TIME 3 s)"
    assert v.t - t_set >= 3.0 - 0.5, f"want it to last 3 s, gone after {v.t - t_set:.1f} s"
    lost = v.statustext_containing("Lost manual control", sim_s=3.0)
    assert lost is not None, "want the pilot-input failsafe once the pilot went quiet"


def test_pilot_input_from_another_system_is_refused_with_a_reason(v: Vehicle):
    assert v.arm() == 0
    v.mav.srcSystem = 245  # MAVSDK's sysid, not MAV_GCS_SYSID
    _override(v, {5: 1900})
    v.mav.srcSystem = 255
    text = v.statustext_containing("ignored: MAV_GCS_SYSID is 255")
    assert text == "RC_CHANNELS_OVERRIDE from sysid 245 ignored: MAV_GCS_SYSID is 255"
    assert _servo(v, lambda m: m.servo3_raw != 1500, sim_s=2.0) is None


def test_gamepad_buttons_arm_change_modes_and_step_the_gain(v: Vehicle):
    _press(v, BTN_ARM)
    assert v.wait("HEARTBEAT", lambda m: m.base_mode & 128, sim_s=3.0) is not None
    _press(v, BTN_DEPTH_HOLD)
    assert v.wait("HEARTBEAT", lambda m: m.custom_mode == MODE_ALT_HOLD, sim_s=3.0)
    _press(v, BTN_GAIN_UP)
    assert v.statustext_containing("#Gain is 75%") is not None
    gain = v.wait("NAMED_VALUE_FLOAT", lambda m: m.name == "PilotGain", sim_s=2.0)
    assert gain.value == pytest.approx(0.75)
    _press(v, BTN_MANUAL)
    assert v.wait("HEARTBEAT", lambda m: m.custom_mode == MODE_MANUAL, sim_s=3.0)
    _press(v, BTN_DISARM)
    hb = v.wait("HEARTBEAT", lambda m: not m.base_mode & 128, sim_s=3.0)
    assert hb is not None, "want disarmed by button 4"


def test_a_joystick_held_at_full_ahead_keeps_the_propeller_running(v: Vehicle):
    assert v.arm() == 0
    end = time.monotonic() + 1.0  # 20 s of simulated time, a joystick at ~20 Hz wall
    while time.monotonic() < end:
        v.mav.manual_control_send(v.conn.target_system, 1000, 0, 500, 0, 0)
        wait_wall(v, "SERVO_OUTPUT_RAW", wall_s=0.05)
    out = _servo(v, lambda m: True)
    assert abs(out.servo3_raw - 1700) <= PWM_TOL, "full stick at gain 0.5 is 1700 us"
    assert v.statustext_containing("Lost manual control", sim_s=0.5) is None
