"""QGroundControl ``.plan`` files: their mission as MAVLink items, and items as a plan.

A ``.plan`` is JSON (``fileType`` "Plan", ``version`` 1) whose ``mission`` (``version`` 2)
holds ``items``: simple items (``command``, ``frame``, ``autoContinue`` and seven ``params``,
``null`` for NaN, lat/lon in degrees) and complex ones (a survey or a corridor scan keeps the
simple items it makes under ``TransectStyleComplexItem.Items``), with ``plannedHomePosition``
``[lat, lon, alt]``. :func:`read_plan` gives the items as QGC uploads them to an ArduPilot
vehicle: home as item 0 (NAV_WAYPOINT, frame GLOBAL), then every simple item, complex items
flattened, numbered in order. A DO_JUMP names its target by the target's ``doJumpId``, which
QGC turns into the target's sequence number at upload; so does this. :func:`plan_of` writes
downloaded items as a plan QGC opens (simple items, ``doJumpId`` = sequence number).
The plan's geofence and rally points are not read: remus-sitl stores such lists but never
flies them.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pymavlink import mavutil

from ground.errors import MissionError

ML = mavutil.mavlink
#: Complex items whose simple items the file keeps (QGC's TransectStyleComplexItem kinds).
TRANSECT_KINDS = frozenset({"survey", "CorridorScan"})
#: What a written plan says it is for: ArduPilot firmware, a submarine.
FIRMWARE_ARDUPILOT, VEHICLE_SUBMARINE = 3, 12


def _number(value: Any, where: str) -> float:
    """A JSON number (null: NaN, as QGC writes NaN)."""
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MissionError(f"{where}: want a number or null, got {value!r}")
    return float(value)


def _whole(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise MissionError(f"{where}: want a whole number, got {value!r}")
    return value


def _simple(raw: Any, where: str) -> tuple[dict[str, Any], int | None]:
    """One simple item's fields (``seq`` unset) and its doJumpId (None: none)."""
    if not isinstance(raw, dict):
        raise MissionError(f"{where}: want an object, got {type(raw).__name__}")
    missing = [k for k in ("command", "frame", "params") if k not in raw]
    if missing:
        raise MissionError(f"{where}: no {', '.join(missing)}")
    params = raw["params"]
    if not isinstance(params, list) or len(params) != 7:
        raise MissionError(f"{where}: params must be a list of 7, got {params!r}")
    p = [_number(v, f"{where} params[{i}]") for i, v in enumerate(params)]
    auto = raw.get("autoContinue", True)
    if not isinstance(auto, bool):
        raise MissionError(f"{where}: autoContinue must be true or false, got {auto!r}")
    jump_id = raw.get("doJumpId")
    item = {
        "frame": _whole(raw["frame"], f"{where} frame"),
        "command": _whole(raw["command"], f"{where} command"),
        "autocontinue": int(auto), "param1": p[0], "param2": p[1], "param3": p[2],
        "param4": p[3], "x": p[4], "y": p[5], "z": p[6],
    }  # fmt: skip
    return item, None if jump_id is None else _whole(jump_id, f"{where} doJumpId")


def _flat(items: Any) -> list[tuple[dict[str, Any], int | None, str]]:
    """Every simple item of ``mission.items`` in order, complex ones flattened, and where."""
    if not isinstance(items, list):
        raise MissionError("mission.items must be a list")
    out = []
    for i, raw in enumerate(items):
        where = f"mission.items[{i}]"
        kind = raw.get("type") if isinstance(raw, dict) else None
        if kind == "SimpleItem":
            out.append((*_simple(raw, where), where))
        elif kind == "ComplexItem":
            sub = raw.get("complexItemType")
            transect = raw.get("TransectStyleComplexItem")
            inner = transect.get("Items") if isinstance(transect, dict) else None
            if sub not in TRANSECT_KINDS or not isinstance(inner, list):
                raise MissionError(f"{where}: a {sub!r} complex item keeps no mission items "
                                   f"(only {', '.join(sorted(TRANSECT_KINDS))} do)")  # fmt: skip
            for j, leaf in enumerate(inner):
                # the items a survey makes are QGC's own: their doJumpIds are not targets
                out.append((_simple(leaf, f"{where} Items[{j}]")[0], None, where))
        else:
            raise MissionError(f"{where}: type must be SimpleItem or ComplexItem, got {kind!r}")
    return out


def read_plan(path: Path) -> list[Any]:
    """The mission of a ``.plan`` file as MISSION_ITEM messages (lat/lon in degrees), seq 0...

    Raises:
        MissionError: unreadable, not a QGC plan, or a malformed item (the message says where).
    """
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise MissionError(f"{path}: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise MissionError(f'{path}: not a QGroundControl plan (no "fileType": "Plan")')
    mission = doc.get("mission")
    if not isinstance(mission, dict) or mission.get("version") != 2:
        got = mission.get("version") if isinstance(mission, dict) else None
        raise MissionError(f"{path}: want a plan mission of version 2, got {got!r}")
    try:
        home = mission.get("plannedHomePosition")
        if not isinstance(home, list) or len(home) != 3:
            raise MissionError(f"plannedHomePosition must be [lat, lon, alt], got {home!r}")
        lat, lon, alt = (_number(v, "plannedHomePosition") for v in home)
        flat = _flat(mission.get("items"))
        seq_of = {jump: seq for seq, (_, jump, _) in enumerate(flat, start=1) if jump is not None}
        fields = [{"frame": ML.MAV_FRAME_GLOBAL, "command": ML.MAV_CMD_NAV_WAYPOINT,
                   "autocontinue": 1, "param1": 0.0, "param2": 0.0, "param3": 0.0,
                   "param4": 0.0, "x": lat, "y": lon, "z": alt}]  # fmt: skip
        for item, _, where in flat:
            if item["command"] == ML.MAV_CMD_DO_JUMP:
                target = item["param1"]
                if target not in seq_of:
                    raise MissionError(f"{where}: DO_JUMP to doJumpId {target:g}, no such item")
                item = {**item, "param1": float(seq_of[int(target)])}
            fields.append(item)
    except MissionError as exc:
        raise MissionError(f"{path}: {exc}") from None
    return [ML.MAVLink_mission_item_message(0, 0, seq, f["frame"], f["command"], 0,
                                            f["autocontinue"], f["param1"], f["param2"],
                                            f["param3"], f["param4"], f["x"], f["y"], f["z"], 0)
            for seq, f in enumerate(fields)]  # fmt: skip


def _json_number(value: float) -> float | None:
    return None if math.isnan(value) else value


def plan_of(items: Sequence[Any]) -> dict[str, Any]:
    """A QGC plan of MISSION_ITEM messages (lat/lon in degrees); item 0 is home.

    Raises:
        MissionError: no items (a plan needs its home).
    """
    if not items:
        raise MissionError("no mission items to write (a plan needs item 0, home)")
    home, rest = items[0], items[1:]
    simple = [{
        "type": "SimpleItem", "command": int(m.command), "frame": int(m.frame),
        "autoContinue": bool(m.autocontinue), "doJumpId": int(m.seq),
        "params": [_json_number(v) for v in (m.param1, m.param2, m.param3, m.param4, m.x, m.y,
                                             m.z)],
    } for m in rest]  # fmt: skip
    return {
        "fileType": "Plan", "version": 1, "groundStation": "remus-ground",
        "mission": {
            "version": 2, "firmwareType": FIRMWARE_ARDUPILOT, "vehicleType": VEHICLE_SUBMARINE,
            "cruiseSpeed": 1.5, "hoverSpeed": 1.5, "items": simple,
            "plannedHomePosition": [home.x, home.y, home.z],
        },
        "geoFence": {"version": 2, "circles": [], "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    }  # fmt: skip


def write_plan(path: Path, items: Sequence[Any]) -> None:
    """Write ``plan_of(items)`` to ``path`` (MissionError if it cannot)."""
    try:
        path.write_text(json.dumps(plan_of(items), indent=4, allow_nan=False) + "\n",
                        encoding="utf-8")  # fmt: skip
    except OSError as exc:
        raise MissionError(f"cannot write {path}: {exc}") from exc
