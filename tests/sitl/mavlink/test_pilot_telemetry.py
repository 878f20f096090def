"""sitl/mavlink/pilot_telemetry.py: servo outputs by SERVOn_FUNCTION, RC_CHANNELS, named values."""

from __future__ import annotations

import math
from dataclasses import replace

from sitl.mavlink.framing import message
from sitl.mavlink.pilot_telemetry import servo_output_raw
from tests.sitl.sim_harness import Harness

FIN_MAX = math.radians(13.6)


def test_servo_outputs_follow_their_functions_and_signs():
    h = Harness()
    sn = h.sim.snapshot()
    sn = replace(sn, cmd=(FIN_MAX, -FIN_MAX / 2, 3000.0), servo_functions=(33, 19, 0, 21, 70))
    m = message(36, servo_output_raw(sn))
    got = (m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw, m.servo5_raw, m.servo6_raw)
    assert got == (1700, 1900, 0, 1300, 1700, 0), "motor, +stern plane, none, -rudder, throttle"


def test_rc_channels_and_pilot_values_reach_the_wire():
    h = Harness()
    h.core.rc_override([None, None, None, None, 1800])
    rc = h.sim.message_now(65)
    assert (rc.chancount, rc.chan5_raw, rc.chan1_raw, rc.rssi) == (18, 1800, 1500, 255)
    names = {m.name: m.value for m in h.sim.message_now(251)}
    assert names == {"RTF": 0.0, "PilotGain": 0.5, "InputHold": 0.0, "RollPitch": 0.0}
