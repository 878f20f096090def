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

PWM_CENTRE, PWM_HALF_RANGE = 1500, 400
RSSI_UNKNOWN = 255
#: SERVO_OUTPUT_RAW's time_usec is a uint32: it wraps every 71.6 min, as ArduPilot's micros32.
UINT32_WRAP = 1 << 32
#: SERVOn_FUNCTION values an output can carry here (ArduPilot's SRV_Channel numbers).
FUNCTION_NONE, FUNCTION_ELEVATOR, FUNCTION_RUDDER, FUNCTION_MOTOR1, FUNCTION_THROTTLE = (
    0, 19, 21, 33, 70,
)  # fmt: skip
SERVO_FUNCTIONS = {
    FUNCTION_NONE: "disabled", FUNCTION_ELEVATOR: "stern plane (elevator)",
    FUNCTION_RUDDER: "rudder", FUNCTION_MOTOR1: "propeller (motor 1)",
    FUNCTION_THROTTLE: "propeller (throttle)",
}  # fmt: skip
#: SERVO1..SERVO8 by default: stern plane, rudder, propeller, the rest unused.
DEFAULT_SERVO_FUNCTIONS = (FUNCTION_ELEVATOR, FUNCTION_RUDDER, FUNCTION_MOTOR1) + (0,) * 5


def _pwm(value: float, limit: float) -> int:
    return round(PWM_CENTRE + PWM_HALF_RANGE * max(-1.0, min(1.0, value / limit)))


def servo_output_raw(sn: Snapshot) -> Values:
    """SERVO_OUTPUT_RAW: the commanded stern plane, rudder and propeller on their outputs."""
    ds, dr, n = sn.cmd
    by_function = {
        FUNCTION_ELEVATOR: _pwm(ds, sn.fin_max), FUNCTION_RUDDER: _pwm(dr, sn.fin_max),
        FUNCTION_MOTOR1: _pwm(n, sn.rpm_max), FUNCTION_THROTTLE: _pwm(n, sn.rpm_max),
    }  # fmt: skip
    pwm = [by_function.get(f, 0) for f in sn.servo_functions[:8]]
    pwm += [0] * (8 - len(pwm))
    return (sn.time_boot_ms * 1000 % UINT32_WRAP, 0, *pwm)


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
