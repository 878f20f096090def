"""GUIDED goto on the wire: MISSION_ITEM_INT with current = 2 and MAV_CMD_DO_REPOSITION.

* MAVProxy's ``guided LAT LON ALT`` sends MISSION_ITEM_INT (or MISSION_ITEM) NAV_WAYPOINT with
  ``current = 2``: in GUIDED the vehicle flies there (``sitl.vehicle.guided``) and answers
  MISSION_ACK ACCEPTED; outside GUIDED MAV_MISSION_ERROR, as ArduSub (the reason also as a
  STATUSTEXT). ``current = 3`` changes the depth only (ArduPilot's "altitude change").
* QGC's "go to location" sends COMMAND_INT DO_REPOSITION (192): lat/lon in x/y (degE7), alt in
  z, param1 speed (m/s, -1 or 0 = unchanged), param2 flags (bit 0 CHANGE_MODE switches to
  GUIDED first; without it DENIED outside GUIDED, as ArduSub), param3 loiter radius (m, 0 or
  NaN = default), param4 loiter direction as for planes (1 counter-clockwise, else
  clockwise). z NaN keeps the depth target. COMMAND_LONG 192 reads p5/p6 as degrees.
* Depth from the frame: relative-altitude frames (3, 6) ``depth = -alt``; absolute (0, 5)
  ``depth = home alt - alt``; terrain frames need an altimeter (unsupported).

"In GUIDED" includes AUTO while a mission's NAV_GUIDED_ENABLE hands the vehicle to an
external controller (``ModeLogic.in_guided``, as ArduSub's Auto_NavGuided): the goto is
flown there without a mode change and ends with the hand-over.

The target is echoed in POSITION_TARGET_GLOBAL_INT with x/y valid (lat/lon of the point) and
in NAV_CONTROLLER_OUTPUT (wp_dist, bearings), which ArduSub's autotest reads.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.geo import ned_of
from sitl.mavlink.command_types import ACCEPTED, DENIED, FAILED, Ack, Args, Context, Handler
from sitl.mavlink.link import Link
from sitl.vehicle import Mode, Outcome, SetpointInput
from sitl.vehicle.guided import GotoTarget

RELATIVE_FRAMES = frozenset({3, 6})
ABSOLUTE_FRAMES = frozenset({0, 5})
TERRAIN_FRAMES = frozenset({10, 11})
GUIDED_REQUEST, DEPTH_CHANGE_REQUEST = 2, 3


def _depth(frame: int, alt: float, home_alt_m: float) -> float | str:
    """The depth (m) an altitude in a frame means, or why it cannot be used."""
    if frame in RELATIVE_FRAMES:
        return -alt
    if frame in ABSOLUTE_FRAMES:
        return home_alt_m - alt
    if frame in TERRAIN_FRAMES:
        return f"frame {frame}: terrain-relative needs an altimeter"
    return f"frame {frame} unsupported (use 3 or 6, relative altitude)"


def _target(
    ctx: Context, lat: float, lon: float, *, depth: float, **extra: Any
) -> GotoTarget | str:
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90 and abs(lon) <= 180):
        return f"bad location {lat}, {lon}"
    return GotoTarget(position=ned_of(lat, lon, origin=ctx.sim.origin), depth=depth, **extra)


def guided_request(ctx: Context, msg: Any) -> tuple[int, str]:
    """A MISSION_ITEM(_INT) with current 2 or 3: (MAV_MISSION_RESULT, reason or '')."""
    sim = ctx.sim
    scale = 1e-7 if msg.get_type() == "MISSION_ITEM_INT" else 1.0
    depth = _depth(msg.frame, float(msg.z), sim.home.alt_m)
    if isinstance(depth, str):
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME, f"Guided request: {depth}"
    if not sim.logic.in_guided:
        return mavlink.MAV_MISSION_ERROR, f"Guided request refused in {sim.mode.name}: GUIDED only"
    if msg.current == DEPTH_CHANGE_REQUEST:
        notes = sim.apply_setpoint(SetpointInput(source="Guided depth change", depth=depth))
        return (
            (mavlink.MAV_MISSION_ERROR, notes[0]) if notes else (mavlink.MAV_MISSION_ACCEPTED, "")
        )
    if msg.command != mavlink.MAV_CMD_NAV_WAYPOINT:
        return mavlink.MAV_MISSION_UNSUPPORTED, f"Guided request: command {msg.command} (16 only)"
    target = _target(ctx, msg.x * scale, msg.y * scale, depth=depth)
    if isinstance(target, str):
        return mavlink.MAV_MISSION_ERROR, f"Guided request: {target}"
    out = sim.goto(target)
    return (mavlink.MAV_MISSION_ACCEPTED if out.ok else mavlink.MAV_MISSION_ERROR), (
        "" if out.ok else out.text)  # fmt: skip


def _reposition(ctx: Context, link: Link, a: Args) -> Ack:
    sim = ctx.sim
    speed, flags, radius, yaw = a.p[0], int(a.p[1]), a.p[2], a.p[3]
    lat, lon = (a.p[4] * 1e-7, a.p[5] * 1e-7) if a.is_int else (a.p[4], a.p[5])
    if math.isnan(a.p[6]):  # keep the depth target: the goto's, else the vehicle's
        depth: float | str = sim.held_depth()
    else:
        depth = _depth(a.frame, a.p[6], sim.home.alt_m)
    if isinstance(depth, str):
        return Ack(DENIED, f"DO_REPOSITION: {depth}")
    if not sim.logic.in_guided:
        if not flags & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE:
            return Ack(DENIED, f"DO_REPOSITION refused in {sim.mode.name}: GUIDED only "
                       "(or flag CHANGE_MODE)")  # fmt: skip
        out: Outcome = sim.set_mode(Mode.GUIDED)
        if not out.ok:
            return Ack(FAILED, out.text)
    target = _target(
        ctx, lat, lon, depth=depth, speed_m_s=speed if speed > 0 else None,
        radius_m=radius if math.isfinite(radius) and radius > 0 else None,
        is_clockwise=not (math.isfinite(yaw) and yaw == 1.0),
    )  # fmt: skip
    if isinstance(target, str):
        return Ack(DENIED, f"DO_REPOSITION: {target}")
    out = sim.goto(target)
    return Ack(ACCEPTED) if out.ok else Ack(DENIED, out.text)


HANDLERS: dict[int, Handler] = {mavlink.MAV_CMD_DO_REPOSITION: _reposition}
