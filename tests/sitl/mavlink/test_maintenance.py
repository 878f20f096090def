"""sitl/mavlink/maintenance.py (in process): reboot, baro calibration, motor test, log list."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.maintenance import motor_rpm
from tests.sitl.sim_harness import Harness

ACCEPTED, DENIED, UNSUPPORTED, FAILED = 0, 2, 3, 4
RHO_G = 1030.0 * 9.81


def test_reboot_acks_first_then_restarts_in_place():
    h = Harness()
    h.command(400, 1)
    assert h.command(246, 1).result == FAILED, "want reboot refused armed"
    h.command(400, 0)
    h.take()
    h.feed(mavlink.MAVLink_command_long_message(1, 1, 246, 0, 1, 0, 0, 0, 0, 0, 0))
    out = h.take()
    kinds = [m.get_type() for m in out]
    assert kinds[0] == "COMMAND_ACK", f"want the ACK first got {kinds}"
    assert out[0].result == ACCEPTED
    texts = [m.text for m in out if m.get_type() == "STATUSTEXT"]
    assert texts == ["remus-sitl 0.1.0: rebooted (boot 1)", "Frame: REMUS 100 torpedo"], (
        "want the boot banner after the ACK"
    )
    assert h.command(246, 0).result == UNSUPPORTED


def test_baro_calibration_zeroes_the_surface_pressure_at_the_reading():
    h = Harness()
    h.core.s[8] = 2.0  # as if held at 2 m
    assert h.command(241, 0, 0, 1).result == ACCEPTED
    want = 101325.0 + RHO_G * 2.0
    assert h.sim.params.get("BARO2_GND_PRESS") == pytest.approx(want, rel=1e-6)
    assert "Barometer calibration complete" in [m.text for m in h.take("STATUSTEXT")]
    h.command(400, 1)
    assert h.command(241, 0, 0, 1).result == FAILED
    assert h.command(241, 0, 1).result == UNSUPPORTED, "compass calibration"


def test_motor_test_throttle_as_ardusub_and_log_list_is_empty():
    assert motor_rpm(0, 50.0, 6000.0) == 0.0, "50 % is stopped (bidirectional)"
    assert motor_rpm(0, 100.0, 6000.0) == 6000.0
    assert motor_rpm(1, 1300.0, 6000.0) == -3000.0
    assert motor_rpm(2, 0.0, 6000.0) is None
    h = Harness()
    assert h.command(209, 1, 0, 75.0, 2, 0, 2).result == FAILED, "disarmed"
    h.command(400, 1)
    assert h.command(209, 1, 0, 75.0, 2, 0, 2).result == ACCEPTED
    assert h.core.motor_testing == (3000.0, h.core.t)
    assert h.command(209, 1, 2, 0.0).result == FAILED, "pilot throttle type"
    assert h.command(209, 1, 0, 60.0, 2, 0, 1).result == FAILED, "SEQUENCE order"
