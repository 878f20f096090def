"""Wire -> typed SI inputs: setpoints, MANUAL_CONTROL, RC override (the inbound MAVLink boundary).

Every unit and sign conversion of inbound setpoints lives here: degrees and centidegrees to
rad, mm to m, ``alt = -depth`` in the relative-altitude frames, ``z = +depth`` in LOCAL_NED,
the type-mask bits (ArduSub ``defines.h``: X/Y/Z_IGNORE bits 0-2, VX/VY/VZ 3-5, AX/AY/AZ 6-8,
FORCE 9, YAW_IGNORE 10, YAW_RATE_IGNORE 11; SET_ATTITUDE_TARGET: body-rate ignores bits 0-2,
THROTTLE_IGNORE 6, ATTITUDE_IGNORE 7). A field whose bit says "use" but that this AUV cannot
act on is reported in ``SetpointInput.ignored`` so the caller can say so in a STATUSTEXT.
"""

from __future__ import annotations

import math
from typing import Any

from sitl.geo import GeoPoint, Home, ned_of
from sitl.vehicle.inputs import GoalFrame, ManualInput, SetpointInput
from sitl.vehicle.rc import N_CHANNELS as N_RC_CHANNELS
from sitl.vehicle.rc import PWM_VALID

INT16_MAX, UINT16_MAX = 32767, 65535
X_IGNORE, Y_IGNORE, Z_IGNORE = 1, 2, 4
VX_IGNORE, VY_IGNORE, VZ_IGNORE = 8, 16, 32
ACC_IGNORE = 64 | 128 | 256
YAW_IGNORE, YAW_RATE_IGNORE = 1024, 2048
ATT_BODY_YAW_RATE_IGNORE, ATT_THROTTLE_IGNORE, ATT_ATTITUDE_IGNORE = 4, 64, 128

FRAME_GLOBAL, FRAME_LOCAL_NED, FRAME_GLOBAL_RELATIVE_ALT = 0, 1, 3
FRAME_LOCAL_OFFSET_NED, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT = 7, 5, 6
FRAME_BODY_NED, FRAME_BODY_OFFSET_NED, FRAME_GLOBAL_TERRAIN_ALT = 8, 9, 10
FRAME_GLOBAL_TERRAIN_ALT_INT, FRAME_BODY_FRD = 11, 12
_RELATIVE_ALT = (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT)
_ABSOLUTE_ALT = (FRAME_GLOBAL, FRAME_GLOBAL_INT)
_LOCAL = (FRAME_LOCAL_NED, FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED, FRAME_BODY_OFFSET_NED,
          FRAME_BODY_FRD)  # fmt: skip
_BODY = (FRAME_BODY_NED, FRAME_BODY_OFFSET_NED, FRAME_BODY_FRD)
_GOAL_FRAME: dict[int, GoalFrame] = {FRAME_LOCAL_NED: "ned", FRAME_LOCAL_OFFSET_NED: "offset",
                                     FRAME_BODY_NED: "body", FRAME_BODY_OFFSET_NED: "body",
                                     FRAME_BODY_FRD: "body"}  # fmt: skip
DEG_E7 = 1e-7


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _yaw_fields(msg: Any, notes: list[str]) -> dict[str, float]:
    """Heading (yaw) and yaw-rate fields of a SET_POSITION_TARGET_* message."""
    out: dict[str, float] = {}
    mask = msg.type_mask
    if not mask & YAW_IGNORE:
        if _finite(msg.yaw):
            out["heading"] = float(msg.yaw)
        else:
            notes.append("yaw is not finite")
    if not mask & YAW_RATE_IGNORE:
        if _finite(msg.yaw_rate):
            out["yaw_rate"] = float(msg.yaw_rate)
        else:
            notes.append("yaw_rate is not finite")
    return out


def _pair_used(mask: int, pair: tuple[int, int], kind: str, names: str, notes: list[str]) -> bool:
    """Whether both ignore bits of a horizontal pair say "use"; one alone is noted.

    A point or a velocity needs both axes: ``kind`` ("position") names what is ignored then,
    ``names`` the pair's bits.
    """
    first, second = (bool(mask & bit) for bit in pair)
    if first != second:
        notes.append(f"{kind} ignored: type_mask 0x{mask:04X} has only one of {names} set")
    return not first and not second


def _xy_used(mask: int, notes: list[str]) -> bool:
    """Whether the X and Y bits both say "use" (one alone is noted: a goal needs both)."""
    return _pair_used(mask, (X_IGNORE, Y_IGNORE), "position", "X_IGNORE and Y_IGNORE (bits 0, 1)",
                      notes)  # fmt: skip


def _ned_velocity(msg: Any, notes: list[str]) -> dict[str, Any]:
    """The NED velocity of a SET_POSITION_TARGET_* (vx, vy m/s) as ``velocity``; vz noted."""
    mask, out = msg.type_mask, {}
    if _pair_used(mask, (VX_IGNORE, VY_IGNORE), "velocity", "VX_IGNORE and VY_IGNORE (bits 3, 4)",
                  notes):  # fmt: skip
        if _finite(msg.vx, msg.vy):
            out["velocity"] = (float(msg.vx), float(msg.vy))
        else:
            notes.append("vx/vy is not finite")
    if not mask & VZ_IGNORE and msg.vz != 0.0:
        notes.append("vz ignored (set a depth instead)")
    return out


def global_int_setpoint(msg: Any, home_alt_m: float, *, origin: Home | GeoPoint) -> SetpointInput:
    """SET_POSITION_TARGET_GLOBAL_INT (86): lat/lon goal, depth, NED velocity, yaw, yaw rate.

    Depth is -alt in the relative frames, home alt - alt in the absolute ones.

    Args:
        msg: The decoded pymavlink message.
        home_alt_m: AMSL altitude of home = the water surface (m), for absolute frames.
        origin: The NED origin a lat/lon goal is projected about.

    Returns:
        The typed setpoint.
    """
    notes: list[str] = []
    fields: dict[str, Any] = {}
    mask, frame = msg.type_mask, msg.coordinate_frame
    if mask & Z_IGNORE:
        if mask & (VX_IGNORE | VY_IGNORE):  # not a velocity: was a depth meant (0x0DFE)?
            notes.append(f"depth ignored: type_mask 0x{mask:04X} has Z_IGNORE (bit 2) set "
                         "(depth only is 0x0DFB)")  # fmt: skip
    elif not _finite(msg.alt):
        notes.append("alt is not finite")
    elif frame in _RELATIVE_ALT:
        fields["depth"] = -float(msg.alt)
    elif frame in _ABSOLUTE_ALT:
        fields["depth"] = home_alt_m - float(msg.alt)
    else:
        notes.append(f"depth ignored: frame {frame} not supported (use 6, GLOBAL_RELATIVE_ALT_INT)")
    if _xy_used(mask, notes) and (msg.lat_int, msg.lon_int) != (0, 0):
        lat, lon = msg.lat_int * DEG_E7, msg.lon_int * DEG_E7
        if abs(lat) <= 90.0 and abs(lon) <= 180.0:
            p = ned_of(lat, lon, origin=origin)
            fields["goal"] = (p.north, p.east)
        else:
            notes.append(f"bad location {lat:.7f}, {lon:.7f}")
    fields.update(_ned_velocity(msg, notes))
    fields.update(_yaw_fields(msg, notes))
    return SetpointInput(source="GLOBAL_INT target", ignored=tuple(notes), **fields)


def local_ned_setpoint(msg: Any) -> SetpointInput:
    """SET_POSITION_TARGET_LOCAL_NED (84): x/y goal, z = depth, velocity, yaw, yaw_rate.

    The velocity is NED (vx, vy: ``velocity``) in the LOCAL frames; in the BODY frames only
    vx, as the speed.
    """
    notes: list[str] = []
    fields: dict[str, Any] = {}
    mask, frame = msg.type_mask, msg.coordinate_frame
    if frame not in _LOCAL:
        return SetpointInput(
            source="LOCAL_NED target",
            ignored=(f"frame {frame} not supported (use 1, LOCAL_NED)",),
        )
    # ArduSub measures every frame but LOCAL_NED from the vehicle (BODY_NED too, unlike
    # MAVLink's definition of it: MAVProxy's "guided forward" relies on that).
    offset = frame != FRAME_LOCAL_NED
    if mask & Z_IGNORE:
        pass
    elif not _finite(msg.z):
        notes.append("z is not finite")
    else:
        fields["depth"], fields["depth_is_offset"] = float(msg.z), offset
    if _xy_used(mask, notes) and (msg.x, msg.y) != (0.0, 0.0):
        if _finite(msg.x, msg.y):
            fields["goal"], fields["goal_frame"] = (float(msg.x), float(msg.y)), _GOAL_FRAME[frame]
        else:
            notes.append("x/y is not finite")
    if frame not in _BODY:
        fields.update(_ned_velocity(msg, notes))
    elif not mask & VX_IGNORE and _finite(msg.vx):
        fields["speed"] = float(msg.vx)
    elif (mask & (VX_IGNORE | VY_IGNORE | VZ_IGNORE)) != (VX_IGNORE | VY_IGNORE | VZ_IGNORE):
        notes.append("velocity ignored (in a body frame only vx = speed is used)")
    fields.update(_yaw_fields(msg, notes))
    if "heading" in fields and frame == FRAME_BODY_OFFSET_NED:
        fields["heading_is_offset"] = True
    return SetpointInput(source="LOCAL_NED target", ignored=tuple(notes), **fields)


def attitude_setpoint(msg: Any) -> SetpointInput:
    """SET_ATTITUDE_TARGET (82): pitch from the quaternion, plus heading or yaw rate.

    Heading comes from the quaternion's yaw, or the body yaw rate is used instead when
    BODY_YAW_RATE_IGNORE (bit 2) is clear. Roll and thrust are unused.
    """
    notes: list[str] = []
    mask = msg.type_mask
    if mask & ATT_ATTITUDE_IGNORE:
        return SetpointInput(source="ATTITUDE target", ignored=("ATTITUDE_IGNORE set",))
    w, x, y, z = (float(v) for v in msg.q)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not (_finite(norm) and norm > 1e-6):
        return SetpointInput(source="ATTITUDE target", ignored=("quaternion invalid",))
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    if abs(roll) > math.radians(1.0):
        notes.append("roll ignored (no roll control)")
    fields: dict[str, Any] = {"pitch": pitch}
    if not mask & ATT_BODY_YAW_RATE_IGNORE and _finite(msg.body_yaw_rate):
        fields["yaw_rate"] = float(msg.body_yaw_rate)
    else:
        fields["heading"] = yaw
    return SetpointInput(source="ATTITUDE target", ignored=tuple(notes), **fields)


def manual_control(msg: Any) -> ManualInput | None:
    """MANUAL_CONTROL (69) axes to [-1, 1] and its 32 buttons; None if an axis is out of range.

    x, y, r are -1000..1000, z is ArduSub's 0..1000 throttle (500 neutral); INT16_MAX marks an
    unused axis (neutral). The pitch (s) and roll (t) extension axes count only when their
    ``enabled_extensions`` bits (0 and 1) are set.
    """
    x, y, z, r = (0 if v == INT16_MAX else v for v in (msg.x, msg.y, msg.z, msg.r))
    z = 500 if msg.z == INT16_MAX else z
    ext = getattr(msg, "enabled_extensions", 0)
    pitch = getattr(msg, "s", 0) if ext & 1 else 0
    roll = getattr(msg, "t", 0) if ext & 2 else 0
    axes = (x, y, r, pitch, roll)
    if not (all(-1000 <= v <= 1000 for v in axes) and 0 <= z <= 1000):
        return None
    buttons = (msg.buttons & 0xFFFF) | ((getattr(msg, "buttons2", 0) & 0xFFFF) << 16)
    return ManualInput(forward=x / 1000.0, vertical=(z - 500) / 500.0, yaw=r / 1000.0,
                       lateral=y / 1000.0, pitch=pitch / 1000.0, roll=roll / 1000.0,
                       buttons=buttons)  # fmt: skip


def rc_channels_override(msg: Any) -> tuple[tuple[int | None, ...], tuple[str, ...]]:
    """RC_CHANNELS_OVERRIDE (70) per the MAVLink spec, as ArduPilot applies it.

    Channels 1-8: UINT16_MAX leaves the channel alone, 0 releases its override. Channels
    9-18: 0 or UINT16_MAX leave it alone, UINT16_MAX - 1 releases it. A PWM outside
    800..2200 us is left alone and reported.

    Returns:
        Per channel (1 first): None (leave), 0 (release) or the PWM (us); and the notes.
    """
    out: list[int | None] = []
    notes: list[str] = []
    for i in range(N_RC_CHANNELS):
        v = int(getattr(msg, f"chan{i + 1}_raw", 0))
        if i < 8:
            value = None if v == UINT16_MAX else v
        else:
            value = None if v in (0, UINT16_MAX) else (0 if v == UINT16_MAX - 1 else v)
        if value and not PWM_VALID[0] <= value <= PWM_VALID[1]:
            notes.append(f"chan{i + 1} {value} us outside {PWM_VALID[0]}..{PWM_VALID[1]}")
            value = None
        out.append(value)
    return tuple(out), tuple(notes)
