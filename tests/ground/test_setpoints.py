"""ground/setpoints.py: setpoints confirmed on vehicles that echo them and on ones that do not.

Against the fake vehicle's three flavours (tests/ground/fake_vehicle.py): remus-sitl-like
(echoes, also on request), ArduSub-like (never echoes; NAV_CONTROLLER_OUTPUT only) and a
generic vehicle the client has to learn about from its first setpoint.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

import pytest

from ground.commands import Confirmation
from ground.errors import CommandDenied
from ground.identity import Kind
from ground.vehicle import Vehicle
from tests.ground.fake_vehicle import FakeVehicle

ACK_TIMEOUT_S = 1.5  # wall: the client's budget per answer in these tests
#: Wall slack on top of the ACK timeout for a setter to return (a loaded machine).
RETURN_SLACK_S = 5.0
NAV_CONFIRMED = Confirmation(confirmed=True, by="NAV_CONTROLLER_OUTPUT")


@contextlib.contextmanager
def _connected(flavour: str, **options: Any) -> Iterator[tuple[Vehicle, FakeVehicle]]:
    vehicle = Vehicle.listen("udpin:127.0.0.1:0", ack_timeout_s=ACK_TIMEOUT_S)
    assert vehicle.local_port
    with FakeVehicle(vehicle.local_port, flavour=flavour, **options) as fv:
        try:
            vehicle.wait(timeout_s=30)
            yield vehicle, fv
        finally:
            vehicle.close()


def _received(fv: FakeVehicle, kind: str) -> list[Any]:
    return [m for m in list(fv.received) if m.get_type() == kind]


def _timed(call: Any, *args: Any) -> tuple[Any, float]:
    start = time.monotonic()
    return call(*args), time.monotonic() - start


def test_ardusub_is_identified_and_known_not_to_echo():
    with _connected("ardusub") as (vehicle, _fv):
        assert vehicle.identity.kind is Kind.ARDUSUB, f"want ArduSub got {vehicle.identity}"
        assert vehicle.identity.custom_version == "8f2bd6ae"
        assert vehicle.echoes_setpoints is False
        assert not vehicle.identity.steppable


def test_ardusub_pitch_is_confirmed_by_nav_controller_output():
    with _connected("ardusub") as (vehicle, fv):
        vehicle.set_mode("GUIDED")
        done, took = _timed(vehicle.set_pitch, 6.0)
        assert done == NAV_CONFIRMED, f"want confirmed by NAV_CONTROLLER_OUTPUT got {done}"
        assert took < ACK_TIMEOUT_S + RETURN_SLACK_S, f"want a prompt return got {took:.2f} s"
        assert fv.pitch_ref == pytest.approx(6.0)


def test_ardusub_depth_in_alt_hold_is_confirmed_and_in_guided_is_sent_unconfirmed():
    with _connected("ardusub") as (vehicle, fv):
        vehicle.set_mode("ALT_HOLD")
        done = vehicle.set_depth(4.0)
        assert done == NAV_CONFIRMED, f"want confirmed by NAV_CONTROLLER_OUTPUT got {done}"
        assert fv.depth_ref == pytest.approx(4.0)
        vehicle.set_mode("GUIDED")  # ArduSub ignores a depth-only target in GUIDED
        done, took = _timed(vehicle.set_depth, 6.0)
        assert not done.confirmed, f"want sent, unconfirmed got {done}"
        assert str(done).startswith("sent, unconfirmed (no POSITION_TARGET_GLOBAL_INT echo")
        assert took < ACK_TIMEOUT_S + RETURN_SLACK_S, f"want no hang got {took:.2f} s"


def test_ardusub_yaw_rate_returns_unconfirmed_at_once():
    with _connected("ardusub") as (vehicle, fv):
        vehicle.set_mode("GUIDED")
        done, took = _timed(vehicle.set_yaw_rate, 3.0)
        assert done == Confirmation(confirmed=False, by="ArduSub reports no yaw rate target")
        assert took < ACK_TIMEOUT_S, f"want no wait for evidence got {took:.2f} s"
        deadline = time.monotonic() + ACK_TIMEOUT_S + RETURN_SLACK_S
        while not _received(fv, "SET_POSITION_TARGET_LOCAL_NED") and time.monotonic() < deadline:
            time.sleep(0.01)
        assert _received(fv, "SET_POSITION_TARGET_LOCAL_NED"), "want the setpoint sent anyway"


def test_ardusub_refusals_are_said_not_waited_for():
    with _connected("ardusub") as (vehicle, _fv):
        with pytest.raises(CommandDenied, match=r"depth 5 m: ArduSub ignores it in MANUAL"):
            vehicle.set_depth(5.0)
        with pytest.raises(CommandDenied, match=r"rpm 1000 refused \(DENIED\): ArduSub has no"):
            vehicle.set_rpm(1000.0)
        assert vehicle.set_speed(1.0).by == "COMMAND_ACK"


def test_remus_setpoints_are_confirmed_by_asking_for_the_echo():
    with _connected("remus") as (vehicle, fv):
        assert vehicle.identity.kind is Kind.REMUS_SITL
        assert vehicle.echoes_setpoints is True
        vehicle.set_mode("GUIDED")
        for call, value, echo in (
            (vehicle.set_depth, 3.0, "POSITION_TARGET_GLOBAL_INT"),
            (vehicle.set_yaw_rate, -2.0, "POSITION_TARGET_LOCAL_NED"),
            (vehicle.set_pitch, 4.0, "ATTITUDE_TARGET"),
        ):
            done = call(value)
            assert done == Confirmation(confirmed=True, by=echo), f"want {echo} got {done}"
        asked = [int(m.param1) for m in fv.received
                 if m.get_type() == "COMMAND_LONG" and m.command == 512]  # fmt: skip
        assert {87, 85, 83} <= set(asked), f"want each echo requested got {asked}"


def test_a_generic_vehicle_is_learnt_from_its_first_setpoint():
    with _connected("generic", echo=True) as (vehicle, _fv):
        assert vehicle.identity.kind is Kind.OTHER
        assert vehicle.echoes_setpoints is None
        vehicle.set_mode("GUIDED")
        done = vehicle.set_depth(2.0)
        assert done.by == "POSITION_TARGET_GLOBAL_INT", f"want the streamed echo got {done}"
        assert vehicle.echoes_setpoints is True
    with _connected("generic", echo=False) as (vehicle, _fv):
        vehicle.set_mode("GUIDED")
        first, took = _timed(vehicle.set_depth, 2.0)
        assert not first.confirmed, f"want sent, unconfirmed got {first}"
        assert vehicle.echoes_setpoints is False
        assert took < ACK_TIMEOUT_S + RETURN_SLACK_S, f"want the wait bounded got {took:.2f} s"
        second, took = _timed(vehicle.set_yaw_rate, 1.0)
        assert not second.confirmed, f"want sent, unconfirmed got {second}"
        assert took < ACK_TIMEOUT_S, f"want no second wait for an echo got {took:.2f} s"
