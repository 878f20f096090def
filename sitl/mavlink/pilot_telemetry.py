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

RSSI_UNKNOWN = 255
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
    ch = list(sn.rc[:18]) + [0] * (18 - len(sn.rc))
    return (sn.time_boot_ms, len(sn.rc), *ch, RSSI_UNKNOWN)


def named_values(sn: Snapshot) -> list[Values]:
    """ArduSub's NAMED_VALUE_FLOATs that exist here, and RTF."""
    t, p = sn.time_boot_ms, sn.pilot
    values = ((b"RTF", sn.rtf),) + (
        ((b"PilotGain", p.gain), (b"InputHold", float(p.input_hold)),
         (b"RollPitch", float(p.roll_pitch))) if p is not None else ()
    )  # fmt: skip
    return [(t, name, v) for name, v in values]
