"""sitl/vehicle/channels.py: modes, arming, channel composition, the pilot channels' mapping."""

from __future__ import annotations

import math

import pytest

from autopilot.types import PitchMode, SpeedMode, YawMode
from sitl.mavlink.status_values import base_mode
from sitl.vehicle import Limits, Mode, ModeLogic
from sitl.vehicle.inputs import PilotAxes, SetpointInput, TurnRequest

LIMITS = Limits(
    depth_max=100.0,
    pitch_max=math.radians(30),
    yaw_rate_max=math.radians(15),
    fin_max=math.radians(13.6),
    rpm_max=6000.0,
    speed_max=5.0,
)
DT = 0.01


def state(depth=0.0, psi=0.0):
    s = [0.0] * 15
    s[8], s[11] = depth, psi
    return s


def test_boot_is_manual_disarmed_base_mode_81():
    v = ModeLogic(LIMITS)
    assert (v.mode, v.armed, base_mode(v.mode, v.armed)) == (Mode.MANUAL, False, 81)


def test_armed_guided_base_mode_217():
    v = ModeLogic(LIMITS)
    v.set_mode(4, state())
    v.arm(True, state())
    assert base_mode(v.mode, v.armed) == 217


@pytest.mark.parametrize(
    ("mode", "want"), [(0, 209), (2, 209), (3, 217), (4, 217), (7, 217), (9, 209), (16, 217),
                       (19, 209), (21, 209)],
)  # fmt: skip
def test_guided_enabled_flag_in_the_modes_ardusub_sets_it(mode, want):
    # ArduSub's GCS_MAVLINK_Sub::base_mode: GUIDED_ENABLED (8) in AUTO, GUIDED, CIRCLE, POSHOLD
    assert base_mode(mode, True) == want, f"mode {mode}: want {want}"


def test_channels_compose_depth_then_heading_then_speed():
    v = ModeLogic(LIMITS)
    v.set_mode(4, state(2.0, 0.3))
    v.apply_setpoint(SetpointInput(source="t", depth=10.0), state())
    v.apply_setpoint(SetpointInput(source="t", heading=1.0), state())
    v.set_speed(1.5)
    sp = v.setpoint(state(), DT)
    assert (sp.pitch_mode, sp.yaw_mode, sp.speed_mode) == (
        PitchMode.DEPTH,
        YawMode.HEADING,
        SpeedMode.SPEED,
    )
    assert (sp.depth, sp.heading, sp.speed) == pytest.approx((10.0, 1.0, 1.5))


def test_pitch_replaces_depth_but_leaves_heading():
    v = ModeLogic(LIMITS)
    v.set_mode(4, state(5.0, 0.5))
    v.apply_setpoint(SetpointInput(source="t", pitch=0.1), state())
    sp = v.setpoint(state(), DT)
    assert sp.pitch_mode is PitchMode.PITCH
    assert sp.yaw_mode is YawMode.HEADING
    assert sp.heading == pytest.approx(0.5)


def test_alt_hold_holds_current_depth_and_ignores_pitch():
    v = ModeLogic(LIMITS)
    v.set_mode(2, state(7.0))
    notes = v.apply_setpoint(SetpointInput(source="t", pitch=0.1), state(7.0))
    sp = v.setpoint(state(7.0), DT)
    assert sp.pitch_mode is PitchMode.DEPTH
    assert sp.depth == pytest.approx(7.0)
    assert any("pitch ignored" in n for n in notes)


def test_depth_beyond_limit_is_refused_with_a_note():
    v = ModeLogic(LIMITS)
    v.set_mode(4, state(1.0))
    notes = v.apply_setpoint(SetpointInput(source="t", depth=150.0), state(1.0))
    assert v.setpoint(state(), DT).depth == pytest.approx(1.0)
    assert notes


def test_setpoints_ignored_in_manual():
    v = ModeLogic(LIMITS)
    notes = v.apply_setpoint(SetpointInput(source="t", depth=5.0), state())
    assert notes
    assert v.setpoint(state(), DT).pitch_mode is PitchMode.MANUAL


def test_forced_direction_turn_goes_the_long_way():
    v = ModeLogic(LIMITS)
    v.set_mode(4, state())
    v.turn(TurnRequest(heading=math.radians(-30), direction=1), state())
    sp = v.setpoint(state(), DT)
    assert sp.yaw_mode is YawMode.YAW_RATE
    assert sp.yaw_rate > 0, "want clockwise (the long way) as commanded"


def test_short_turn_hands_over_to_heading_hold():
    v = ModeLogic(LIMITS)
    v.set_mode(4, state())
    v.turn(TurnRequest(heading=math.radians(100), rate=math.radians(5)), state())
    assert v.setpoint(state(), DT).yaw_mode is YawMode.YAW_RATE
    sp = v.setpoint(state(psi=math.radians(95)), DT)
    assert sp.yaw_mode is YawMode.HEADING
    assert sp.heading == pytest.approx(math.radians(100))


def test_manual_control_mapping_signs():
    v = ModeLogic(LIMITS)
    v.manual(PilotAxes(forward=0.5, vertical=1.0, yaw=1.0), state())
    sp = v.setpoint(state(), DT)
    assert sp.rpm == pytest.approx(3000.0)
    assert sp.delta_s == pytest.approx(-LIMITS.fin_max), "stick up = nose up = negative delta_s"
    assert sp.delta_r == pytest.approx(-LIMITS.fin_max), (
        "stick right = starboard = negative delta_r"
    )


def test_alt_hold_vertical_stick_nudges_depth():
    v = ModeLogic(LIMITS)
    v.set_mode(2, state(5.0))
    v.manual(PilotAxes(vertical=-1.0), state(5.0))
    for _ in range(100):
        sp = v.setpoint(state(5.0), DT)
    assert sp.depth == pytest.approx(5.5, abs=1e-6), "want 0.5 m/s down for 1 s"
    v.climb_rate_m_s = 0.25  # PILOT_SPEED_UP
    v.manual(PilotAxes(vertical=1.0), state(5.0))
    for _ in range(100):
        sp = v.setpoint(state(5.0), DT)
    assert sp.depth == pytest.approx(5.25, abs=1e-6), "want 0.25 m/s up for 1 s"


def test_throttle_and_pitch_share_the_stern_plane_and_roll_has_no_actuator():
    v = ModeLogic(LIMITS)
    notes = v.manual(PilotAxes(vertical=0.5, pitch=0.75, roll=0.5), state())
    assert v.setpoint(state(), DT).delta_s == pytest.approx(-LIMITS.fin_max), "sum, clipped"
    assert notes == ["Pilot roll input ignored (no actuator)"]
    v.set_mode(4, state())  # GUIDED reads no sticks: say so only when they are deflected
    assert v.manual(PilotAxes(), state()) == []
    assert v.manual(PilotAxes(yaw=0.3), state()) == ["Pilot input ignored in GUIDED"]


@pytest.mark.parametrize("number", [1, 20, 99])  # 21 SURFTRAK: test_surftrak.py; 7, 16 fly
def test_unsupported_modes_refused_with_name(number):
    out = ModeLogic(LIMITS).set_mode(number, state())
    assert not out.ok
    assert str(number) in out.text


def test_set_actuators_is_manual_only_and_clamps_to_the_limits():
    logic = ModeLogic(LIMITS)
    out = logic.set_actuators(0.1, -1.0, 9000.0)
    assert out.ok, out.text
    sp = logic.setpoint(state(), DT)
    assert (sp.pitch_mode, sp.yaw_mode, sp.speed_mode) == (
        PitchMode.MANUAL, YawMode.MANUAL, SpeedMode.RPM,
    )  # fmt: skip
    assert (sp.delta_s, sp.delta_r, sp.rpm) == (0.1, -LIMITS.fin_max, LIMITS.rpm_max), (
        f"want (0.1, -fin_max, rpm_max) got {(sp.delta_s, sp.delta_r, sp.rpm)}"
    )
    logic.set_mode(int(Mode.GUIDED), state())
    refused = logic.set_actuators(0.0, 0.0, 0.0)
    assert not refused.ok
    assert "MANUAL only" in refused.text, refused.text
    logic.set_mode(int(Mode.MANUAL), state())
    bad = logic.set_actuators(math.nan, 0.0, 0.0)
    assert not bad.ok
    assert "finite" in bad.text, bad.text


def test_circle_modes_hold_depth_and_heading_and_take_only_the_vertical_stick():
    logic = ModeLogic(LIMITS)
    s = state(depth=4.0)
    for mode in (7, 16):
        assert logic.set_mode(mode, s).ok
        sp = logic.setpoint(s, 0.01)
        assert (sp.pitch_mode, sp.depth) == (PitchMode.DEPTH, 4.0)
        notes = logic.manual(PilotAxes(vertical=1.0, yaw=0.5, forward=0.4), s)
        assert notes == [
            f"Pilot forward input ignored in {logic.mode.name} (the circle steers)",
            f"Pilot yaw input ignored in {logic.mode.name} (the circle steers)",
        ]
        assert logic.pilot_moves_depth
        assert logic.setpoint(s, 1.0).depth == pytest.approx(3.5), "want 0.5 m/s up"
        assert logic.setpoint(s, 0.01).yaw_mode is YawMode.HEADING, "want the yaw stick ignored"
