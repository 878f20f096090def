"""QGroundControl .plan files: read as QGC uploads them, written as QGC opens them."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest

from ground.errors import MissionError
from ground.mission import load_file
from ground.plan_file import plan_of, read_plan, read_plan_extras, write_plan

DATA = Path(__file__).resolve().parents[2] / "ground" / "data"
FIELDS = ("seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z")  # fmt: skip


def simple(command: int, *params: float | None, frame: int = 3, jump_id: int = 0) -> dict:
    """A SimpleItem as QGC saves it (with QGC's own altitude keys)."""
    return {"AMSLAltAboveTerrain": None, "Altitude": params[6], "AltitudeMode": 1,
            "autoContinue": True, "command": command, "doJumpId": jump_id, "frame": frame,
            "params": list(params), "type": "SimpleItem"}  # fmt: skip


SURVEY = {
    "TransectStyleComplexItem": {
        "CameraCalc": {"CameraName": "Manual (no camera specs)", "version": 1},
        "CameraShots": 0, "FollowTerrain": False, "HoverAndCapture": False,
        "Items": [simple(16, 0, 0, 0, None, 41.5250, -70.6710, -8, jump_id=3),
                  simple(16, 0, 0, 0, None, 41.5260, -70.6710, -8, jump_id=4)],
        "Refly90Degrees": False, "TurnAroundDistance": 10, "VisualTransectPoints": [],
        "version": 1,
    },
    "angle": 0, "complexItemType": "survey", "entryLocation": 0, "flyAlternateTransects": False,
    "polygon": [[41.525, -70.672], [41.526, -70.672], [41.526, -70.670]], "type": "ComplexItem",
    "version": 5,
}  # fmt: skip


def plan(items: list, home: list | None = None) -> dict:
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "rallyPoints": {"points": [], "version": 2},
            "mission": {"version": 2, "firmwareType": 3, "vehicleType": 12, "cruiseSpeed": 1.5,
                        "hoverSpeed": 1.5, "items": items,
                        "plannedHomePosition": home or [41.524, -70.671, 0]}}  # fmt: skip


def write(tmp_path: Path, doc: object, name: str = "m.plan") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def rows(msgs: list) -> list[tuple]:
    return [tuple(getattr(m, f) for f in FIELDS) for m in msgs]


def test_survey_plan_is_the_survey_waypoints():
    """The two sample files hold one mission: read, they give the same items."""
    got, want = load_file(DATA / "survey.plan"), load_file(DATA / "survey.waypoints")
    assert got.count() == want.count() == 8
    for i in range(8):
        a, b = rows([got.wp(i)])[0], rows([want.wp(i)])[0]
        assert a == pytest.approx(b, abs=1e-8), f"item {i}: want {b} got {a}"


def test_complex_items_flatten_and_jumps_find_their_target(tmp_path):
    items = [simple(178, 0, 1.2, -1, 0, 0, 0, 0, frame=2, jump_id=1),
             simple(16, 0, 2, 0, None, 41.5245, -70.6710, -5, jump_id=2), SURVEY,
             simple(177, 2, 3, 0, 0, 0, 0, 0, frame=2, jump_id=5),
             simple(20, 0, 0, 0, 0, 0, 0, 0, frame=2, jump_id=6)]  # fmt: skip
    msgs = read_plan(write(tmp_path, plan(items)))
    assert [(m.seq, m.command) for m in msgs] == [(0, 16), (1, 178), (2, 16), (3, 16), (4, 16),
                                                  (5, 177), (6, 20)]  # fmt: skip
    home = msgs[0]
    assert (home.frame, home.x, home.y, home.z) == (0, 41.524, -70.671, 0.0)
    assert (msgs[3].x, msgs[4].x) == (41.525, 41.526), "the survey's items, in order"
    assert msgs[5].param1 == 2.0, "DO_JUMP to doJumpId 2: item 2"
    assert msgs[5].param2 == 3.0
    assert math.isnan(msgs[2].param4), "null is NaN, as QGC writes NaN"
    moved = copy.deepcopy(items)
    moved.insert(0, simple(178, 0, 1.0, -1, 0, 0, 0, 0, frame=2, jump_id=7))
    again = read_plan(write(tmp_path, plan(moved)))
    assert again[6].command == 177
    assert again[6].param1 == 3.0, "want the target's sequence number, not its doJumpId"


def test_written_plan_reads_back_the_same(tmp_path):
    src = read_plan(write(tmp_path, plan([simple(16, 0, 2, 0, None, 41.5245, -70.671, -5,
                                                 jump_id=1), SURVEY])))  # fmt: skip
    out = tmp_path / "back.plan"
    write_plan(out, src)
    doc = json.loads(out.read_text())  # strict JSON: NaN written as null
    assert doc["mission"]["vehicleType"] == 12
    assert doc["mission"]["items"][0]["params"][3] is None
    back = read_plan(out)
    assert len(back) == len(src) == 4
    for a, b in zip(rows(back), rows(src), strict=True):
        assert a == pytest.approx(b, nan_ok=True)


@pytest.mark.parametrize(
    ("doc", "want"),
    [
        ("{not json", r"m\.plan: Expecting property name"),
        ({"fileType": "Mission"}, r'not a QGroundControl plan \(no "fileType": "Plan"\)'),
        ({**plan([]), "mission": {"version": 1}}, "want a plan mission of version 2, got 1"),
        (plan([], home=[41.5, -70.6]), r"plannedHomePosition must be \[lat, lon, alt\]"),
        (plan([{"type": "Waypoint"}]), r"items\[0\]: type must be SimpleItem or ComplexItem"),
        (plan([{**simple(16, 0, 0, 0, 0, 41.5, -70.6, -5), "params": [0, 0]}]),
         r"items\[0\]: params must be a list of 7"),
        (plan([{**simple(16, 0, 0, 0, 0, 41.5, -70.6, -5), "params": [0, 0, 0, 0, "x", 0, 0]}]),
         r"items\[0\] params\[4\]: want a number or null, got 'x'"),
        (plan([{**simple(16, 0, 0, 0, 0, 41.5, -70.6, -5), "command": 16.5}]),
         r"items\[0\] command: want a whole number"),
        (plan([{k: v for k, v in simple(16, 0, 0, 0, 0, 1, 1, 1).items() if k != "frame"}]),
         r"items\[0\]: no frame"),
        (plan([{**SURVEY, "complexItemType": "StructureScan"}]),
         r"items\[0\]: a 'StructureScan' complex item keeps no mission items"),
        (plan([simple(177, 9, 1, 0, 0, 0, 0, 0, frame=2, jump_id=1)]),
         r"items\[0\]: DO_JUMP to doJumpId 9, no such item"),
    ],
)  # fmt: skip
def test_bad_plans_say_what_and_where(tmp_path, doc, want):
    path = write(tmp_path, doc) if not isinstance(doc, str) else tmp_path / "m.plan"
    if isinstance(doc, str):
        path.write_text(doc)
    with pytest.raises(MissionError, match=want):
        load_file(path)


def test_plan_of_needs_home():
    with pytest.raises(MissionError, match="a plan needs item 0, home"):
        plan_of([])


GEOFENCE = {"version": 2,
            "polygons": [{"inclusion": True, "version": 1,
                          "polygon": [[41.52, -70.68], [41.53, -70.68], [41.53, -70.66]]}],
            "circles": [{"inclusion": False, "version": 1,
                         "circle": {"center": [41.525, -70.671], "radius": 12.5}}]}  # fmt: skip
RALLY = {"version": 2, "points": [[41.524, -70.671, -3.0]]}


def test_geofence_and_rally_points_become_fence_and_rally_items(tmp_path):
    doc = {**plan([]), "geoFence": GEOFENCE, "rallyPoints": RALLY}
    fence, rally = read_plan_extras(write(tmp_path, doc))
    assert [(m.seq, m.command, m.param1, m.mission_type) for m in fence] == [
        (0, 5001, 3.0, 1), (1, 5001, 3.0, 1), (2, 5001, 3.0, 1), (3, 5004, 12.5, 1)]  # fmt: skip
    assert (fence[1].x, fence[1].y) == (41.53, -70.68)
    (point,) = rally
    assert (point.command, point.frame, point.z, point.mission_type) == (5100, 3, -3.0, 2)
    assert read_plan_extras(write(tmp_path, plan([]), "bare.plan")) == ([], [])
    out = tmp_path / "back.plan"
    write_plan(out, read_plan(write(tmp_path, doc)), fence, rally)
    back = json.loads(out.read_text())
    assert back["geoFence"]["polygons"] == GEOFENCE["polygons"]
    assert back["geoFence"]["circles"] == GEOFENCE["circles"]
    assert back["rallyPoints"]["points"] == RALLY["points"]


@pytest.mark.parametrize(
    ("fence", "want"),
    [
        ({"polygons": [{"polygon": [[41.5, -70.6]]}]},
         r"polygons\[0\]: want a polygon of at least 3"),
        ({"polygons": [{"polygon": [[41.5, -70.6], [1, 2], ["a", 3]]}]},
         r"polygons\[0\]\.polygon\[2\]: want a number or null"),
        ({"circles": [{"circle": {"center": [41.5], "radius": 5}}]},
         r"circles\[0\]\.center: want \[lat, lon\]"),
        ({"circles": "none"}, r"circles\[0\]: want a circle with a center and a radius"),
        ({"polygons": 5}, r"geoFence or rallyPoints malformed"),
    ],
)  # fmt: skip
def test_bad_geofences_say_where(tmp_path, fence, want):
    with pytest.raises(MissionError, match=want):
        read_plan_extras(write(tmp_path, {**plan([]), "geoFence": fence}))
