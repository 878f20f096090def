"""Maintenance commands, as ArduPilot answers them: reboot, calibration, motor test, logs.

* MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN (246): param1 1 (or 3, "to the bootloader") restarts the
  vehicle in place once the COMMAND_ACK is out; the links stay. Refused (FAILED) while armed;
  any other param1 (shutdown, companion computers) is UNSUPPORTED, as ArduPilot.
* MAV_CMD_PREFLIGHT_CALIBRATION (241): param3 = 1 calibrates the barometers: the depth sensor's
  surface pressure BARO2_GND_PRESS becomes the pressure it reads now ("Barometer calibration
  complete"); refused while armed ("Disarm before calibration.", FAILED, ArduSub's text).
  param1 = 1 (gyro) is accepted: the simulated gyros have no bias. Other calibrations (mag,
  RC, accel, compass-motor, airspeed) are UNSUPPORTED.
* MAV_CMD_DO_MOTOR_TEST (209): motor 1 is the propeller. Throttle type 0 (percent) maps
  0..100 % onto 1100..1900 us as ArduSub does (50 % stopped), type 1 is the PWM itself;
  1500 +- 400 us spans -+ the rpm limit. Type 2 (pilot) and the SEQUENCE test order are
  refused ("bad throttle type" / "bad test type", ArduSub's words). Must be armed.
* LOG_REQUEST_LIST / LOG_REQUEST_DATA (dispatcher): there are no DataFlash logs (recordings are
  rerun files on disk), so the list is one LOG_ENTRY with num_logs 0 and data requests end at
  once (LOG_DATA count 0): a log download never waits.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.command_types import (
    ACCEPTED,
    DENIED,
    FAILED,
    UNSUPPORTED,
    Ack,
    Args,
    Context,
    Handler,
    ack_of,
)
from sitl.mavlink.link import Link
from sitl.vehicle import Severity
from sitl.vehicle.pwm import PWM_CENTRE, PWM_MAX, PWM_MIN

PA_PER_HPA = 100.0
THROTTLE_PERCENT, THROTTLE_PWM = 0, 1
ORDER_DEFAULT, ORDER_BOARD = 0, 2


def _reboot(ctx: Context, link: Link, a: Args) -> Ack:
    if a.p[0] not in (1.0, 3.0):
        return Ack(UNSUPPORTED, f"Reboot: param1 {a.p[0]:g} unsupported (1 reboots)")
    if ctx.sim.armed:
        return Ack(FAILED, "Reboot refused: disarm first")
    return Ack(ACCEPTED, after=ctx.reboot)


def _calibration(ctx: Context, link: Link, a: Args) -> Ack:
    gyro, mag, baro, rc, accel = a.p[0], a.p[1], a.p[2], a.p[3], a.p[4]
    if any(v != 0.0 for v in (mag, rc, accel, a.p[5], a.p[6])):
        return Ack(UNSUPPORTED, "Calibration: only gyro (param1) and barometer (param3)")
    if ctx.sim.armed and (baro or gyro):
        return Ack(FAILED, "Disarm before calibration.")
    if baro == 1.0:
        press = ctx.message_now(mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2).press_abs * PA_PER_HPA
        result = ctx.params.set("BARO2_GND_PRESS", float(press))
        if result.error is not None:
            return Ack(FAILED, f"Barometer calibration failed: {result.error}")
        ctx.save_params()
        ctx.sim.notify("Barometer calibration complete")
        return Ack(ACCEPTED)
    if gyro == 1.0:
        return Ack(ACCEPTED)
    return Ack(DENIED, "Calibration: nothing asked (param1 or param3 = 1)")


def motor_rpm(throttle_type: int, throttle: float, rpm_max: float) -> float | None:
    """DO_MOTOR_TEST's throttle as a propeller command (rpm), or None for a bad type."""
    if throttle_type == THROTTLE_PERCENT:
        pwm = PWM_MIN + min(max(throttle, 0.0), 100.0) / 100.0 * (PWM_MAX - PWM_MIN)
    elif throttle_type == THROTTLE_PWM:
        pwm = min(max(throttle, PWM_MIN), PWM_MAX)
    else:
        return None
    return (pwm - PWM_CENTRE) / (PWM_MAX - PWM_CENTRE) * rpm_max


def _motor_test(ctx: Context, link: Link, a: Args) -> Ack:
    motor, kind, throttle, order = a.p[0], a.p[1], a.p[2], a.p[5]
    if order not in (ORDER_DEFAULT, ORDER_BOARD):
        return Ack(FAILED, f"bad test type {order:0.2f}")
    sim = ctx.sim
    rpm = motor_rpm(int(kind), throttle, sim.logic.limits.rpm_max) if kind == int(kind) else None
    if rpm is None:
        return Ack(FAILED, f"bad throttle type {kind:0.2f}")
    if motor != int(motor):
        return Ack(DENIED, f"Motor test: motor {motor:g} is not a number")
    out = sim.motor_test(int(motor), rpm)
    if not out.ok:
        sim.notify("motor test initialization failed!", Severity.WARNING)
    return ack_of(out, FAILED)


C = mavlink
HANDLERS: dict[int, Handler] = {
    C.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: _reboot,
    C.MAV_CMD_PREFLIGHT_CALIBRATION: _calibration,
    C.MAV_CMD_DO_MOTOR_TEST: _motor_test,
}


def log_entry_none() -> Any:
    """LOG_REQUEST_LIST's answer: no logs (one LOG_ENTRY, num_logs 0; it goes to the asker)."""
    return mavlink.MAVLink_log_entry_message(0, 0, 0, 0, 0)


def log_data_end(log_id: int, offset: int) -> Any:
    """LOG_REQUEST_DATA's answer for a log that does not exist: no data (count 0, the end)."""
    return mavlink.MAVLink_log_data_message(log_id, offset, 0, [0] * 90)
