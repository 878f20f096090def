"""COMMAND_LONG / COMMAND_INT: exactly one COMMAND_ACK per command, addressed to the sender.

ACCEPTED when done; DENIED for bad parameters (NaN, out of range, unknown mode) or a refused
state change; FAILED when it cannot be executed now; UNSUPPORTED for unknown commands. Every
non-ACCEPTED result also gets a STATUSTEXT saying why. Unit conversions (degrees, deg/s,
throttle percent) happen here. Direct rpm: MAV_CMD_DO_CHANGE_SPEED with param2 = -1 ("no speed
change") and param3 = throttle percent, rpm = param3 / 100 * max_rpm (negative = astern).
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.guidance import Point
from autopilot.state import I_PSI, I_X, I_Y
from sitl.geo import geo_of
from sitl.mavlink import goto, maintenance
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
from sitl.vehicle import Severity, TurnRequest
from sitl.vehicle.fence import ALL_FENCES, MIN_ALT
from sitl.vehicle.modes import Mode

C = mavlink  # MAV_CMD_* names
FORCE_ARM, FORCE_DISARM = 2989.0, 21196.0
#: AUTOPILOT_VERSION: ArduSub-compatible 4.5.0 official; the git-hash slot names us.
FLIGHT_SW_VERSION = (4 << 24) | (5 << 16) | (0 << 8) | 255
_CAP = "MAV_PROTOCOL_CAPABILITY_"
#: What AUTOPILOT_VERSION says this vehicle does (no FTP: MAVFTP is answered with a NAK).
CAPABILITIES = sum(getattr(mavlink, _CAP + name) for name in (
    "MISSION_FLOAT", "MISSION_INT", "COMMAND_INT", "SET_ATTITUDE_TARGET",
    "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "FLIGHT_TERMINATION",
    "MAVLINK2", "MISSION_FENCE", "MISSION_RALLY",
))  # fmt: skip


def _args(msg: Any) -> Args:
    if msg.get_type() == "COMMAND_INT":
        p = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        return Args(msg.command, p, True, msg.frame)
    p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
    return Args(msg.command, p, False)


def handle_command(ctx: Context, link: Link, msg: Any) -> None:
    """Run one command and send its single COMMAND_ACK to the sender."""
    args = _args(msg)
    handler = HANDLERS.get(args.command)
    if handler is None:
        ack = Ack(UNSUPPORTED, f"Command {args.command} unsupported")
    elif not all(math.isfinite(v) for v in args.p[: 2 if args.command in _NAN_OK else 4]):
        ack = Ack(DENIED, f"Command {args.command}: parameters must be finite")
    else:
        ack = handler(ctx, link, args)
    if ack.result != ACCEPTED:
        link.rejected += ack.result == DENIED
    link.send(mavlink.MAVLink_command_ack_message(
        args.command, ack.result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))  # fmt: skip
    for reply in ack.then:
        link.send(reply)
    if ack.after is not None:
        ack.after()
    cmd = getattr(mavlink.enums["MAV_CMD"].get(args.command), "name", f"command {args.command}")
    res = getattr(mavlink.enums["MAV_RESULT"].get(ack.result), "name", str(ack.result))
    sender = f"{msg.get_srcSystem()}/{msg.get_srcComponent()}"
    res = res.removeprefix("MAV_RESULT_")
    sim = ctx.sim
    sim.recorder.event(sim.t, f"{cmd} from {sender} -> {res} {ack.text}".rstrip())
    if ack.result != ACCEPTED and ack.text:
        sim.notify(ack.text, Severity.WARNING)


def _arm(ctx: Context, link: Link, a: Args) -> Ack:
    if a.p[0] not in (0.0, 1.0):
        return Ack(DENIED, f"Arm: param1 must be 0 or 1, got {a.p[0]:g}")
    return ack_of(ctx.sim.arm(a.p[0] == 1.0), FAILED)


def _set_mode(ctx: Context, link: Link, a: Args) -> Ack:
    if not int(a.p[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return Ack(DENIED, "DO_SET_MODE: param1 must have CUSTOM_MODE_ENABLED (1)")
    if a.p[1] != int(a.p[1]):
        return Ack(DENIED, f"DO_SET_MODE: mode {a.p[1]:g} is not an integer")
    return ack_of(ctx.sim.set_mode(int(a.p[1])))


def _condition_yaw(ctx: Context, link: Link, a: Args) -> Ack:
    angle, rate, direction, relative = a.p[0], a.p[1], a.p[2], a.p[3]
    if not 0.0 <= angle <= 360.0 or rate < 0.0:
        return Ack(DENIED, "CONDITION_YAW: angle 0..360 deg, rate >= 0 deg/s")
    if direction not in (-1.0, 0.0, 1.0) or relative not in (0.0, 1.0):
        return Ack(DENIED, "CONDITION_YAW: direction -1/0/1, relative 0/1")
    sim = ctx.sim
    psi = float(sim.s[I_PSI])
    if relative:
        sign = -1.0 if direction < 0 else 1.0
        heading = psi + sign * math.radians(angle)
        direction = sign if angle > 0 else 0.0
    else:
        heading = math.radians(angle)
    turn = TurnRequest(heading=heading, rate=math.radians(rate), direction=int(direction))
    return ack_of(sim.turn(turn))


def _change_speed(ctx: Context, link: Link, a: Args) -> Ack:
    kind, speed, throttle = a.p[0], a.p[1], a.p[2]
    sim = ctx.sim
    if kind not in (0.0, 1.0):
        return Ack(DENIED, "DO_CHANGE_SPEED: only speed types 0/1 (air/ground)")
    if speed > 0.0:
        return ack_of(sim.set_speed(speed))
    if speed == -1.0 and -100.0 <= throttle <= 100.0 and throttle != -1.0:
        return ack_of(sim.set_rpm(throttle / 100.0 * sim.logic.limits.rpm_max))
    return Ack(DENIED, "DO_CHANGE_SPEED: param2 > 0 m/s, or -1 with param3 = throttle %")


def _message_interval(ctx: Context, link: Link, a: Args) -> Ack:
    msgid, interval = int(a.p[0]), a.p[1]
    if interval < -1.0:
        return Ack(DENIED, f"SET_MESSAGE_INTERVAL: interval {interval:g} us invalid")
    if not link.streams.set_interval(msgid, interval):
        return Ack(DENIED, _not_sent(ctx, link, msgid))
    return Ack(ACCEPTED)


def _get_interval(ctx: Context, link: Link, a: Args) -> Ack:
    msgid = int(a.p[0])
    reply = mavlink.MAVLink_message_interval_message(msgid, link.streams.interval_us(msgid))
    return Ack(ACCEPTED, then=(reply,))


def _autopilot_version(ctx: Context) -> Any:
    version = [ord(c) for c in "remus010"]
    uid2 = [0] * 18
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES, FLIGHT_SW_VERSION, 0x00010000, 0, 0, version, [0] * 8, [0] * 8,
        0, 0, ctx.ids.sysid, uid2,
    )  # fmt: skip


def _request_message(ctx: Context, link: Link, a: Args) -> Ack:
    msgid = int(a.p[0])
    if msgid == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
        reply = _autopilot_version(ctx)
    else:
        reply = ctx.message_now(msgid)
    if reply is None:  # ArduPilot: FAILED for a message it has no sender for
        return Ack(FAILED, _not_sent(ctx, link, msgid))
    return Ack(ACCEPTED, then=reply if isinstance(reply, tuple) else (reply,))


def _not_sent(ctx: Context, link: Link, msgid: int) -> str:
    """Why REQUEST_MESSAGE or SET_MESSAGE_INTERVAL gets nothing (at most 50 characters).

    A message the vehicle streams may have nothing to say now: the target echoes in MANUAL
    (the usual case: a setpoint sent before GUIDED), a range without bottom lock. One the
    vehicle never sends, or one not in the dialect, says so (what SET_MESSAGE_INTERVAL
    refuses).
    """
    cls = mavlink.mavlink_map.get(msgid)
    if cls is None:
        return f"No message {msgid} (not in the dialect)"
    if msgid in link.streams.available:  # what SET_MESSAGE_INTERVAL accepts
        return f"No {cls.msgname} now (in {ctx.sim.mode.name})"
    return f"No {cls.msgname} from this vehicle"


def _capabilities(ctx: Context, link: Link, a: Args) -> Ack:
    return Ack(ACCEPTED, then=(_autopilot_version(ctx),))


def _home(ctx: Context, link: Link, a: Args) -> Ack:
    return Ack(ACCEPTED, then=(ctx.message_now(mavlink.MAVLINK_MSG_ID_HOME_POSITION),))


def _land(ctx: Context, link: Link, a: Args) -> Ack:
    return ack_of(ctx.sim.surface(), FAILED)


def _loiter_unlimited(ctx: Context, link: Link, a: Args) -> Ack:
    """NAV_LOITER_UNLIM as a command: POSHOLD, as ArduSub (FAILED when the mode is refused)."""
    return ack_of(ctx.sim.set_mode(Mode.POSHOLD), FAILED)


def _fence_enable(ctx: Context, link: Link, a: Args) -> Ack:
    """DO_FENCE_ENABLE: p1 1 on, 0 off, 2 the floor off; p2 the FENCE_TYPE bits (0: all)."""
    mode, types = a.p[0], a.p[1]
    if mode not in (0.0, 1.0, 2.0) or not (0 <= types <= ALL_FENCES and types == int(types)):
        return Ack(DENIED, "DO_FENCE_ENABLE: param1 0, 1 or 2; param2 FENCE_TYPE bits (0 all)")
    fences = MIN_ALT if mode == 2.0 else int(types) or ALL_FENCES
    return ack_of(ctx.sim.enable_fence(mode == 1.0, fences))


def _terminate(ctx: Context, link: Link, a: Args) -> Ack:
    if a.p[0] > 0.5:
        ctx.sim.terminate()
    return Ack(ACCEPTED)


def _mission_start(ctx: Context, link: Link, a: Args) -> Ack:
    if a.p[0] != 0.0 or a.p[1] != 0.0:
        return Ack(DENIED, "MISSION_START: first/last item (param1/2) must be 0")
    return ack_of(ctx.sim.start_mission(), FAILED)


def _set_mission_current(ctx: Context, link: Link, a: Args) -> Ack:
    seq = a.p[0]
    if seq != int(seq) or seq < 0:
        return Ack(DENIED, f"DO_SET_MISSION_CURRENT: seq {seq:g} must be an integer >= 0")
    out = ctx.sim.set_mission_current(int(seq))
    return Ack(ACCEPTED) if out.ok else Ack(FAILED, f"DO_SET_MISSION_CURRENT: {out.text}")


def set_home(ctx: Context, link: Link, a: Args) -> Ack:
    """DO_SET_HOME: p1 = 1 (or lat = lon = 0) current position, else p5/p6; alt is the surface."""
    sim = ctx.sim
    lat, lon = a.p[4], a.p[5]
    if a.is_int:
        lat, lon = lat * 1e-7, lon * 1e-7
    if a.p[0] == 1.0 or (lat == 0.0 and lon == 0.0):
        here = Point(north=float(sim.s[I_X]), east=float(sim.s[I_Y]))
        g = geo_of(here, origin=sim.origin)
        lat, lon = g.lat_deg, g.lon_deg
    return ack_of(sim.set_home(lat, lon))


#: NaN in unused params is common for these.
_NAN_OK = frozenset({C.MAV_CMD_SET_MESSAGE_INTERVAL, C.MAV_CMD_REQUEST_MESSAGE,
                     C.MAV_CMD_DO_SET_HOME, C.MAV_CMD_DO_SET_MISSION_CURRENT,
                     C.MAV_CMD_DO_REPOSITION})  # fmt: skip
HANDLERS: dict[int, Handler] = {
    C.MAV_CMD_COMPONENT_ARM_DISARM: _arm,
    C.MAV_CMD_DO_SET_MODE: _set_mode,
    C.MAV_CMD_CONDITION_YAW: _condition_yaw,
    C.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    C.MAV_CMD_SET_MESSAGE_INTERVAL: _message_interval,
    C.MAV_CMD_GET_MESSAGE_INTERVAL: _get_interval,
    C.MAV_CMD_REQUEST_MESSAGE: _request_message,
    C.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _capabilities,
    C.MAV_CMD_GET_HOME_POSITION: _home,
    C.MAV_CMD_NAV_LAND: _land,
    C.MAV_CMD_NAV_LOITER_UNLIM: _loiter_unlimited,
    C.MAV_CMD_DO_FENCE_ENABLE: _fence_enable,
    C.MAV_CMD_DO_FLIGHTTERMINATION: _terminate,
    C.MAV_CMD_MISSION_START: _mission_start,
    C.MAV_CMD_DO_SET_MISSION_CURRENT: _set_mission_current,
    C.MAV_CMD_DO_SET_HOME: set_home,
    **maintenance.HANDLERS,
    **goto.HANDLERS,
}
