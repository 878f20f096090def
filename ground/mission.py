"""Mission upload / download (MISSION_COUNT / REQUEST_INT / ITEM_INT / ACK) and mission files.

Files are QGC WPL 110 (read and written with :mod:`pymavlink.mavwp`) or, by their ``.plan``
suffix, QGroundControl plans (:mod:`ground.plan_file`); item 0 is home (the ArduPilot
convention) and is transferred like every other item.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.commands import Context
from ground.errors import MissionError
from ground.plan_file import read_plan, read_plan_lists, write_plan

ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
_RETRIES = 3
_GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}  # lat/lon in x/y: degrees * 1e7 on the wire
_LOCAL_FRAMES = {1, 4, 7, 8, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21}  # metres * 1e4
#: A mission file with this suffix is a QGroundControl plan (JSON); any other, QGC WPL.
PLAN_SUFFIX = ".plan"


def _scale(frame: int) -> float:
    if frame in _GLOBAL_FRAMES:
        return 1e7
    return 1e4 if frame in _LOCAL_FRAMES else 1.0


def is_plan(path: Path) -> bool:
    """Whether a mission file is a QGroundControl plan (by its suffix)."""
    return path.suffix.lower() == PLAN_SUFFIX


def load_file(path: Path) -> mavwp.MAVWPLoader:
    """Read a mission file: a QGC plan (``.plan``), else a QGC WPL file.

    Raises:
        MissionError: unreadable or malformed file (message names the file).
    """
    loader = mavwp.MAVWPLoader()
    if is_plan(path):
        for item in read_plan(path):
            loader.add(item)
    else:
        try:
            loader.load(str(path))
        except (OSError, ValueError, mavwp.MAVWPError) as exc:
            raise MissionError(f"{path}: {getattr(exc, 'message', exc)}") from exc
    if loader.count() == 0:
        raise MissionError(f"{path}: no mission items")
    return loader


def _item_int(ctx: Context, item: Any, mission_type: int = 0) -> dict[str, Any]:
    scale = _scale(item.frame)
    return {
        **ctx.target(),
        "seq": item.seq,
        "frame": item.frame,
        "command": item.command,
        "current": item.current,
        "autocontinue": item.autocontinue,
        "param1": item.param1,
        "param2": item.param2,
        "param3": item.param3,
        "param4": item.param4,
        "x": round(item.x * scale),
        "y": round(item.y * scale),
        "z": item.z,
        "mission_type": mission_type,
    }


def _mission_result(result: int) -> str:
    entry = ML.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name.removeprefix("MAV_MISSION_") if entry else str(result)


def upload(ctx: Context, path: Path) -> int:
    """Upload the file's items; return how many (the mission's).

    A QGC plan's geofence and rally points follow the mission (mission types 1 and 2, empty
    lists clearing the vehicle's), as QGC uploads a plan.

    Raises:
        MissionError: bad file, vehicle silent, or MISSION_ACK not ACCEPTED.
    """
    extras: tuple[list[Any], list[Any]] | None = None
    if is_plan(path):  # the file read once, every list checked before anything is sent
        items, fence, rally = read_plan_lists(path)
        extras = (fence, rally)
    else:
        loader = load_file(path)
        items = [loader.wp(i) for i in range(loader.count())]
    _send(ctx, items, ML.MAV_MISSION_TYPE_MISSION, str(path))
    if extras is not None:
        fence, rally = extras
        _send(ctx, fence, ML.MAV_MISSION_TYPE_FENCE, f"{path}'s geofence")
        _send(ctx, rally, ML.MAV_MISSION_TYPE_RALLY, f"{path}'s rally points")
    return len(items)


def _send(ctx: Context, items: list[Any], mission_type: int, what: str) -> None:
    """One list's upload (MISSION_COUNT, the items as requested, MISSION_ACK)."""
    count = len(items)
    wanted = {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}
    with ctx.link.subscribe(wanted) as sub:
        for _attempt in range(_RETRIES):
            ctx.link.send("mission_count", **ctx.target(), count=count, mission_type=mission_type)
            msg = sub.get(ctx.ack_timeout_s)
            while msg is not None:
                if getattr(msg, "mission_type", 0) != mission_type:
                    pass  # another list's (a late reply)
                elif msg.get_type() == "MISSION_ACK":
                    if msg.type != ML.MAV_MISSION_ACCEPTED:
                        raise MissionError(f"upload of {what} refused: {_mission_result(msg.type)}")
                    return
                elif 0 <= msg.seq < count:
                    ctx.link.send("mission_item_int",
                                  **_item_int(ctx, items[msg.seq], mission_type))  # fmt: skip
                msg = sub.get(ctx.ack_timeout_s)
    raise MissionError(f"upload of {what}: the vehicle stopped answering")


def _request(ctx: Context, sub: Any, send: dict[str, Any], want: Any) -> Any:
    name = send.pop("name")
    for _attempt in range(_RETRIES):
        ctx.link.send(name, **ctx.target(), **send)
        deadline = time.monotonic() + ctx.ack_timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = sub.get(remaining)
            if msg is not None and want(msg):
                return msg
    raise MissionError(f"download: no answer to {name.upper()}")


def download(ctx: Context, path: Path) -> int:
    """Download the vehicle's mission into a file (``load_file``'s kinds); return the count.

    To a QGC plan, the geofence and rally points too.
    """
    items = _fetch(ctx, ML.MAV_MISSION_TYPE_MISSION)
    if is_plan(path):
        fence = _fetch(ctx, ML.MAV_MISSION_TYPE_FENCE)
        rally = _fetch(ctx, ML.MAV_MISSION_TYPE_RALLY)
        write_plan(path, items, fence, rally)
        return len(items)
    loader = mavwp.MAVWPLoader()
    for item in items:
        loader.add(item)
    try:
        loader.save(str(path))
    except OSError as exc:
        raise MissionError(f"cannot write {path}: {exc}") from exc
    return len(items)


def _fetch(ctx: Context, mission_type: int) -> list[Any]:
    """One list from the vehicle, as MISSION_ITEMs (lat/lon in degrees)."""
    out: list[Any] = []
    with ctx.link.subscribe({"MISSION_COUNT", "MISSION_ITEM_INT"}) as sub:
        reply = _request(
            ctx, sub, {"name": "mission_request_list", "mission_type": mission_type},
            lambda m: m.get_type() == "MISSION_COUNT" and m.mission_type == mission_type,
        )  # fmt: skip
        for seq in range(reply.count):
            item = _request(
                ctx, sub, {"name": "mission_request_int", "seq": seq, "mission_type": mission_type},
                lambda m, s=seq: (m.get_type() == "MISSION_ITEM_INT" and m.seq == s
                                  and m.mission_type == mission_type),
            )  # fmt: skip
            scale = _scale(item.frame)
            out.append(ML.MAVLink_mission_item_message(
                0, 0, item.seq, item.frame, item.command, item.current, item.autocontinue,
                item.param1, item.param2, item.param3, item.param4, item.x / scale,
                item.y / scale, item.z, mission_type,
            ))  # fmt: skip
        ctx.link.send("mission_ack", **ctx.target(), type=ML.MAV_MISSION_ACCEPTED,
                      mission_type=mission_type)  # fmt: skip
    return out
