"""ground/identity.py: which vehicle is on the link, from HEARTBEAT and AUTOPILOT_VERSION."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.identity import Kind, classify, custom_version_text

ML = mavlink


def _heartbeat(*, autopilot: int, kind: int = ML.MAV_TYPE_SUBMARINE) -> mavlink.MAVLink_message:
    return ML.MAVLink_heartbeat_message(kind, autopilot, 0, 19, 3, 3)


def _version(custom: bytes) -> mavlink.MAVLink_message:
    return ML.MAVLink_autopilot_version_message(
        0, 0x04050FFF, 0, 0, 0, list(custom.ljust(8, b"\0")), [0] * 8, [0] * 8, 0, 0, 0
    )


def test_remus_sitl_is_known_by_its_custom_version():
    got = classify(_heartbeat(autopilot=ML.MAV_AUTOPILOT_ARDUPILOTMEGA), _version(b"remus010"))
    assert got.kind is Kind.REMUS_SITL, f"want remus-sitl got {got}"
    assert got.echoes is True
    assert got.steppable


def test_ardusub_never_echoes_and_cannot_be_stepped():
    for version in (_version(b"8f2bd6ae"), None):  # with or without AUTOPILOT_VERSION
        got = classify(_heartbeat(autopilot=ML.MAV_AUTOPILOT_ARDUPILOTMEGA), version)
        assert got.kind is Kind.ARDUSUB, f"want ArduSub got {got}"
        assert got.echoes is False
        assert not got.steppable


def test_anything_else_is_learnt_from_its_first_setpoint():
    got = classify(_heartbeat(autopilot=ML.MAV_AUTOPILOT_PX4), _version(b"abcdef12"))
    assert got.kind is Kind.OTHER, f"want other got {got}"
    assert got.echoes is None
    rover = classify(_heartbeat(autopilot=3, kind=ML.MAV_TYPE_GROUND_ROVER), None)
    assert rover.kind is Kind.OTHER, f"want an ArduPilot rover to be other got {rover}"


def test_custom_version_text_strips_the_padding():
    assert custom_version_text(_version(b"remus")) == "remus"
