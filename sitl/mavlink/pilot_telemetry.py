"""Pilot and output telemetry: RC_CHANNELS, SERVO_OUTPUT_RAW, ArduSub's NAMED_VALUE_FLOATs.

RC_CHANNELS (65, RC_CHAN group, 2 Hz): the 18 channels as the vehicle reads them (an override
while fresh, else the trim, 1500 us; no receiver: rssi 255 = unknown). SERVO_OUTPUT_RAW (36):
each servo output n carries what its SERVOn_FUNCTION names, as PWM ``1500 + 400 * value /
limit`` (1100..1900 us): 19 elevator = the stern plane, 21 rudder, 33 motor 1 = the propeller
(also 70, throttle), 0 nothing (0 us). + is the plant's sign: stern plane + dives, rudder +
turns to port, propeller + ahead. NAMED_VALUE_FLOAT (251, EXT_STAT at 2 Hz, as ArduSub's
``send_info``): PilotGain, InputHold, RollPitch (the values that exist on this vehicle; no
camera, lights or tether), and RTF, the achieved real-time factor.
"""

from __future__ import annotations

from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.state_values import (
    FUNCTION_ELEVATOR,
    FUNCTION_MOTOR1,
    FUNCTION_NONE,
    FUNCTION_RUDDER,
    FUNCTION_THROTTLE,
    servo_functions_of,
    servo_output_raw_values,
)
from sitl.mavlink.status_values import (
    NAMED_VALUES,
    RC_CHANNELS,
    named_value,
    named_value_count,
    rc_channels_values,
)

SERVO_FUNCTIONS = {
    FUNCTION_NONE: "disabled", FUNCTION_ELEVATOR: "stern plane (elevator)",
    FUNCTION_RUDDER: "rudder", FUNCTION_MOTOR1: "propeller (motor 1)",
    FUNCTION_THROTTLE: "propeller (throttle)",
}  # fmt: skip
#: SERVO1..SERVO8 by default: stern plane, rudder, propeller, the rest unused.
DEFAULT_SERVO_FUNCTIONS = (FUNCTION_ELEVATOR, FUNCTION_RUDDER, FUNCTION_MOTOR1) + (0,) * 5


def servo_output_raw(sn: Snapshot) -> Values:
    """SERVO_OUTPUT_RAW: the commanded stern plane, rudder and propeller on their outputs."""
    ds, dr, n = sn.cmd
    return servo_output_raw_values(sn.time_boot_ms, ds, dr, n, sn.fin_max, sn.rpm_max,
                                   servo_functions_of(sn.servo_functions))  # fmt: skip


def rc_channels(sn: Snapshot) -> Values:
    """RC_CHANNELS: the 18 channels the vehicle reads now (us)."""
    return rc_channels_values(sn.time_boot_ms, len(sn.rc), rc_padded(sn.rc))


def rc_padded(rc: tuple[int, ...]) -> tuple[int, ...]:
    """The first ``RC_CHANNELS`` channels, zero-padded to that many."""
    return tuple(rc[:RC_CHANNELS]) + (0,) * (RC_CHANNELS - len(rc))


def named_values(sn: Snapshot) -> list[Values]:
    """ArduSub's NAMED_VALUE_FLOATs that exist here, and RTF (``status_values``)."""
    t, p = sn.time_boot_ms, sn.pilot
    gain, hold, rp = (p.gain, p.input_hold, p.roll_pitch) if p is not None else (0.0, False,
                                                                                False)  # fmt: skip
    return [(t, NAMED_VALUES[i], named_value(i, sn.rtf, gain, hold, rp))
            for i in range(named_value_count(p is not None))]  # fmt: skip
