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
:func:`read_plan_extras` gives the plan's geofence (``geoFence``: polygons and circles,
inclusion or exclusion) and rally points as the fence (mission type 1) and rally (type 2)
items QGC uploads after the mission; ``plan_of`` writes them back from downloaded items.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.errors import MissionError

ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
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
    return _mission_of(path, _load(path))


def read_plan_lists(path: Path) -> tuple[list[Any], list[Any], list[Any]]:
    """A plan's mission, fence and rally items (``read_plan``, ``read_plan_extras``), read once.

    Raises:
        MissionError: as those say.
    """
    doc = _load(path)
    return (_mission_of(path, doc), *_extras_of(path, doc))


def _mission_of(path: Path, doc: dict[str, Any]) -> list[Any]:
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


def _load(path: Path) -> dict[str, Any]:
    """A plan file's JSON (MissionError if it is not a QGC plan)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise MissionError(f"{path}: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise MissionError(f'{path}: not a QGroundControl plan (no "fileType": "Plan")')
    return doc


def _lat_lon(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) < 2:
        raise MissionError(f"{where}: want [lat, lon], got {value!r}")
    return _number(value[0], where), _number(value[1], where)


def _item(seq: int, frame: int, command: int, param1: float, lat: float, lon: float,
          alt: float, mission_type: int) -> Any:  # fmt: skip
    return ML.MAVLink_mission_item_message(0, 0, seq, frame, command, 0, 1, param1, 0.0, 0.0,
                                           0.0, lat, lon, alt, mission_type)  # fmt: skip


def read_plan_extras(path: Path) -> tuple[list[Any], list[Any]]:
    """A plan's geofence and rally points as fence (type 1) and rally (type 2) MISSION_ITEMs.

    Each polygon is one vertex item per corner (param1 the corner count), each circle one
    item (param1 its radius), inclusion unless ``"inclusion": false``; rally points are
    NAV_RALLY_POINT at their altitude above home. A plan without them gives empty lists.

    Raises:
        MissionError: a malformed fence or rally point (the message says where).
    """
    return _extras_of(path, _load(path))


def _extras_of(path: Path, doc: dict[str, Any]) -> tuple[list[Any], list[Any]]:
    fence_doc, rally_doc = doc.get("geoFence") or {}, doc.get("rallyPoints") or {}
    fence: list[Any] = []
    try:
        for i, poly in enumerate(fence_doc.get("polygons") or []):
            where = f"geoFence.polygons[{i}]"
            corners = poly.get("polygon") if isinstance(poly, dict) else None
            if not isinstance(corners, list) or len(corners) < 3:
                raise MissionError(f"{where}: want a polygon of at least 3 [lat, lon] corners")
            inside = poly.get("inclusion", True) is not False
            cmd = (ML.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if inside
                   else ML.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)  # fmt: skip
            for j, corner in enumerate(corners):
                lat, lon = _lat_lon(corner, f"{where}.polygon[{j}]")
                fence.append(_item(len(fence), ML.MAV_FRAME_GLOBAL, cmd, float(len(corners)),
                                   lat, lon, 0.0, ML.MAV_MISSION_TYPE_FENCE))  # fmt: skip
        for i, circle in enumerate(fence_doc.get("circles") or []):
            where = f"geoFence.circles[{i}]"
            c = circle.get("circle") if isinstance(circle, dict) else None
            if not isinstance(c, dict):
                raise MissionError(f"{where}: want a circle with a center and a radius")
            lat, lon = _lat_lon(c.get("center"), f"{where}.center")
            radius = _number(c.get("radius"), f"{where}.radius")
            inside = circle.get("inclusion", True) is not False
            cmd = (ML.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if inside
                   else ML.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)  # fmt: skip
            fence.append(_item(len(fence), ML.MAV_FRAME_GLOBAL, cmd, radius, lat, lon, 0.0,
                               ML.MAV_MISSION_TYPE_FENCE))  # fmt: skip
        rally = []
        for i, point in enumerate(rally_doc.get("points") or []):
            where = f"rallyPoints.points[{i}]"
            lat, lon = _lat_lon(point, where)
            alt = _number(point[2], where) if len(point) > 2 else 0.0
            rally.append(_item(i, ML.MAV_FRAME_GLOBAL_RELATIVE_ALT, ML.MAV_CMD_NAV_RALLY_POINT,
                               0.0, lat, lon, alt, ML.MAV_MISSION_TYPE_RALLY))  # fmt: skip
    except (AttributeError, TypeError) as exc:  # a section of the wrong shape
        raise MissionError(f"{path}: geoFence or rallyPoints malformed ({exc})") from None
    except MissionError as exc:
        raise MissionError(f"{path}: {exc}") from None
    return fence, rally


def _fence_of(items: Sequence[Any]) -> dict[str, Any]:
    """The ``geoFence`` section of downloaded fence items (polygons in a row, circles)."""
    polygons, circles = [], []
    circle_in = ML.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
    vertex_in = ML.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    i = 0
    while i < len(items):
        m = items[i]
        if m.command in (circle_in, ML.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
            circles.append({"circle": {"center": [m.x, m.y], "radius": m.param1},
                            "inclusion": m.command == circle_in, "version": 1})  # fmt: skip
            i += 1
        elif m.command in (vertex_in, ML.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
            run = items[i : i + max(1, int(m.param1))]
            polygons.append({"polygon": [[v.x, v.y] for v in run],
                             "inclusion": m.command == vertex_in, "version": 1})  # fmt: skip
            i += len(run)
        else:  # the return point: not kept in the plan
            i += 1
    return {"version": 2, "circles": circles, "polygons": polygons}


def _json_number(value: float) -> float | None:
    return None if math.isnan(value) else value


def plan_of(items: Sequence[Any], fence: Sequence[Any] = (),
            rally: Sequence[Any] = ()) -> dict[str, Any]:  # fmt: skip
    """A QGC plan of MISSION_ITEM messages (lat/lon in degrees); item 0 is home.

    ``fence`` and ``rally``: the fence (type 1) and rally (type 2) items, if any.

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
        "geoFence": _fence_of(fence),
        "rallyPoints": {"version": 2, "points": [[m.x, m.y, m.z] for m in rally]},
    }  # fmt: skip


def write_plan(path: Path, items: Sequence[Any], fence: Sequence[Any] = (),
               rally: Sequence[Any] = ()) -> None:  # fmt: skip
    """Write ``plan_of(items, fence, rally)`` to ``path`` (MissionError if it cannot)."""
    try:
        path.write_text(json.dumps(plan_of(items, fence, rally), indent=4, allow_nan=False)
                        + "\n", encoding="utf-8")  # fmt: skip
    except OSError as exc:
        raise MissionError(f"cannot write {path}: {exc}") from exc
