"""ground/review_mission.py: a recording's mission as a timeline in ``remus-ground review``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from autopilot import mission_executor as mx
from autopilot.guidance import Point
from ground import review as rv
from ground.review_events import RunEvent
from ground.review_mission import mission_of, render_mission
from sitl.core import simulation
from sitl.recording import Recorder
from tests.ground.synthetic_runs import record_guided

DT_S = 0.01


def ev(t: float, text: str) -> RunEvent:
    return RunEvent(t_s=t, level="INFO", text=text)


EVENTS = [  # the texts of a flight: a speed item, two waypoints (one passed), a jump, a loiter
    ev(0.0, "Mission: 1 ChangeSpeed"), ev(0.0, "Mission: 2 WP"),
    ev(40.0, "Reached command #2"), ev(40.0, "Mission: 3 WP"),
    ev(81.5, "Missed waypoint #3 by 6.2 m"), ev(81.5, "Mission: 4 Jump 1/1"),
    ev(81.5, "Mission: 2 WP"), ev(120.0, "Reached command #2"),
    ev(120.0, "Mission: 5 LoitTurns"), ev(200.0, "Mission: 6 Land"),
    ev(260.0, "Mission complete: holding at the surface"),
    ev(100.0, "mode GUIDED"),  # anything else is not the mission's
]  # fmt: skip


def test_each_item_begun_is_a_row_and_a_navigation_item_is_done_when_the_next_begins():
    got = mission_of(EVENTS)
    want = [(1, "ChangeSpeed", 0.0, math.nan, math.nan, False),
            (2, "WP", 0.0, 40.0, math.nan, True),
            (3, "WP", 40.0, 81.5, 6.2, False),
            (4, "Jump 1/1", 81.5, math.nan, math.nan, False),
            (2, "WP", 81.5, 120.0, math.nan, True),
            (5, "LoitTurns", 120.0, 200.0, math.nan, False),
            (6, "Land", 200.0, 260.0, math.nan, False)]  # fmt: skip
    assert len(got) == len(want), f"want {len(want)} rows got {got}"
    for row, (seq, item, began, done, missed, reached) in zip(got, want, strict=True):
        assert (row.seq, row.item, row.reached) == (seq, item, reached), row
        assert row.began_s == began, row
        assert row.done_s == pytest.approx(done, nan_ok=True), row
        assert row.missed_m == pytest.approx(missed, nan_ok=True), row


def test_an_item_still_flown_at_the_end_has_no_end_and_no_mission_no_rows():
    (row,) = mission_of([ev(5.0, "Mission: 1 LoitUnlim")])
    assert (row.seq, row.item, row.began_s) == (1, "LoitUnlim", 5.0)
    assert math.isnan(row.done_s), f"want no end while it is flown got {row}"
    assert mission_of([ev(1.0, "mode AUTO"), ev(2.0, "Reached command #1")]) == []
    table = render_mission(mission_of(EVENTS))
    line = next(x for x in table.splitlines() if "missed by 6.2 m" in x)
    assert line.split()[:5] == ["3", "WP", "40.00", "81.50", "41.50"], f"got {line!r}"


def _recording(path: Path, events: list[RunEvent]) -> Path:
    rec = Recorder.open(path, metadata={"test": "mission"})
    for e in events:
        rec.event(e.t_s, e.text, level=e.level)
    for k in range(200):
        record_guided(rec, k * DT_S, depth_m=5.0, depth_sp_m=5.0)
    rec.close()
    return path


def test_review_prints_the_mission_and_its_json_has_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _recording(tmp_path / "auto.rrd", EVENTS)
    assert rv.main_review([str(path)]) == 0
    out = capsys.readouterr().out
    assert "mission: each item as it began" in out, out
    assert "LoitTurns" in out, out
    assert rv.main_review([str(path), "--json"]) == 0
    (doc,) = json.loads(capsys.readouterr().out)
    assert [r["seq"] for r in doc["mission"]] == [1, 2, 3, 4, 2, 5, 6]
    assert doc["mission"][0]["done_s"] is None, "want null where the table prints '-'"
    assert doc["mission"][2]["missed_m"] == pytest.approx(6.2)


def test_the_vehicles_own_texts_make_the_timeline(tmp_path: Path) -> None:
    """A recorded AUTO flight of the core: what the vehicle says is what review reads."""
    path = tmp_path / "flight.rrd"
    sim = simulation(recorder=Recorder.open(path, metadata={"test": "mission"}))
    items = [mx.ChangeSpeed(speed_m_s=1.5), mx.Waypoint(position=Point(north=40.0, east=0.0),
                                                         depth=3.0), mx.Surface()]  # fmt: skip
    sim.set_mission(items)
    sim.arm()
    assert sim.set_mode("AUTO").ok
    while not sim.mission.is_complete and sim.t < 200.0:
        sim.step(100)
    sim.step(10)
    sim.close()
    rows = rv.review_run(path).mission
    assert [(r.seq, r.item) for r in rows] == [(1, "ChangeSpeed"), (2, "WP"), (3, "Land")]
    assert rows[1].reached, "want waypoint 2 said reached"
    assert rows[2].done_s == pytest.approx(sim.t, abs=60.0), f"want Land done got {rows[2]}"
    assert rows[1].began_s < rows[1].done_s == rows[2].began_s, rows
