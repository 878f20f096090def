"""Mission items at the MAVLink boundary: wire form, validation, and conversion to SI items.

``WireItem`` is a mission item exactly as it travels in MISSION_ITEM_INT (lat/lon in 1e-7 deg for
global frames). The protocol stores wire items (so a download returns what was uploaded) and
``to_mission`` converts them into the typed SI items of ``autopilot.mission_executor``.

Supported mission items (mission_type 0):

| command | use | frames |
|---|---|---|
| NAV_WAYPOINT 16 | waypoint at depth = -z; param2 acceptance radius m (0 = default) | 0, 3, 5, 6 |
| NAV_LOITER_UNLIM 17 | circle for ever: param3 radius m (< 0 CCW, 0 dflt) | 0, 3, 5, 6 |
| NAV_LOITER_TURNS 18 | circle: param1 turns > 0, param3 radius as above | 0, 3, 5, 6 |
| NAV_LOITER_TIME 19 | circle: param1 s >= 0 on the circle, param3 radius as above | 0, 3, 5, 6 |
| NAV_RETURN_TO_LAUNCH 20 | to home at the depth held (the mission's end surfaces) | any |
| NAV_LAND 21 | surface where the vehicle is, holding heading (location ignored) | any |
| NAV_SPLINE_WAYPOINT 82 | a waypoint (default radius), flown as a straight leg | 0, 3, 5, 6 |
| NAV_GUIDED_ENABLE 92 | param1 > 0: an external controller steers until a limit; 0: done | any |
| NAV_DELAY 93 | param1 s >= 0 circling where the delay starts (-1, a time of day: refused) | any |
| CONDITION_DELAY 112 | param1 s >= 0: the items up to the next nav item wait that long | any |
| CONDITION_DISTANCE 114 | param1 m >= 0: they wait until the next target is that near | any |
| CONDITION_YAW 115 | param1 heading deg, param3 direction -1/0/1, param4 1 = relative | any |
| DO_JUMP 177 | param1 item to go on at (not itself), param2 times (-1 = for ever) | any |
| DO_CHANGE_SPEED 178 | param2 speed m/s through water (-1 = no change, -2 = cruise) | any |
| DO_SET_HOME 179 | param1 1 = where the vehicle is, 0 = at x/y (none: here) | x/y: 0, 3, 5, 6 |
| DO_GUIDED_LIMITS 222 | param1 s, param2/3 alt min/max m (<= 0: -depth), param4 m; 0 = none | any |

Depth: relative frames (3, 6) give depth = -z; absolute frames (0, 5) give depth = home alt - z.
NaN in a parameter an item uses is rejected (MAV_MISSION_INVALID_PARAMn); NaN in a parameter it
ignores (e.g. NAV_WAYPOINT param4 yaw, sent as NaN by MAVSDK) means "unset", as MAVLink allows.
Fence items (type 1: MAV_CMD_NAV_FENCE_* 5000-5004) are stored and returned, and ``to_fence``
makes the zones of the geofence of them (``sitl.vehicle.fence``; the return point, 5000, is
not used); rally items (type 2: NAV_RALLY_POINT 5100) are stored and returned, never flown.
Positions use the flat-earth projection of ``sitl.geo``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.guidance import Point
from autopilot.mission_executor import (
    ChangeHeading,
    ChangeSpeed,
    Condition,
    Delay,
    GuidedEnable,
    GuidedLimits,
    Jump,
    Loiter,
    MissionItem,
    ReturnHome,
    SetHome,
    Surface,
    Waypoint,
)
from sitl.geo import GeoPoint, Home, ned_of
from sitl.vehicle.fence import Zone

SURFACE_TOLERANCE_M = 0.05  # depth may be this far above the surface (rounding of z = 0)
MIN_LOITER_RADIUS_M = 8.0  # REMUS turning circle at the rudder limit is about 7 m
GLOBAL_FRAMES = frozenset({0, 3, 5, 6})
RELATIVE_FRAMES = frozenset({3, 6})
FENCE_COMMANDS = frozenset(range(5000, 5005))
RALLY_COMMANDS = frozenset({5100})
_C = mavlink
#: Commands whose location is a place to go (a global frame, a position and a depth).
NAV_COMMANDS = frozenset({_C.MAV_CMD_NAV_WAYPOINT, _C.MAV_CMD_NAV_LOITER_UNLIM,
                          _C.MAV_CMD_NAV_LOITER_TURNS, _C.MAV_CMD_NAV_LOITER_TIME,
                          _C.MAV_CMD_NAV_SPLINE_WAYPOINT})  # fmt: skip
LOITER_COMMANDS = frozenset({_C.MAV_CMD_NAV_LOITER_UNLIM, _C.MAV_CMD_NAV_LOITER_TURNS,
                             _C.MAV_CMD_NAV_LOITER_TIME})  # fmt: skip
MISSION_COMMANDS = NAV_COMMANDS | {
    _C.MAV_CMD_NAV_RETURN_TO_LAUNCH, _C.MAV_CMD_NAV_LAND, _C.MAV_CMD_NAV_DELAY,
    _C.MAV_CMD_CONDITION_DELAY, _C.MAV_CMD_CONDITION_DISTANCE, _C.MAV_CMD_CONDITION_YAW,
    _C.MAV_CMD_DO_JUMP, _C.MAV_CMD_DO_CHANGE_SPEED, _C.MAV_CMD_DO_SET_HOME,
    _C.MAV_CMD_NAV_GUIDED_ENABLE, _C.MAV_CMD_DO_GUIDED_LIMITS,
}  # fmt: skip


class ItemError(ValueError):
    """A mission item is rejected: ``result`` is the MAV_MISSION_RESULT, ``str()`` the reason."""

    def __init__(self, result: int, reason: str) -> None:
        super().__init__(reason)
        self.result = result


@dataclass(frozen=True, slots=True, kw_only=True)
class WireItem:
    """A mission item in MISSION_ITEM_INT form (x, y: 1e-7 deg in global frames)."""

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = 0

    @classmethod
    def from_message(cls, msg: mavlink.MAVLink_message) -> WireItem:
        """Build from MISSION_ITEM_INT or legacy MISSION_ITEM (float lat/lon in deg).

        Raises:
            ItemError: Non-finite or out-of-range x/y in a legacy item.
        """
        x, y = msg.x, msg.y
        if msg.get_type() == "MISSION_ITEM":
            x = _float_to_wire(msg.x, msg.frame, mavlink.MAV_MISSION_INVALID_PARAM5_X)
            y = _float_to_wire(msg.y, msg.frame, mavlink.MAV_MISSION_INVALID_PARAM6_Y)
        fields = {name: getattr(msg, name) for name in _COPIED}
        fields["mission_type"] = getattr(msg, "mission_type", 0)  # absent in MAVLink 1 classes
        return cls(x=int(x), y=int(y), **fields)

    def to_int_message(self, target: tuple[int, int]) -> mavlink.MAVLink_mission_item_int_message:
        """MISSION_ITEM_INT addressed to ``target`` = (sysid, compid)."""
        return mavlink.MAVLink_mission_item_int_message(
            *target, *self._head(), self.x, self.y, self.z, self.mission_type
        )

    def to_float_message(self, target: tuple[int, int]) -> mavlink.MAVLink_mission_item_message:
        """Legacy MISSION_ITEM (lat/lon in deg) addressed to ``target`` = (sysid, compid)."""
        scale = 1e-7 if self.frame in GLOBAL_FRAMES else 1.0
        return mavlink.MAVLink_mission_item_message(
            *target, *self._head(), self.x * scale, self.y * scale, self.z, self.mission_type
        )

    def _head(self) -> tuple[float, ...]:
        return (self.seq, self.frame, self.command, self.current, self.autocontinue,
                self.param1, self.param2, self.param3, self.param4)  # fmt: skip


_COPIED = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3",
           "param4", "z")  # fmt: skip


def _float_to_wire(value: float, frame: int, result: int) -> int:
    """Legacy float x/y to the INT form; in non-global frames x/y are unused and rounded."""
    limit = 180.0 if frame in GLOBAL_FRAMES else 2.0e9
    if not math.isfinite(value) or abs(value) > limit:
        raise ItemError(result, f"non-finite or out-of-range coordinate {value}")
    return round(value * 1e7) if frame in GLOBAL_FRAMES else round(value)


def home_item(home: Home | GeoPoint) -> WireItem:
    """Mission item 0 as the vehicle reports it: NAV_WAYPOINT at home, frame 0 GLOBAL (AMSL).

    Frame 0 (MAV_FRAME_GLOBAL), as ArduPilot reports home, also in MISSION_ITEM_INT.
    """
    return WireItem(
        seq=0, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_WAYPOINT,
        x=round(home.lat_deg * 1e7), y=round(home.lon_deg * 1e7), z=home.alt_m,
    )  # fmt: skip


def command_name(command: int) -> str:
    """``MAV_CMD_...`` name of a command id, or ``"command <id>"`` when unknown."""
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"command {command}"


def validate(
    item: WireItem, *, max_depth_m: float, max_speed_m_s: float, home_alt_m: float,
    count: int | None = None,
) -> None:  # fmt: skip
    """Check one uploaded item (the protocol skips item 0 of a mission, which is home).

    ``count``: the items of the mission being uploaded (a DO_JUMP's target must be one).

    Raises:
        ItemError: With the MAV_MISSION_RESULT and a reason naming the item.
    """
    label = _label(item)
    allowed = {0: MISSION_COMMANDS, 1: FENCE_COMMANDS, 2: RALLY_COMMANDS}[item.mission_type]
    if item.command not in allowed:
        raise ItemError(mavlink.MAV_MISSION_UNSUPPORTED, f"{label} unsupported")
    try:
        if item.mission_type == 0:
            _validate_mission_item(item, max_depth_m=max_depth_m, max_speed_m_s=max_speed_m_s,
                                   home_alt_m=home_alt_m, count=count)  # fmt: skip
        else:
            _need_finite(item, (1, 2, 3, 4, 7))
    except ItemError as exc:
        raise ItemError(exc.result, f"{label}: {exc}") from None


def _validate_mission_item(
    item: WireItem, *, max_depth_m: float, max_speed_m_s: float, home_alt_m: float,
    count: int | None,
) -> None:  # fmt: skip
    cmd = item.command
    if cmd in NAV_COMMANDS:
        _check_place(item)
        _check_depth(item, max_depth_m=max_depth_m, home_alt_m=home_alt_m)
    if cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
        _need(item.param2 >= 0.0, 2, "acceptance radius must be >= 0 m")
    elif cmd in LOITER_COMMANDS:
        if cmd == mavlink.MAV_CMD_NAV_LOITER_TURNS:
            _need(item.param1 > 0.0, 1, "turns must be > 0")
        elif cmd == mavlink.MAV_CMD_NAV_LOITER_TIME:
            _need(item.param1 >= 0.0, 1, "time must be >= 0 s")
        radius = abs(item.param3)
        _need(radius == 0.0 or radius >= MIN_LOITER_RADIUS_M, 3,
              f"loiter radius must be 0 (default) or >= {MIN_LOITER_RADIUS_M} m")  # fmt: skip
    elif cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
        speed = item.param2
        _need(speed in (-1.0, -2.0) or 0.0 < speed <= max_speed_m_s, 2,
              f"speed must be in (0, {max_speed_m_s}] m/s, -1 or -2")  # fmt: skip
    elif cmd == mavlink.MAV_CMD_CONDITION_YAW:
        _need(abs(item.param1) <= 360.0, 1, "heading must be within +-360 deg")
        _need(item.param3 in (-1.0, 0.0, 1.0), 3, "direction must be -1, 0 or 1")
        _need(item.param4 in (0.0, 1.0), 4, "relative flag must be 0 or 1")
    elif cmd == mavlink.MAV_CMD_NAV_DELAY:
        _need(item.param1 != -1.0, 1, "a delay to a time of day (-1) is not supported")
        _need(0.0 <= item.param1 < math.inf, 1, "delay must be >= 0 s")
    elif cmd == mavlink.MAV_CMD_CONDITION_DELAY:
        _need(0.0 <= item.param1 < math.inf, 1, "delay must be >= 0 s")
    elif cmd == mavlink.MAV_CMD_CONDITION_DISTANCE:
        _need(0.0 <= item.param1 < math.inf, 1, "distance must be >= 0 m")
    elif cmd == mavlink.MAV_CMD_DO_JUMP:
        target, repeat = item.param1, item.param2
        _need(_is_whole(target) and target >= 1.0, 1, "target must be an item >= 1")
        _need(target != item.seq, 1, "a jump to itself")
        _need(count is None or target < count, 1, f"target beyond the last item ({count} items)")
        _need(_is_whole(repeat) and repeat >= -1.0, 2, "repeat must be -1 or a count >= 0")
    elif cmd == mavlink.MAV_CMD_NAV_GUIDED_ENABLE:
        _need(0.0 <= item.param1 < math.inf, 1, "must be > 0 (enable) or 0 (disable)")
    elif cmd == mavlink.MAV_CMD_DO_GUIDED_LIMITS:
        _check_guided_limits(item)
    elif cmd == mavlink.MAV_CMD_DO_SET_HOME:
        _need(item.param1 in (0.0, 1.0), 1, "must be 1 (here) or 0 (at x/y)")
        if item.param1 == 0.0 and (item.x or item.y):
            _check_place(item)


def _check_guided_limits(item: WireItem) -> None:
    """DO_GUIDED_LIMITS: a time and a distance >= 0, altitudes at or below the surface (-depth).

    0 is "no limit" for each (ArduSub); with both altitudes the minimum must be below the
    maximum, or the hand-over would end at once.
    """
    _need(0.0 <= item.param1 < math.inf, 1, "timeout must be >= 0 s (0: none)")
    low, high = item.param2, item.param3
    _need(-math.inf < low <= 0.0, 2, "altitude min must be <= 0 m (-depth; 0: none)")
    _need(-math.inf < high <= 0.0, 3, "altitude max must be <= 0 m (-depth; 0: none)")
    _need(low == 0.0 or high == 0.0 or low < high, 2,
          f"altitude min {low:g} m must be below altitude max {high:g} m")  # fmt: skip
    _need(0.0 <= item.param4 < math.inf, 4, "horizontal limit must be >= 0 m (0: none)")


def _label(item: WireItem) -> str:
    """How a reason names an item: ``item 3 NAV_WAYPOINT``."""
    return f"item {item.seq} {command_name(item.command).removeprefix('MAV_CMD_')}"


def _ned(item: WireItem, origin: Home) -> Point:
    """A global-frame item's x/y (1e-7 deg) in the NED frame of ``origin`` (m)."""
    return ned_of(item.x * 1e-7, item.y * 1e-7, origin=origin)


def _is_whole(value: float) -> bool:
    return math.isfinite(value) and value == round(value)


def _check_place(item: WireItem) -> None:
    """A location in a global frame (x, y: 1e-7 deg)."""
    if item.frame not in GLOBAL_FRAMES:
        raise ItemError(mavlink.MAV_MISSION_UNSUPPORTED_FRAME, f"frame {item.frame}")
    _check_position(item)


_PARAM_RESULT = {1: mavlink.MAV_MISSION_INVALID_PARAM1, 2: mavlink.MAV_MISSION_INVALID_PARAM2,
                 3: mavlink.MAV_MISSION_INVALID_PARAM3, 4: mavlink.MAV_MISSION_INVALID_PARAM4,
                 5: mavlink.MAV_MISSION_INVALID_PARAM5_X, 6: mavlink.MAV_MISSION_INVALID_PARAM6_Y,
                 7: mavlink.MAV_MISSION_INVALID_PARAM7}  # fmt: skip


def _need(is_ok: bool, param: int, reason: str) -> None:
    """Comparisons with NaN are False, so a NaN parameter fails every ``_need`` check."""
    if not is_ok:
        raise ItemError(_PARAM_RESULT[param], f"param{param}: {reason}")


def _need_finite(item: WireItem, params: Sequence[int]) -> None:
    values = {1: item.param1, 2: item.param2, 3: item.param3, 4: item.param4, 7: item.z}
    for p in params:
        _need(math.isfinite(values[p]), p, "must be finite")


def _check_position(item: WireItem) -> None:
    _need(abs(item.x) <= 900_000_000, 5, "latitude out of range")
    _need(abs(item.y) <= 1_800_000_000, 6, "longitude out of range")
    _need(item.x != 0 or item.y != 0, 5, "no location (lat = lon = 0)")


def item_depth(item: WireItem, *, home_alt_m: float) -> float:
    """Depth (m, positive down) of a global-frame item: -z relative, home alt - z absolute."""
    return -item.z if item.frame in RELATIVE_FRAMES else home_alt_m - item.z


def _check_depth(item: WireItem, *, max_depth_m: float, home_alt_m: float) -> None:
    _need(math.isfinite(item.z), 7, "depth must be finite")
    depth = item_depth(item, home_alt_m=home_alt_m)
    _need(depth >= -SURFACE_TOLERANCE_M, 7, f"depth {depth:.1f} m above surface")
    _need(depth <= max_depth_m, 7, f"depth {depth:.1f} m > max {max_depth_m:g} m")


def to_mission(items: Sequence[WireItem], *, home: Home, origin: Home) -> tuple[MissionItem, ...]:
    """Typed SI mission items for the wire items of seq 1..n (item 0, home, is the vehicle's)."""
    return tuple(to_typed(item, home=home, origin=origin) for item in items[1:])


def to_typed(item: WireItem, *, home: Home, origin: Home) -> MissionItem:
    """Convert one validated mission-type-0 wire item to its SI item."""
    cmd = item.command
    if cmd == mavlink.MAV_CMD_NAV_LAND:
        return Surface()
    if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
        is_keep = item.param2 == -1.0
        speed = None if item.param2 < 0.0 else float(item.param2)
        return ChangeSpeed(speed_m_s=speed, is_reset=item.param2 < 0.0 and not is_keep)
    if cmd == mavlink.MAV_CMD_CONDITION_YAW:
        return ChangeHeading(
            heading=math.radians(item.param1), is_relative=item.param4 == 1.0,
            direction=-1 if item.param3 < 0.0 else 1,
        )  # fmt: skip
    if cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return ReturnHome()
    if cmd == mavlink.MAV_CMD_NAV_DELAY:
        return Delay(seconds=float(item.param1))
    if cmd == mavlink.MAV_CMD_CONDITION_DELAY:
        return Condition(seconds=float(item.param1))
    if cmd == mavlink.MAV_CMD_CONDITION_DISTANCE:
        return Condition(distance_m=float(item.param1))
    if cmd == mavlink.MAV_CMD_DO_JUMP:
        return Jump(target=round(item.param1), repeat=round(item.param2))
    if cmd == mavlink.MAV_CMD_NAV_GUIDED_ENABLE:
        return GuidedEnable(enable=item.param1 > 0.0)
    if cmd == mavlink.MAV_CMD_DO_GUIDED_LIMITS:
        return GuidedLimits(
            timeout_s=float(item.param1) or None, max_depth_m=-float(item.param2) or None,
            min_depth_m=-float(item.param3) or None, horizontal_m=float(item.param4) or None,
        )  # fmt: skip
    position = _ned(item, origin)
    if cmd == mavlink.MAV_CMD_DO_SET_HOME:
        is_here = item.param1 == 1.0 or not (item.x or item.y)
        return SetHome(location=None if is_here else position)
    depth = max(0.0, item_depth(item, home_alt_m=home.alt_m))
    if cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
        return Waypoint(position=position, depth=depth, acceptance_m=item.param2 or None)
    if cmd == mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT:
        return Waypoint(position=position, depth=depth, is_spline=True)
    turns = item.param1 if cmd == mavlink.MAV_CMD_NAV_LOITER_TURNS else None
    duration = item.param1 if cmd == mavlink.MAV_CMD_NAV_LOITER_TIME else None
    return Loiter(
        center=position, depth=depth, radius_m=abs(item.param3) or None,
        is_clockwise=item.param3 >= 0.0, turns=turns, duration_s=duration,
    )  # fmt: skip


_POLYGON_VERTEX = {mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION: True,
                   mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION: False}  # fmt: skip
_CIRCLE = {mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION: True,
           mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION: False}  # fmt: skip


def to_fence(items: Sequence[WireItem], *, origin: Home) -> tuple[Zone, ...]:
    """The geofence zones of an uploaded fence (mission type 1, seq 0..n-1), NED.

    A polygon is ``param1`` consecutive vertex items of one kind (at least 3), each saying
    ``param1``; a circle is one item, ``param1`` its radius (m, > 0).

    Raises:
        ItemError: A broken polygon or a bad circle (the reason names the item).
    """
    zones: list[Zone] = []
    i = 0
    while i < len(items):
        item = items[i]
        where = f"fence {_label(item)}"
        if item.command in _CIRCLE:
            if not (item.frame in GLOBAL_FRAMES and 0.0 < item.param1 < math.inf):
                raise ItemError(mavlink.MAV_MISSION_INVALID_PARAM1,
                                f"{where}: want a radius > 0 m in a global frame")  # fmt: skip
            zones.append(Zone(inclusion=_CIRCLE[item.command], radius_m=float(item.param1),
                              center=_ned(item, origin)))  # fmt: skip
            i += 1
        elif item.command in _POLYGON_VERTEX:
            n = item.param1
            run = items[i : i + int(n)] if _is_whole(n) and n >= 3 else ()
            if len(run) != n or any(v.command != item.command or v.param1 != n
                                    or v.frame not in GLOBAL_FRAMES for v in run):  # fmt: skip
                why = f"{where}: want {n:g} (>= 3) vertices of one polygon in a row"
                raise ItemError(mavlink.MAV_MISSION_INVALID_PARAM1, why)
            zones.append(Zone(inclusion=_POLYGON_VERTEX[item.command],
                              vertices=tuple(_ned(v, origin) for v in run)))  # fmt: skip
            i += int(n)
        else:  # the return point: not used by a vehicle that surfaces
            i += 1
    return tuple(zones)
