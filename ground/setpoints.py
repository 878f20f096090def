"""Setpoint messages (depth, yaw rate, pitch) and how each is confirmed.

MAVLink never ACKs setpoints, so confirmation depends on the vehicle
(:mod:`ground.identity`):

* **echoes** (remus-sitl): send, then ask for the echo of the accepted target with
  MAV_CMD_REQUEST_MESSAGE (POSITION_TARGET_GLOBAL_INT for depth, POSITION_TARGET_LOCAL_NED for
  yaw rate, ATTITUDE_TARGET for pitch). Asking works while simulated time is paused, when
  nothing is streamed. A different target is a refusal (CommandDenied, with the vehicle's
  STATUSTEXT reason when one came).
* **does not echo** (ArduSub): a mode in which ArduSub ignores the message is refused at once;
  otherwise the setpoint is re-sent until NAV_CONTROLLER_OUTPUT shows it (depth from
  ``alt_error``, pitch from ``nav_pitch``) or the ACK timeout ends, and then returned as
  "sent, unconfirmed". Nothing ArduSub sends shows a yaw-rate target, so that one returns
  "sent, unconfirmed" at once.
* **unknown**: re-sent until a streamed echo or NAV_CONTROLLER_OUTPUT confirms it; no echo at
  all within the ACK timeout means the vehicle does not echo (the caller remembers that).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.commands import Confirmation, Context, finite, request_message
from ground.errors import CommandDenied
from ground.identity import Kind
from ground.telemetry import Telemetry, quaternion_pitch_deg

ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
_RESEND_S = 0.5  # wall seconds between re-sends while waiting for evidence
DEPTH_MASK = 0x0DFB  # SET_POSITION_TARGET_GLOBAL_INT: only z used (ArduSub "depth only")
YAW_RATE_MASK = 0x05FF  # SET_POSITION_TARGET_LOCAL_NED: pos/vel/acc/yaw ignored, yaw_rate used
ATTITUDE_MASK = 0x07  # SET_ATTITUDE_TARGET: body rates ignored, attitude + thrust used
ECHO_DEPTH_TOL_M = 0.01
ECHO_RATE_TOL_RAD_S = 1e-3
ECHO_PITCH_TOL_DEG = 0.05
ATTITUDE_IGNORE = 0x80  # ATTITUDE_TARGET type_mask: the quaternion is not a target
#: NAV_CONTROLLER_OUTPUT evidence: depth - alt_error is the depth target (m); GLOBAL_POSITION_INT
#: and NAV_CONTROLLER_OUTPUT are sampled at different instants, hence the band.
EVIDENCE_DEPTH_TOL_M = 0.25
#: NAV_CONTROLLER_OUTPUT evidence: nav_pitch is ArduSub's attitude target (deg).
EVIDENCE_PITCH_TOL_DEG = 0.5


@dataclass(frozen=True, slots=True, kw_only=True)
class Setpoint:
    """One setpoint message and the ways it can be confirmed.

    Attributes:
        name: what is set (``depth``, ``yaw rate``, ``pitch``).
        what: e.g. ``depth 5 m`` (for messages).
        send: sends the message once.
        echo: the echo's message name; ``echo_id`` its id.
        matches: whether an echo carries this setpoint.
        evidence: whether telemetry (NAV_CONTROLLER_OUTPUT) shows it; None if nothing can.
        ardusub_modes: the ArduSub modes that act on this message.
    """

    name: str
    what: str
    send: Callable[[], None]
    echo: str
    echo_id: int
    matches: Callable[[Any], bool]
    evidence: Callable[[Telemetry], bool] | None
    ardusub_modes: frozenset[str]


def depth(ctx: Context, depth_m: float) -> Setpoint:
    """Depth target: GLOBAL_RELATIVE_ALT_INT frame, alt = -depth, type mask 0xDFB."""
    target = finite(depth_m, "depth_m")

    def send() -> None:
        zeros = dict.fromkeys(("lat_int", "lon_int", "vx", "vy", "vz", "afx", "afy", "afz"), 0)
        ctx.link.send("set_position_target_global_int", time_boot_ms=0, **ctx.target(),
                      coordinate_frame=ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                      type_mask=DEPTH_MASK, alt=-target, yaw=0, yaw_rate=0, **zeros)  # fmt: skip

    def shown(t: Telemetry) -> bool:
        if t.depth_m is None or t.alt_error_m is None:
            return False
        return abs(t.depth_m - t.alt_error_m - target) <= EVIDENCE_DEPTH_TOL_M

    return Setpoint(
        name="depth", what=f"depth {target:g} m", send=send, echo="POSITION_TARGET_GLOBAL_INT",
        echo_id=ML.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT,
        matches=lambda m: not m.type_mask & 0x4 and abs(-m.alt - target) <= ECHO_DEPTH_TOL_M,
        evidence=shown, ardusub_modes=frozenset({"GUIDED", "ALT_HOLD", "AUTO"}),
    )  # fmt: skip


def yaw_rate(ctx: Context, yaw_rate_deg_s: float) -> Setpoint:
    """Yaw-rate target: SET_POSITION_TARGET_LOCAL_NED with YAW_IGNORE set and yaw_rate used."""
    rate = math.radians(finite(yaw_rate_deg_s, "yaw_rate_deg_s"))

    def send() -> None:
        zeros = dict.fromkeys(("x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz", "yaw"), 0)
        ctx.link.send("set_position_target_local_ned", time_boot_ms=0, **ctx.target(),
                      coordinate_frame=ML.MAV_FRAME_LOCAL_NED, type_mask=YAW_RATE_MASK,
                      yaw_rate=rate, **zeros)  # fmt: skip

    return Setpoint(
        name="yaw rate", what=f"yaw rate {yaw_rate_deg_s:g} deg/s", send=send,
        echo="POSITION_TARGET_LOCAL_NED",
        echo_id=ML.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
        matches=lambda m: not m.type_mask & 0x800 and abs(m.yaw_rate - rate) <= ECHO_RATE_TOL_RAD_S,
        evidence=None, ardusub_modes=frozenset({"GUIDED", "AUTO"}),
    )  # fmt: skip


def quaternion_from_euler_deg(roll_deg: float, pitch_deg: float, yaw_deg: float) -> list[float]:
    """Return the zyx-Euler quaternion [w, x, y, z] (NED to body) for angles in degrees."""
    r, p, y = (math.radians(a) / 2.0 for a in (roll_deg, pitch_deg, yaw_deg))
    cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def pitch(ctx: Context, pitch_deg: float, *, yaw_deg: float) -> Setpoint:
    """Pitch target: SET_ATTITUDE_TARGET, level roll, yaw as given, thrust 0.5 (= hold).

    The echo must carry the accepted pitch within ECHO_PITCH_TOL_DEG (the vehicle echoes
    accepted setpoints, not its smoothed reference).

    Args:
        ctx: the command context.
        pitch_deg: pitch setpoint (deg, nose up +).
        yaw_deg: heading to put in the quaternion (deg), normally the current heading target.
    """
    target = finite(pitch_deg, "pitch_deg")
    q = quaternion_from_euler_deg(0.0, target, yaw_deg)

    def send() -> None:
        ctx.link.send("set_attitude_target", time_boot_ms=0, **ctx.target(),
                      type_mask=ATTITUDE_MASK, q=q, body_roll_rate=0, body_pitch_rate=0,
                      body_yaw_rate=0, thrust=0.5)  # fmt: skip

    def accepted(msg: Any) -> bool:
        if msg.type_mask & ATTITUDE_IGNORE:
            return False
        return abs(quaternion_pitch_deg(msg.q) - target) <= ECHO_PITCH_TOL_DEG

    def shown(t: Telemetry) -> bool:
        nav = t.nav_pitch_deg
        return nav is not None and abs(nav - target) <= EVIDENCE_PITCH_TOL_DEG

    return Setpoint(
        name="pitch", what=f"pitch {target:g} deg", send=send, echo="ATTITUDE_TARGET",
        echo_id=ML.MAVLINK_MSG_ID_ATTITUDE_TARGET, matches=accepted, evidence=shown,
        ardusub_modes=frozenset({"GUIDED", "AUTO"}),
    )  # fmt: skip


def _texts(sub: Any) -> str | None:
    reason = None
    while (msg := sub.get(0.0)) is not None:
        reason = str(msg.text)
    return reason


def confirm_by_request(ctx: Context, sp: Setpoint) -> Confirmation:
    """Send, then ask for the echo; re-send (at most 3 times) while it shows another target.

    Raises:
        CommandDenied: the echo never carried the setpoint (with the vehicle's reason).
    """
    reason: str | None = None
    with ctx.link.subscribe({"STATUSTEXT"}) as texts:
        for _ in range(3):
            sp.send()
            try:
                echo = request_message(ctx, sp.echo_id)
            except CommandDenied as exc:  # e.g. no target to echo in MANUAL
                echo, reason = None, _texts(texts) or reason or str(exc)
            else:
                reason = _texts(texts) or reason
            if echo is not None and sp.matches(echo):
                return Confirmation(confirmed=True, by=sp.echo)
            if reason is not None:
                break  # the vehicle said why: sending again will not change its mind
    raise CommandDenied(f"{sp.what}: not confirmed by {sp.echo}", reason=reason)


def confirm_by_watching(
    ctx: Context, sp: Setpoint, *, live: Callable[[], Telemetry], echoes: bool | None
) -> tuple[Confirmation, bool]:
    """Re-send until a streamed echo or NAV_CONTROLLER_OUTPUT evidence shows the setpoint.

    Args:
        ctx: the command context (``ack_timeout_s`` bounds the whole wait).
        sp: the setpoint.
        live: the latest telemetry (NAV_CONTROLLER_OUTPUT already folded in).
        echoes: False for a vehicle known not to echo (then its STATUSTEXTs are not taken as
            refusals), None if unknown.

    Returns:
        The confirmation, and whether any echo message arrived (the vehicle echoes).

    Raises:
        CommandDenied: an echo arrived but never with this setpoint, or (unknown vehicle)
            the vehicle explained a refusal in a STATUSTEXT.
    """
    reason, echoed = None, False
    with ctx.link.subscribe({sp.echo, "STATUSTEXT", "NAV_CONTROLLER_OUTPUT"}) as sub:
        deadline, next_send = time.monotonic() + ctx.ack_timeout_s, 0.0
        while (now := time.monotonic()) < deadline:
            if now >= next_send:
                sp.send()
                next_send = now + _RESEND_S
            msg: Any = sub.get(min(next_send, deadline) - now)
            kind = msg.get_type() if msg is not None else ""
            if kind == "STATUSTEXT":
                reason = str(msg.text)
            elif kind == sp.echo:
                echoed = True
                if sp.matches(msg):
                    return Confirmation(confirmed=True, by=sp.echo), True
            elif kind and sp.evidence is not None and sp.evidence(live()):
                return Confirmation(confirmed=True, by="NAV_CONTROLLER_OUTPUT"), echoed
    if echoed or (reason is not None and echoes is None):
        raise CommandDenied(
            f"{sp.what}: not confirmed by {sp.echo} within {ctx.ack_timeout_s:g} s", reason=reason
        )
    said = f"; it said: {reason}" if reason else ""
    shown = "NAV_CONTROLLER_OUTPUT did not show it" if sp.evidence else "nothing shows it"
    why = f"no {sp.echo} echo and {shown} within {ctx.ack_timeout_s:g} s{said}"
    return Confirmation(confirmed=False, by=why), False


def confirm_without_echo(
    ctx: Context, sp: Setpoint, *, live: Callable[[], Telemetry], kind: Kind
) -> Confirmation:
    """A vehicle that never echoes: ArduSub refuses in modes it ignores ``sp`` in; send, watch.

    Raises:
        CommandDenied: an ArduSub vehicle is in a mode in which it ignores this message.
    """
    mode = live().mode
    if kind is Kind.ARDUSUB and mode not in sp.ardusub_modes:
        modes = " or ".join(sorted(sp.ardusub_modes))
        raise CommandDenied(f"{sp.what}: ArduSub ignores it in {mode} ({modes} only)")
    if sp.evidence is None:
        sp.send()
        return Confirmation(confirmed=False, by=f"{kind.value} reports no {sp.name} target")
    return confirm_by_watching(ctx, sp, live=live, echoes=False)[0]
