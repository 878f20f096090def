"""sitl/mavlink/commands.py via the dispatcher (no sockets): one COMMAND_ACK per command."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.sim_harness import GCS, Harness

ACCEPTED, DENIED, UNSUPPORTED, FAILED = 0, 2, 3, 4


@pytest.fixture
def h():
    return Harness()


def test_arm_accepted_and_ack_addressed_to_sender(h):
    ack = h.command(400, 1)
    assert ack.result == ACCEPTED
    assert (ack.target_system, ack.target_component) == GCS
    assert h.core.armed


def test_component_zero_is_broadcast_and_other_components_are_not_us(h):
    assert h.command(400, 1, target=(1, 0)).result == ACCEPTED
    assert h.command(400, 0, target=(1, 50)) is None
    assert h.command(400, 0, target=(7, 1)) is None
    assert h.core.armed


def test_force_disarm_value(h):
    h.command(400, 1)
    assert h.command(400, 0, 21196).result == ACCEPTED
    assert not h.core.armed


def test_bad_arm_param_denied_with_statustext(h):
    ack = h.command(400, 3)
    assert ack.result == DENIED
    assert any("param1" in t.text for t in h.take("STATUSTEXT"))


@pytest.mark.parametrize(
    ("mode", "want"),
    [
        (4, ACCEPTED),
        (2, ACCEPTED),
        (0, ACCEPTED),
        (9, ACCEPTED),
        (19, ACCEPTED),
        (16, ACCEPTED),
        (7, ACCEPTED),
        (1, DENIED),
        (20, DENIED),
        (55, DENIED),
        (3, DENIED),
    ],
)
def test_do_set_mode_results(h, mode, want):
    assert h.command(176, 1, mode).result == want


def test_do_set_mode_requires_custom_mode_flag(h):
    ack = h.command(176, 4, 0)  # mode number in param1, as mavlink2rest #33
    assert ack.result == DENIED
    assert h.core.mode.value == 19


def test_nan_parameter_denied(h):
    assert h.command(176, 1, math.nan).result == DENIED


def test_unknown_command_unsupported_with_reason(h):
    assert h.command(42424).result == UNSUPPORTED
    assert any("unsupported" in t.text for t in h.take("STATUSTEXT"))


def test_legacy_set_mode(h):
    h.feed(mavlink.MAVLink_set_mode_message(1, 1, 2))
    assert h.core.mode.value == 2
    assert [a.result for a in h.take("COMMAND_ACK")] == [ACCEPTED]


def test_condition_yaw_bad_direction_denied(h):
    h.command(176, 1, 4)
    assert h.command(115, 90, 0, 5, 0).result == DENIED


def test_change_speed_rules(h):
    h.command(176, 1, 4)
    assert h.command(178, 1, 1.5, -1).result == ACCEPTED
    assert h.core.logic.setpoint(h.core.s, 0.01).speed == pytest.approx(1.5)
    assert h.command(178, 1, 0, -1).result == DENIED
    assert h.command(178, 2, 1.0, -1).result == DENIED  # climb speed
    assert h.command(178, 1, 50.0, -1).result == DENIED  # beyond the vehicle


def test_direct_rpm_via_throttle_percent(h):
    h.command(176, 1, 4)
    assert h.command(178, 1, -1, 25).result == ACCEPTED
    sp = h.core.logic.setpoint(h.core.s, 0.01)
    assert sp.speed_mode.name == "RPM"
    assert sp.rpm == pytest.approx(1500.0)


def test_request_message_autopilot_version_and_home(h):
    assert h.command(512, 148).result == ACCEPTED
    (v,) = h.take("AUTOPILOT_VERSION")
    assert v.flight_sw_version >> 24 == 4
    assert v.capabilities & 4
    assert h.command(520, 1).result == ACCEPTED
    assert h.take("AUTOPILOT_VERSION")
    assert h.command(410).result == ACCEPTED
    assert h.take("HOME_POSITION")
    assert h.command(512, 242).result == ACCEPTED
    assert h.take("HOME_POSITION")
    assert h.command(512, 9999).result == FAILED  # as ArduPilot: no sender for it


@pytest.mark.parametrize(
    ("msgid", "want"),
    [
        (87, "No POSITION_TARGET_GLOBAL_INT now (in MANUAL)"),  # a setpoint before GUIDED
        (241, "No VIBRATION from this vehicle"),
        (9999, "No message 9999 (not in the dialect)"),
    ],
)
def test_request_message_says_why_there_is_nothing(h, msgid, want):
    assert h.command(512, msgid).result == FAILED
    texts = [t.text for t in h.take("STATUSTEXT")]
    assert texts == [want], f"want one STATUSTEXT {want!r} got {texts}"
    assert len(want) <= 50, "want it in one STATUSTEXT"


@pytest.mark.parametrize(
    ("msgid", "want"),
    [(241, "No VIBRATION from this vehicle"), (9999, "No message 9999 (not in the dialect)")],
)
def test_set_message_interval_says_why_it_refuses(h, msgid, want):
    assert h.command(511, msgid, 100000).result == DENIED
    texts = [t.text for t in h.take("STATUSTEXT")]
    assert texts == [want], f"want one STATUSTEXT {want!r} got {texts}"


def test_get_message_interval(h):
    assert h.command(510, 30).result == ACCEPTED
    (mi,) = h.take("MESSAGE_INTERVAL")
    assert mi.interval_us == 100000, f"want ATTITUDE at 10 Hz got {mi.interval_us} us"


def test_mission_start_needs_arming(h):
    assert h.command(300).result == FAILED


def test_nav_loiter_unlim_is_poshold_as_ardusub(h):
    here = h.sim.snapshot()
    assert h.command(17).result == ACCEPTED
    assert h.core.mode.value == 16
    assert h.core.circle.is_active
    h.run(1.0)
    msgs = h.take()
    beats = [m for m in msgs if m.get_type() == "HEARTBEAT"]
    assert beats, "want a HEARTBEAT in a simulated second"
    assert beats[-1].custom_mode == 16
    (*_, pt) = [m for m in msgs if m.get_type() == "POSITION_TARGET_GLOBAL_INT"]
    assert (pt.lat_int, pt.lon_int) == (here.lat_e7, here.lon_e7), "want the circle's centre"
    assert pt.type_mask & 3 == 0, "want x/y valid"
    (*_, nco) = [m for m in msgs if m.get_type() == "NAV_CONTROLLER_OUTPUT"]
    assert nco.wp_dist <= 1, f"want the centre where the vehicle stands, got {nco.wp_dist} m"


def test_nav_land_is_surface(h):
    assert h.command(21).result == ACCEPTED
    assert h.core.mode.value == 9


def test_every_command_gets_exactly_one_ack(h):
    for cmd in (400, 176, 115, 178, 511, 510, 512, 520, 410, 21, 17, 185, 300, 1, 246):
        h.take()
        h.feed(mavlink.MAVLink_command_long_message(1, 0, cmd, 0, 1, 0, 0, 0, 0, 0, 0))
        assert len(h.take("COMMAND_ACK")) == 1, f"command {cmd}"


def test_command_int_is_handled(h):
    h.feed(mavlink.MAVLink_command_int_message(1, 1, 0, 176, 0, 0, 1, 4, 0, 0, 0, 0, 0))
    (ack,) = h.take("COMMAND_ACK")
    assert ack.result == ACCEPTED
    assert h.core.mode.value == 4
