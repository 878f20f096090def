"""Commands with confirmation: COMMAND_LONG needs COMMAND_ACK ACCEPTED, requests get a reply.

``command_long`` re-sends with an incremented ``confirmation`` when no ACK arrives, within the
context's ``ack_timeout_s`` in all; a refusal raises CommandDenied with the vehicle's
STATUSTEXT when one came. ``request_message`` asks for one message with
MAV_CMD_REQUEST_MESSAGE and returns the copy that follows the ACK (the command protocol's
order), which is how confirmations work while simulated time is paused: nothing is streamed
then. Setpoint messages (never ACKed in MAVLink) live in :mod:`ground.setpoints`. Encodings
follow ArduSub (``docs/mavlink.md``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.errors import CommandDenied
from ground.link import Link, Subscription
from ground.telemetry import SubMode, mode_number
from ground.texts import char_field

ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
_REASON_GRACE_S = 0.3  # wall seconds to wait for a STATUSTEXT after a refusal
_TRIES = 3  # COMMAND_LONG attempts (confirmation 0, 1, 2) within the ACK timeout


@dataclass(frozen=True, slots=True, kw_only=True)
class Context:
    """What a command needs: the link, the vehicle's ids and the ACK timeout.

    ``ack_timeout_s`` (wall s) bounds each answer a command waits for: its COMMAND_ACK, and
    then the message that confirms it (a requested HEARTBEAT, a setpoint's echo).
    """

    link: Link
    target_system: int
    target_component: int
    ack_timeout_s: float

    def target(self) -> dict[str, int]:
        """The target_system / target_component fields of every message we send."""
        return {"target_system": self.target_system, "target_component": self.target_component}

    def is_vehicle(self, msg: Any) -> bool:
        """Whether ``msg`` came from the vehicle (before the tracker filters, at connect)."""
        return bool(msg.get_srcSystem() == self.target_system)


@dataclass(frozen=True, slots=True, kw_only=True)
class Confirmation:
    """What a setter knows once it returns: confirmed (and by which message) or not.

    ``by`` names the message that confirmed the command (``COMMAND_ACK``,
    ``POSITION_TARGET_GLOBAL_INT``, ``NAV_CONTROLLER_OUTPUT``, ...) or, when ``confirmed``
    is False, says why the vehicle could not confirm it (the setpoint was sent).
    """

    confirmed: bool
    by: str

    def __str__(self) -> str:
        return f"confirmed by {self.by}" if self.confirmed else f"sent, unconfirmed ({self.by})"


ACKED = Confirmation(confirmed=True, by="COMMAND_ACK")


def finite(value: float, what: str) -> float:
    """``value`` as a float; ValueError naming ``what`` if it is not finite."""
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return number


def _result_name(result: int) -> str:
    entry = ML.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry else str(result)


def _reason(sub: Subscription, grace_s: float) -> str | None:
    reason = None
    deadline = time.monotonic() + grace_s
    while (msg := sub.get(deadline - time.monotonic())) is not None:
        if msg.get_type() == "STATUSTEXT":
            reason = str(msg.text)
    return reason


@dataclass(frozen=True, slots=True)
class Position:
    """COMMAND_INT's position fields: lat/lon (degE7) and alt (m) in a MAV_FRAME."""

    frame: int
    x: int
    y: int
    z: float


def _send_command(
    ctx: Context, command: int, padded: Sequence[float], attempt: int, at: Position | None
) -> None:
    """One COMMAND_LONG (``confirmation`` = attempt), or COMMAND_INT when it has a position."""
    if at is None:
        ctx.link.send("command_long", **ctx.target(), command=command, confirmation=attempt,
                      **{f"param{i + 1}": p for i, p in enumerate(padded)})  # fmt: skip
        return
    ctx.link.send("command_int", **ctx.target(), frame=at.frame, command=command, current=0,
                  autocontinue=0, param1=padded[0], param2=padded[1], param3=padded[2],
                  param4=padded[3], x=at.x, y=at.y, z=at.z)  # fmt: skip


def _exchange(
    ctx: Context, sub: Subscription, command: int, params: Sequence[float],
    at: Position | None = None,
) -> tuple[Any | None, list[Any]]:  # fmt: skip
    """Send the command (retrying) and return its final ACK plus the other messages seen.

    COMMAND_LONG, or COMMAND_INT with ``at`` (its first four params, then the position).
    ``sub`` must deliver COMMAND_ACK; everything else it delivers before the ACK is returned
    in arrival order (STATUSTEXT reasons, an early copy of a requested message).
    """
    padded = [float(p) for p in params] + [0.0] * (7 - len(params))
    seen: list[Any] = []
    for attempt in range(_TRIES):
        _send_command(ctx, command, padded, attempt, at)
        deadline = time.monotonic() + ctx.ack_timeout_s / _TRIES
        while (left := deadline - time.monotonic()) > 0:
            msg = sub.get(left)
            if msg is None:
                break
            kind = msg.get_type()
            if kind != "COMMAND_ACK":
                seen.append(msg)
            elif msg.command == command and msg.result != ML.MAV_RESULT_IN_PROGRESS:
                return msg, seen
    return None, seen


def command_long(
    ctx: Context, command: int, params: Sequence[float], *, what: str, at: Position | None = None
) -> None:
    """Send COMMAND_LONG (COMMAND_INT with ``at``) and require COMMAND_ACK ACCEPTED.

    Raises:
        CommandDenied: the ACK result was not ACCEPTED, or no ACK came in three attempts.
    """
    with ctx.link.subscribe({"COMMAND_ACK", "STATUSTEXT"}) as sub:
        ack, seen = _exchange(ctx, sub, command, params, at)
        _require_accepted(ctx, sub, ack, seen, what=what)


def _require_accepted(
    ctx: Context, sub: Subscription, ack: Any | None, seen: list[Any], *, what: str
) -> None:
    if ack is None:
        raise CommandDenied(f"{what}: no COMMAND_ACK within {ctx.ack_timeout_s:g} s")
    if ack.result != ML.MAV_RESULT_ACCEPTED:
        texts = [str(m.text) for m in seen if m.get_type() == "STATUSTEXT"]
        reason = _reason(sub, _REASON_GRACE_S) or (texts[-1] if texts else None)
        raise CommandDenied(f"{what} refused ({_result_name(ack.result)})", reason=reason)


def request_message(ctx: Context, msgid: int) -> Any:
    """Ask for one message (MAV_CMD_REQUEST_MESSAGE) and return the copy sent after the ACK.

    The vehicle ACKs and then sends the message (remus-sitl and ArduPilot do), so the first
    one after the ACK is the answer, taken at the moment the request was handled; one that
    came before the ACK (streamed) is returned only if none follows.

    Raises:
        CommandDenied: refused (e.g. UNSUPPORTED), no ACK, or no message within the timeout.
    """
    name = ML.mavlink_map[msgid].msgname
    what = f"request {name}"
    with ctx.link.subscribe({"COMMAND_ACK", "STATUSTEXT", name}) as sub:
        ack, seen = _exchange(ctx, sub, ML.MAV_CMD_REQUEST_MESSAGE, (msgid,))
        _require_accepted(ctx, sub, ack, seen, what=what)
        deadline = time.monotonic() + ctx.ack_timeout_s
        while (left := deadline - time.monotonic()) > 0:
            msg = sub.get(left)
            if msg is not None and msg.get_type() == name and ctx.is_vehicle(msg):
                return msg
    early = [m for m in seen if m.get_type() == name and ctx.is_vehicle(m)]
    if early:
        return early[-1]
    raise CommandDenied(f"{what}: accepted but no {name} within {ctx.ack_timeout_s:g} s")


def param_name(msg: Any) -> str:
    """A PARAM_VALUE / PARAM_SET's parameter name (the 16-byte field, NULs stripped)."""
    return char_field(msg.param_id)


def read_param(ctx: Context, name: str, *, timeout_s: float) -> float | None:
    """Read one parameter by name (PARAM_REQUEST_READ); None if no PARAM_VALUE came in time."""

    def is_it(msg: Any) -> bool:
        return param_name(msg) == name and ctx.is_vehicle(msg)

    with ctx.link.subscribe({"PARAM_VALUE"}) as sub:
        ctx.link.send("param_request_read", **ctx.target(), param_id=name.encode(), param_index=-1)
        msg = sub.wait_for(is_it, timeout_s)
    return None if msg is None else float(msg.param_value)


def arm(ctx: Context, *, armed: bool, force: bool) -> None:
    """Arm or disarm (21196 is the force value both ArduPilot and the spec accept)."""
    magic = 21196.0 if force else 0.0
    command_long(
        ctx,
        ML.MAV_CMD_COMPONENT_ARM_DISARM,
        (1.0 if armed else 0.0, magic),
        what="arm" if armed else "disarm",
    )


def set_mode(ctx: Context, name: str) -> int:
    """Request an ArduSub mode by name with MAV_CMD_DO_SET_MODE; return its number."""
    number = mode_number(name)
    command_long(
        ctx,
        ML.MAV_CMD_DO_SET_MODE,
        (ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number),
        what=f"mode {SubMode(number).name}",
    )
    return number


def set_heading(ctx: Context, heading_deg: float) -> None:
    """Heading target: MAV_CMD_CONDITION_YAW, absolute, shortest direction, default rate."""
    heading = finite(heading_deg, "heading_deg") % 360.0
    command_long(
        ctx, ML.MAV_CMD_CONDITION_YAW, (heading, 0.0, 0.0, 0.0), what=f"heading {heading:g} deg"
    )


def set_speed(ctx: Context, speed_m_s: float) -> None:
    """Speed target: MAV_CMD_DO_CHANGE_SPEED, ground-speed type, throttle unchanged."""
    speed = finite(speed_m_s, "speed_m_s")
    command_long(
        ctx, ML.MAV_CMD_DO_CHANGE_SPEED, (1.0, speed, -1.0, 0.0), what=f"speed {speed:g} m/s"
    )


def set_rpm(ctx: Context, rpm: float, *, max_rpm: float) -> None:
    """Direct propeller command (rpm), the route the REMUS SITL documents.

    MAV_CMD_DO_CHANGE_SPEED with param2 = -1 (no speed change) and param3 = throttle % of
    ``max_rpm`` (negative = astern).
    """
    n = finite(rpm, "rpm")
    if not abs(n) <= max_rpm:
        raise ValueError(f"rpm {n:g} outside +-{max_rpm:g} (the vehicle's max_rpm)")
    throttle_pct = 100.0 * n / max_rpm
    if throttle_pct == -1.0:  # -1 means "no change" on the wire
        throttle_pct = -1.0001
    command_long(ctx, ML.MAV_CMD_DO_CHANGE_SPEED, (1.0, -1.0, throttle_pct, 0.0), what=f"rpm {n:g}")


def goto(
    ctx: Context, lat_deg: float, lon_deg: float, depth_m: float, *,
    speed_m_s: float | None = None, radius_m: float | None = None,
) -> None:  # fmt: skip
    """Guided goto: MAV_CMD_DO_REPOSITION as COMMAND_INT (what QGC's "go to location" sends).

    GUIDED only (no CHANGE_MODE flag); alt = -depth in the relative-altitude frame; param1
    the speed (-1: the one in force), param3 the loiter radius (0: the vehicle's default).
    """
    lat, lon = finite(lat_deg, "lat_deg"), finite(lon_deg, "lon_deg")
    depth = finite(depth_m, "depth_m")
    problem = goto_problem(depth_m=depth, lat_lon=(lat, lon), speed_m_s=speed_m_s,
                           radius_m=radius_m)  # fmt: skip
    if problem is not None:
        raise ValueError(f"goto: {problem}")
    speed = -1.0 if speed_m_s is None else float(speed_m_s)
    radius = 0.0 if radius_m is None else float(radius_m)
    at = Position(ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, round(lat * 1e7), round(lon * 1e7), -depth)
    command_long(ctx, ML.MAV_CMD_DO_REPOSITION, (speed, 0.0, radius, math.nan), at=at,
                 what=f"goto {lat:.7f}, {lon:.7f} at {depth:g} m")  # fmt: skip


def goto_problem(
    *, depth_m: float, lat_lon: tuple[float, float] | None = None,
    speed_m_s: float | None = None, radius_m: float | None = None,
) -> str | None:  # fmt: skip
    """What is wrong with a goto's values (finite numbers), or None: one rule for all callers."""
    if lat_lon is not None and not (abs(lat_lon[0]) <= 90.0 and abs(lat_lon[1]) <= 180.0):
        return f"lat/lon {lat_lon[0]:g}, {lat_lon[1]:g} outside +-90 / +-180 deg"
    if depth_m < 0.0:
        return f"depth_m must be >= 0 (positive down), got {depth_m:g}"
    if speed_m_s is not None and not (math.isfinite(speed_m_s) and speed_m_s > 0.0):
        return f"speed_m_s must be > 0, got {speed_m_s:g}"
    if radius_m is not None and not (math.isfinite(radius_m) and radius_m >= 0.0):
        return f"radius_m must be >= 0, got {radius_m:g}"
    return None
