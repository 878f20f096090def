"""sitl/vehicle/auto.py through the MAVLink vehicle in process (no sockets).

AUTO entry, references, events, jumps, home.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.guidance import Point
from autopilot.types import PitchMode, SpeedMode, YawMode
from sitl.geo import GeoPoint, geo_of, ned_of
from tests.sitl.sim_harness import HOME, Harness

ACCEPTED, DENIED, FAILED = 0, 2, 4
AUTO, GUIDED, SURFACE = 3, 4, 9
ORIGIN = GeoPoint(lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg)
DEPTH_M = 2.0
E7_TOL = 2  # 1e-7 deg rounding of lat/lon (2 cm)
F32_E7_TOL = 20  # COMMAND_LONG param5/6 are float32: 4e-6 deg steps at 33 deg
DIST_TOL_M = 1.0
SURFACE_M = 0.5


def wp(north: float, east: float, *, depth: float = DEPTH_M, command: int = 16) -> dict[str, Any]:
    g = geo_of(Point(north=north, east=east), origin=ORIGIN)
    return {"frame": 3, "command": command, "x": round(g.lat_deg * 1e7),
            "y": round(g.lon_deg * 1e7), "z": -depth}  # fmt: skip


LAND = {"frame": 3, "command": 21}
SPEED = {"frame": 2, "command": 178, "param2": 1.2}
SQUARE = [wp(30, 0), wp(30, 30), LAND]


def upload(h: Harness, items: list[dict[str, Any]]) -> int:
    """Upload home + items in one go (the protocol takes them in sequence); the ACK result."""
    h.take()
    h.feed(mavlink.MAVLink_mission_count_message(1, 1, len(items) + 1, 0))
    for seq, item in enumerate([wp(0, 0), *items]):
        fields = {"current": 0, "autocontinue": 1, "param1": 0.0, "param2": 0.0, "param3": 0.0,
                  "param4": 0.0, "x": 0, "y": 0, "z": 0.0, **item}  # fmt: skip
        h.feed(mavlink.MAVLink_mission_item_int_message(
            1, 1, seq, fields["frame"], fields["command"], fields["current"],
            fields["autocontinue"], fields["param1"], fields["param2"], fields["param3"],
            fields["param4"], fields["x"], fields["y"], fields["z"], 0,
        ))  # fmt: skip
    (ack,) = h.take("MISSION_ACK")
    return int(ack.type)


def run(h: Harness, seconds: float, keep: tuple[str, ...] = ()) -> list[Any]:
    """Step ``seconds`` of simulated time; returns the messages of the ``keep`` types."""
    out, left = [], seconds
    while left > 1e-9:
        h.run(min(1.0, left))
        left -= 1.0
        out += [m for m in h.cap.received if m.get_type() in keep]
        h.cap.received.clear()
    return out


def start(h: Harness, items: list[dict[str, Any]] = SQUARE) -> None:
    assert upload(h, items) == mavlink.MAV_MISSION_ACCEPTED
    assert h.command(400, 1).result == ACCEPTED
    assert h.command(176, 1, AUTO).result == ACCEPTED


def texts(msgs: list[Any]) -> list[str]:
    return [m.text for m in msgs if m.get_type() == "STATUSTEXT"]


@pytest.fixture
def h() -> Harness:
    return Harness()


def test_auto_refused_without_a_flyable_mission(h):
    assert h.command(176, 1, AUTO).result == DENIED
    assert "Mode AUTO refused: no mission loaded" in texts(h.take())
    assert upload(h, [SPEED]) == mavlink.MAV_MISSION_ACCEPTED
    assert h.command(176, 1, AUTO).result == DENIED
    assert "Mode AUTO refused: mission has no navigation items" in texts(h.take())
    assert h.core.mode.value == 19


def test_auto_drives_the_depth_heading_and_speed_channels(h):
    start(h, [SPEED, *SQUARE])
    msgs = run(h, 2.0, keep=("NAV_CONTROLLER_OUTPUT", "POSITION_TARGET_GLOBAL_INT",
                             "MISSION_CURRENT"))  # fmt: skip
    sp = h.core.logic.setpoint(h.core.s, h.sim.dt)
    assert (sp.pitch_mode, sp.yaw_mode, sp.speed_mode) == (
        PitchMode.DEPTH, YawMode.HEADING, SpeedMode.SPEED)  # fmt: skip
    assert (sp.depth, sp.speed) == (DEPTH_M, pytest.approx(1.2))
    assert abs(sp.heading) < math.radians(1.0), f"want heading ~0 got {math.degrees(sp.heading)}"
    cur = [m for m in msgs if m.get_type() == "MISSION_CURRENT"][-1]
    assert (cur.seq, cur.total, cur.mission_state) == (2, 4, mavlink.MISSION_STATE_ACTIVE)
    nco = [m for m in msgs if m.get_type() == "NAV_CONTROLLER_OUTPUT"][-1]
    dist = math.hypot(30.0 - h.core.s[6], h.core.s[7])
    assert nco.wp_dist == pytest.approx(dist, abs=DIST_TOL_M), f"want {dist:.1f} got {nco.wp_dist}"
    assert nco.target_bearing in (0, 359), f"want bearing 0 got {nco.target_bearing}"
    assert nco.alt_error == pytest.approx(h.core.s[8] - DEPTH_M, abs=0.1)
    assert abs(nco.xtrack_error) < 0.1
    pt = [m for m in msgs if m.get_type() == "POSITION_TARGET_GLOBAL_INT"][-1]
    target = wp(30, 0)
    assert abs(pt.lat_int - target["x"]) <= E7_TOL
    assert abs(pt.lon_int - target["y"]) <= E7_TOL
    assert pt.alt == pytest.approx(-DEPTH_M)
    assert pt.type_mask & 7 == 0, f"want x/y/z valid in type_mask got {pt.type_mask:#x}"


def test_items_reached_in_order_then_holds_at_the_surface(h):
    start(h)
    msgs = run(h, 120.0, keep=("MISSION_ITEM_REACHED", "STATUSTEXT", "MISSION_CURRENT"))
    assert [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"] == [1, 2, 3]
    want = [
        "Mission: 1 WP",
        "Reached command #1",
        "Mission: 2 WP",
        "Reached command #2",
        "Mission: 3 Land",  # reached: no text (ArduSub's verify_surface says none)
        "Mission complete: holding at the surface",
    ]
    assert texts(msgs) == want, "ArduSub's texts, in order"
    cur = [m for m in msgs if m.get_type() == "MISSION_CURRENT"][-1]
    assert (cur.seq, cur.mission_state) == (3, mavlink.MISSION_STATE_COMPLETE)
    sim = h.core
    assert sim.mode.value == AUTO
    assert sim.s[8] <= SURFACE_M, f"want surfaced got depth {sim.s[8]:.2f} at t={sim.t:.1f}"
    sp = sim.logic.setpoint(sim.s, sim.dt)
    assert (sp.speed_mode, sp.rpm, sp.depth) == (SpeedMode.RPM, 0.0, 0.0)
    assert h.command(300).result == ACCEPTED  # MISSION_START again: from item 1
    run(h, 1.0)
    assert sim.auto.state is not None
    assert sim.auto.state.current == 1
    assert not sim.mission.is_complete


def test_leaving_auto_stops_and_reentering_resumes(h):
    start(h, [SPEED, *SQUARE])
    run(h, 30.0)
    ex = h.core.auto.state
    assert ex is not None
    assert ex.current == 3, f"want on the second leg got {ex}"
    assert h.command(176, 1, GUIDED).result == ACCEPTED
    run(h, 1.0)
    assert not h.core.auto.is_active
    assert not h.core.mission.is_active
    assert h.command(176, 1, AUTO).result == ACCEPTED
    run(h, 0.1)
    ex = h.core.auto.state
    assert ex.current == 3, f"want resumed at item 3 got {ex}"
    assert ex.speed_m_s == pytest.approx(1.2), f"want the mission speed kept got {ex}"
    assert ex.leg_start.north == pytest.approx(h.core.s[6], abs=0.5)


def test_set_current_jumps_while_in_auto(h):
    start(h)
    run(h, 1.0)
    h.feed(mavlink.MAVLink_mission_set_current_message(1, 1, 2))
    run(h, 0.1)
    assert h.core.auto.state.current == 2
    assert h.command(224, 3).result == ACCEPTED
    run(h, 0.1)
    assert h.core.auto.state.current == 3
    assert h.command(224, 9).result == FAILED
    assert h.command(224, 1.5).result == DENIED
    assert h.core.auto.state.current == 3


def reached_at(msgs: list[Any], seq: int) -> Point:
    """Where the vehicle was (its last GLOBAL_POSITION_INT) when item ``seq`` was reached."""
    i = next(i for i, m in enumerate(msgs)
             if m.get_type() == "MISSION_ITEM_REACHED" and m.seq == seq)  # fmt: skip
    fix = [m for m in msgs[:i] if m.get_type() == "GLOBAL_POSITION_INT"][-1]
    return ned_of(fix.lat * 1e-7, fix.lon * 1e-7, origin=ORIGIN)


def assert_near(at: Point, north: float, east: float, what: str, tol: float = 5.0) -> None:
    d = math.hypot(at.north - north, at.east - east)
    assert d <= tol + DIST_TOL_M, (f"want {what} at ({north:g}, {east:g}) (± {tol:g} m) got "
                                   f"({at.north:.1f}, {at.east:.1f})")  # fmt: skip


def param_set(h: Harness, name: str, value: float) -> None:
    h.feed(mavlink.MAVLink_param_set_message(1, 1, name.encode(), value, 2))
    (echo,) = h.take("PARAM_VALUE")
    assert echo.param_value == value, f"want {name} = {value:g} got {echo.param_value}"


def test_a_new_mission_in_auto_flies_on_the_item_it_flies_then_its_next_ones(h):
    """ArduSub's AP_Mission: the loaded command goes on; the next ones are the new mission's."""
    start(h)
    run(h, 25.0)
    assert h.core.auto.state.current == 2, "want it flying to item 2 (30, 30)"
    new = [wp(-30, 0), wp(-30, -30), wp(60, 60), LAND]
    assert upload(h, new) == mavlink.MAV_MISSION_ACCEPTED
    run(h, 0.2)
    assert h.core.auto.state.current == 2, f"want no restart got {h.core.auto.state}"
    target = h.core.auto.reference.target
    assert_near(Point(north=target.north, east=target.east), 30, 30,
                "item 2 flown as it was loaded, not the new item 2", tol=0.01)  # fmt: skip
    (cur,) = [h.sim.message_now(42)]
    assert (cur.seq, cur.total) == (2, 4), f"want the current item kept got {cur}"
    msgs = run(h, 120.0, keep=("MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT"))
    seqs = [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"]
    assert seqs[:2] == [2, 3], f"want item 2, then the new item 3 got {seqs}"
    assert_near(reached_at(msgs, 2), 30, 30, "item 2 reached where it was loaded")
    assert_near(reached_at(msgs, 3), 60, 60, "the new item 3 reached")


def test_a_shorter_mission_finishes_the_item_it_flies_then_completes(h):
    start(h)
    run(h, 25.0)
    assert upload(h, [wp(-30, 0)]) == mavlink.MAV_MISSION_ACCEPTED  # item 2 is past its end
    msgs = run(h, 90.0, keep=("MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT", "STATUSTEXT"))
    assert [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"] == [2]
    assert_near(reached_at(msgs, 2), 30, 30, "item 2 reached where it was loaded")
    assert "Mission complete: holding at the surface" in texts(msgs)
    cur = h.sim.message_now(42)
    assert (cur.total, cur.mission_state) == (1, mavlink.MISSION_STATE_COMPLETE), cur
    assert upload(h, SQUARE) == mavlink.MAV_MISSION_ACCEPTED
    run(h, 1.0)
    assert h.core.mission.is_complete, "want a finished mission to stay finished (ArduSub)"
    assert h.command(300).result == ACCEPTED  # MISSION_START: the new one from item 1
    run(h, 0.2)
    assert h.core.auto.state.current == 1
    assert_near(Point(north=h.core.auto.reference.target.north,
                      east=h.core.auto.reference.target.east), 30, 0, "the new item 1",
                tol=0.01)  # fmt: skip


def test_clearing_a_running_mission_is_refused_and_emptying_it_surfaces(h):
    start(h)
    run(h, 2.0)
    h.take()
    h.feed(mavlink.MAVLink_mission_clear_all_message(1, 1, 0))
    (ack,) = h.take("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ERROR, f"want MAV_MISSION_ERROR got {ack}"
    msgs = run(h, 1.0, keep=("STATUSTEXT",))
    assert "Mission clear refused: mission running (AUTO)" in texts(msgs)
    assert h.core.mode.value == AUTO
    assert len(h.core.mission.items) == 4, "want the mission still stored"
    h.feed(mavlink.MAVLink_mission_count_message(1, 1, 0, 0))  # an empty upload empties it
    (ack,) = h.take("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    msgs = run(h, 1.0, keep=("STATUSTEXT",))
    assert h.core.mode.value == SURFACE
    assert "AUTO ended: no mission loaded; SURFACE" in texts(msgs)
    assert upload(h, SQUARE) == mavlink.MAV_MISSION_ACCEPTED
    h.feed(mavlink.MAVLink_mission_clear_all_message(1, 1, 0))  # not running: cleared
    (ack,) = h.take("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert len(h.core.mission.items) == 1


def test_a_new_mission_resumes_at_the_current_item_or_restarts_with_mis_restart(h):
    start(h)
    run(h, 25.0)
    assert h.command(176, 1, GUIDED).result == ACCEPTED
    assert upload(h, [wp(-30, 0), wp(-30, -30), wp(60, 60), LAND]) == 0
    assert h.core.mission.current_seq == 2, "want the current item kept (ArduSub resumes)"
    assert h.command(176, 1, AUTO).result == ACCEPTED
    run(h, 0.1)
    target = h.core.auto.reference.target
    assert h.core.auto.state.current == 2
    assert_near(Point(north=target.north, east=target.east), -30, -30,
                "the new mission's item 2 (resumed there)", tol=0.01)  # fmt: skip
    assert h.command(176, 1, GUIDED).result == ACCEPTED
    param_set(h, "MIS_RESTART", 1)
    assert h.command(176, 1, AUTO).result == ACCEPTED
    run(h, 0.1)
    assert h.core.auto.state.current == 1, "want MIS_RESTART = 1 to restart at item 1"
    assert h.command(176, 1, GUIDED).result == ACCEPTED
    run(h, 0.1)
    h.feed(mavlink.MAVLink_mission_set_current_message(1, 1, 3))
    assert h.core.mission.current_seq == 3
    assert upload(h, [wp(10, 0), LAND]) == 0  # a stopped mission's item past the new end
    assert h.core.mission.current_seq == 1, "want item 1 when the current one is gone"


def test_an_edited_current_item_is_flown_as_loaded_until_it_is_set_again(h):
    """MAVProxy's ``wp move 1`` on the item flown: AP_Mission flies its loaded copy."""
    start(h)
    run(h, 5.0)
    moved = {"current": 0, "autocontinue": 1, "param1": 0.0, "param2": 0.0, "param3": 0.0,
             "param4": 0.0, **wp(30, -30)}  # fmt: skip
    h.take()
    h.feed(mavlink.MAVLink_mission_write_partial_list_message(1, 1, 1, 1, 0))
    (req,) = h.take("MISSION_REQUEST_INT")
    assert req.seq == 1
    h.feed(mavlink.MAVLink_mission_item_int_message(
        1, 1, 1, moved["frame"], 16, 0, 1, 0, 0, 0, 0, moved["x"], moved["y"], moved["z"], 0,
    ))  # fmt: skip
    (ack,) = h.take("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    run(h, 0.2)
    target = h.core.auto.reference.target
    assert_near(Point(north=target.north, east=target.east), 30, 0,
                "item 1 flown as it was loaded", tol=0.01)  # fmt: skip
    h.feed(mavlink.MAVLink_mission_set_current_message(1, 1, 1))  # set again: loaded afresh
    run(h, 0.2)
    target = h.core.auto.reference.target
    assert_near(Point(north=target.north, east=target.east), 30, -30,
                "item 1 as it now is", tol=0.01)  # fmt: skip


def test_speed_in_auto_sets_the_mission_speed_and_rpm_is_refused(h):
    start(h)
    assert h.command(178, 1, 1.0).result == ACCEPTED
    run(h, 0.1)
    assert h.core.auto.state.speed_m_s == pytest.approx(1.0)
    assert h.core.logic.setpoint(h.core.s, h.sim.dt).speed == pytest.approx(1.0)
    assert h.command(178, 1, -1, 25).result == DENIED
    assert "Rpm refused in AUTO: the mission sets the speed" in texts(h.take())


def test_mission_start_params_and_arming(h):
    assert upload(h, SQUARE) == mavlink.MAV_MISSION_ACCEPTED
    assert h.command(300).result == FAILED
    h.command(400, 1)
    assert h.command(300, 1, 0).result == DENIED
    assert h.command(300, 0, 2).result == DENIED
    assert h.command(300).result == ACCEPTED
    assert h.core.mode.value == AUTO


def test_set_home_moves_home_not_the_vehicle(h):
    lat, lon = HOME.lat_deg + 0.001, HOME.lon_deg
    assert h.command(179, 0, 0, 0, 0, lat, lon, 0).result == ACCEPTED
    msgs = h.take()
    (hp,) = [m for m in msgs if m.get_type() == "HOME_POSITION"]
    assert abs(hp.latitude - round(lat * 1e7)) <= F32_E7_TOL
    assert hp.x == pytest.approx(111.3, abs=0.5), f"want home 111 m north got {hp.x}"
    item0 = h.sim.missions.wire_items(0)[0]
    assert (item0.frame, abs(item0.x - round(lat * 1e7)) <= F32_E7_TOL) == (0, True)
    h.feed(mavlink.MAVLink_command_int_message(
        1, 1, 0, 179, 0, 0, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0))  # fmt: skip
    (ack,) = h.take("COMMAND_ACK")
    assert ack.result == ACCEPTED
    assert h.sim.missions.wire_items(0)[0].x == round(lat * 1e7), "COMMAND_INT: exact"
    run(h, 1.0)
    assert h.sim.snapshot().lat_e7 == round(HOME.lat_deg * 1e7), "the vehicle must not move"
    assert h.command(179, 1).result == ACCEPTED  # current position
    assert h.core.home.lat_deg == pytest.approx(HOME.lat_deg, abs=1e-7)
    assert h.command(179, 0, 0, 0, 0, 95.0, lon, 0).result == DENIED
    h.feed(mavlink.MAVLink_set_home_position_message(
        1, round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0))  # fmt: skip
    assert h.take("HOME_POSITION")
    assert h.core.home.lat_deg == pytest.approx(lat, abs=1e-7)


def test_set_current_and_mission_current_states(h):
    """MISSION_SET_CURRENT sets the core's current item; MISSION_CURRENT reports its state."""
    h.take()
    h.feed(mavlink.MAVLink_mission_current_message(0, 0, 0, 0))  # not a request: ignored
    (empty,) = [m for m in [h.sim.message_now(42)] if m is not None]
    assert empty.mission_state == mavlink.MISSION_STATE_NO_MISSION
    assert upload(h, [wp(30, 0), wp(30, 30), wp(0, 30), LAND]) == 0
    h.feed(mavlink.MAVLink_mission_set_current_message(1, 1, 3))
    (cur,) = h.take("MISSION_CURRENT")
    assert (cur.seq, cur.total, cur.mission_state) == (3, 4, mavlink.MISSION_STATE_NOT_STARTED)
    assert (h.core.mission.current_seq, h.core.mission.current_version) == (3, 1)
    h.feed(mavlink.MAVLink_mission_set_current_message(1, 1, 99))
    assert not h.take("MISSION_CURRENT"), "want no MISSION_CURRENT for an out-of-range seq"
    assert any("out of range" in t.text for t in h.take("STATUSTEXT"))
    assert h.core.mission.current_seq == 3


def test_set_home_delay_and_return_to_launch(h):
    """DO_SET_HOME (here), NAV_DELAY, NAV_RETURN_TO_LAUNCH as QGC writes them."""
    items = [wp(30, 0), {"frame": 2, "command": 179, "param1": 1.0}, wp(30, 80),
             {"frame": 2, "command": 93, "param1": 5.0, "param2": -1.0, "param3": -1.0,
              "param4": -1.0},
             {"frame": 2, "command": 20}]  # fmt: skip
    start(h, items)
    msgs = run(h, 200.0, keep=("MISSION_ITEM_REACHED", "STATUSTEXT", "HOME_POSITION",
                               "GLOBAL_POSITION_INT"))  # fmt: skip
    reached = [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"]
    assert reached == [1, 2, 3, 4, 5], "the DO_SET_HOME (2) too, as ArduSub reports it"
    said = texts(msgs)
    assert said[:3] == ["Mission: 1 WP", "Reached command #1", "Mission: 2 SetHome"], said
    assert said[3].startswith("Home set to "), f"want home set after #1, got {said}"
    assert said[4:] == [
        "Mission: 3 WP",
        "Reached command #3",
        "Mission: 4 Delay",
        "Delaying 5 s",
        "Mission: 5 RTL",
        "Mission complete: holding at the surface",
    ]
    (hp,) = [m for m in msgs if m.get_type() == "HOME_POSITION"]
    assert 25.0 - DIST_TOL_M <= hp.x <= 30.0 + DIST_TOL_M, f"want home ~30 m north got {hp.x:.1f}"
    assert abs(hp.y) <= DIST_TOL_M, f"want home on the first leg got {hp.y:.1f} m east"
    i_home = next(i for i, m in enumerate(msgs) if m.get_type() == "MISSION_ITEM_REACHED"
                  and m.seq == 5)  # fmt: skip
    fixes = [m for m in msgs if m.get_type() == "GLOBAL_POSITION_INT"]
    at_home = [m for m in msgs[:i_home] if m.get_type() == "GLOBAL_POSITION_INT"][-1]
    up = next(m for m in fixes if m.time_boot_ms > at_home.time_boot_ms
              and m.relative_alt >= -SURFACE_M * 1000)  # fmt: skip
    for fix, tol, what in ((at_home, 5.0, "reached"), (up, 5.0 + 15.0, "surfaced")):
        at = ned_of(fix.lat * 1e-7, fix.lon * 1e-7, origin=ORIGIN)
        d = math.hypot(at.north - hp.x, at.east - hp.y)
        assert d <= tol, (
            f"want {what} within {tol} m of home got {d:.1f} m at t={fix.time_boot_ms / 1000} s"
        )
    sim = h.core
    assert sim.s[8] <= SURFACE_M, f"want surfaced got {sim.s[8]:.2f} m at t={sim.t:.1f}"
    assert sim.mission.is_complete


def test_jump_repeats_a_leg_over_mavlink(h):
    items = [wp(30, 0), wp(30, 30), {"frame": 2, "command": 177, "param1": 1.0, "param2": 1.0},
             LAND]  # fmt: skip
    start(h, items)
    msgs = run(h, 300.0, keep=("MISSION_ITEM_REACHED", "MISSION_CURRENT"))
    assert [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"] == [1, 2, 1, 2, 4]
    assert 3 not in {m.seq for m in msgs if m.get_type() == "MISSION_CURRENT"}, (
        "a DO_JUMP is never the current item"
    )


def test_jump_beyond_the_mission_is_refused_at_upload(h):
    items = [wp(30, 0), {"frame": 2, "command": 177, "param1": 3.0, "param2": 1.0}]
    h.take()
    assert upload(h, items) == mavlink.MAV_MISSION_INVALID_PARAM1
    assert h.sim.missions.wire_items(0)[1:] == (), "want the previous (empty) mission kept"


GUIDED_LIMITS = {"frame": 2, "command": 222, "param1": 40.0}
GUIDED_ON = {"frame": 2, "command": 92, "param1": 1.0}
POSITION_ONLY = 0x0DF8  # SET_POSITION_TARGET type_mask: x/y/z used, the rest ignored


def companion_goto(h: Harness, north: float, east: float, depth: float) -> None:
    """What a companion computer sends in GUIDED: SET_POSITION_TARGET_GLOBAL_INT, a place."""
    t = wp(north, east, depth=depth)
    h.feed(mavlink.MAVLink_set_position_target_global_int_message(
        0, 1, 1, 6, POSITION_ONLY, t["x"], t["y"], -depth, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip


def test_nav_guided_enable_hands_auto_to_a_companion_until_its_limit(h):
    start(h, [GUIDED_LIMITS, GUIDED_ON, wp(30, 0), LAND])
    msgs = run(h, 1.0, keep=("STATUSTEXT", "MISSION_CURRENT", "HEARTBEAT"))
    assert "Guided enabled: 40 s" in texts(msgs)
    sim = h.core
    assert (sim.mode.value, sim.logic.nav_guided, sim.logic.in_guided) == (AUTO, True, True)
    cur = [m for m in msgs if m.get_type() == "MISSION_CURRENT"][-1]
    assert (cur.seq, cur.mission_state) == (2, mavlink.MISSION_STATE_ACTIVE)
    companion_goto(h, -20.0, 40.0, 3.0)
    msgs = run(h, 20.0, keep=("STATUSTEXT", "POSITION_TARGET_GLOBAL_INT", "HEARTBEAT"))
    assert not [m for m in texts(msgs) if "ignored" in m], texts(msgs)
    assert sim.guided.is_active, "want the companion's goto flown"
    assert sim.mode.value == AUTO, "want it flown in AUTO"
    assert {m.custom_mode for m in msgs if m.get_type() == "HEARTBEAT"} == {AUTO}
    pt = [m for m in msgs if m.get_type() == "POSITION_TARGET_GLOBAL_INT"][-1]
    want = wp(-20.0, 40.0)
    assert abs(pt.lat_int - want["x"]) <= E7_TOL, "want the companion's target echoed"
    assert abs(pt.lon_int - want["y"]) <= E7_TOL, "want the companion's target echoed"
    assert pt.alt == pytest.approx(-3.0)
    assert sim.s[7] > 5.0, f"want it heading east for the target got east {sim.s[7]:.1f} m"
    msgs = run(h, 25.0, keep=("MISSION_ITEM_REACHED", "STATUSTEXT"))
    assert [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"][:1] == [2]
    assert "Guided limit reached: 40 s" in texts(msgs)
    assert not sim.logic.nav_guided, "want the mission back in charge"
    assert not sim.guided.is_active, "want the companion's goto ended"
    assert sim.auto.state.current == 3
    target = sim.auto.reference.target
    assert (target.north, target.east) == (pytest.approx(30.0, abs=0.01), pytest.approx(0.0))
    companion_goto(h, -20.0, 40.0, 3.0)
    h.run(0.1)
    assert any("ignored in AUTO" in m for m in texts(h.take())), "want AUTO's refusal again"


def test_nav_guided_takes_a_reposition_without_a_mode_change_and_a_jump_ends_it(h):
    start(h, [GUIDED_ON, wp(30, 0), LAND])
    run(h, 1.0)
    t = wp(40.0, 40.0)
    ack = h.command(192, -1, 0, 0, 0, t["x"] * 1e-7, t["y"] * 1e-7, -4.0)  # no CHANGE_MODE flag
    assert ack.result == ACCEPTED, "want DO_REPOSITION taken in AUTO handed over"
    assert h.core.guided.is_active
    assert h.core.mode.value == AUTO
    mission_speed = h.core.auto.state.speed_m_s
    assert h.command(178, 1, 1.0).result == ACCEPTED
    assert h.core.auto.state.speed_m_s == mission_speed, "want the goto's speed, not the mission's"
    run(h, 5.0)
    assert h.core.logic.nav_guided, "want no limit: still handed over"
    h.feed(mavlink.MAVLink_mission_set_current_message(1, 1, 2))
    run(h, 0.2)
    assert not (h.core.logic.nav_guided)
    assert not (h.core.guided.is_active)
    assert h.core.auto.state.current == 2
    assert h.command(192, -1, 0, 0, 0, t["x"] * 1e-7, t["y"] * 1e-7, -4.0).result == DENIED


COMPANION_PLAN = Path(__file__).resolve().parents[3] / "ground" / "data" / "companion.waypoints"


def plan_items(path: Path) -> list[dict[str, Any]]:
    """A WPL file's items 1..n about this harness's home (its places kept north/east of home)."""
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    home = loader.wp(0)
    at = GeoPoint(lat_deg=home.x, lon_deg=home.y)
    items = []
    for i in range(1, loader.count()):
        w = loader.wp(i)
        item = {"frame": w.frame, "command": w.command, "param1": w.param1,
                "param2": w.param2, "param3": w.param3, "param4": w.param4, "z": w.z}  # fmt: skip
        if w.x or w.y:
            p = ned_of(w.x, w.y, origin=at)
            item |= {k: v for k, v in wp(p.north, p.east, depth=-w.z).items() if k in "xy"}
        items.append(item)
    return items


def test_the_documented_companion_mission_flies_as_docs_missions_says(h):
    """ground/data/companion.waypoints (docs/missions.md): wp 1, 120 s handed over, wp 4."""
    start(h, plan_items(COMPANION_PLAN))
    msgs = run(h, 150.0, keep=("MISSION_ITEM_REACHED", "STATUSTEXT"))
    assert texts(msgs)[:5] == [
        "Mission: 1 WP",
        "Reached command #1",
        "Mission: 2 GuidedLimits",
        "Mission: 3 GuidedEnable",
        "Guided enabled: 120 s, 2..30 m deep, 200 m",
    ]
    t0 = h.core.auto.state.loiter_start_s
    assert t0 is not None, "want the hand-over begun"
    companion_goto(h, 150.0, 60.0, 6.0)  # 60 m east of where it began, shallower
    msgs = run(h, t0 + 119.0 - h.core.t, keep=("MISSION_ITEM_REACHED",))
    assert msgs == [], "want it still handed over 119 s in"
    depth = h.core.s[8]
    assert abs(depth - 6.0) < 0.3, (
        f"want the companion's 6 m (± 0.3) got {depth:.2f} at t={h.core.t}"
    )
    msgs = run(h, 6.0, keep=("MISSION_ITEM_REACHED", "STATUSTEXT"))
    reached = [m for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"]
    assert [m.seq for m in reached][:1] == [3], f"want the hand-over reached got {texts(msgs)}"
    assert "Guided limit reached: 120 s" in texts(msgs)
    msgs = run(h, 200.0, keep=("MISSION_ITEM_REACHED",))
    assert [m.seq for m in msgs] == [4, 5], "want waypoint 4, then the surface"


def test_a_partial_write_in_auto_edits_the_mission_it_flies_without_restarting(h):
    """MAVProxy's ``wp move 2``: the edited waypoint is flown where it now is; no restart."""
    start(h)
    msgs = run(h, 5.0, keep=("STATUSTEXT",))
    assert h.core.auto.state.current == 1
    h.take()
    h.feed(mavlink.MAVLink_mission_write_partial_list_message(1, 1, 2, 2, 0))
    (req,) = h.take("MISSION_REQUEST_INT")
    assert req.seq == 2
    moved = {"current": 0, "autocontinue": 1, "param1": 0.0, "param2": 0.0, "param3": 0.0,
             "param4": 0.0, **wp(60, 30)}  # fmt: skip
    h.feed(
        mavlink.MAVLink_mission_item_int_message(
            1, 1, 2, moved["frame"], 16, 0, 1, 0, 0, 0, 0, moved["x"], moved["y"], moved["z"], 0
        )
    )
    (ack,) = h.take("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    msgs = run(h, 0.2, keep=("STATUSTEXT",))
    assert "Flight plan received" in texts(msgs) + texts(h.take())
    assert h.core.auto.state.current == 1, "want it still flying to item 1, not restarted"
    msgs = run(h, 120.0, keep=("MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT"))
    i2 = next(i for i, m in enumerate(msgs) if m.get_type() == "MISSION_ITEM_REACHED"
              and m.seq == 2)  # fmt: skip
    fix = [m for m in msgs[:i2] if m.get_type() == "GLOBAL_POSITION_INT"][-1]
    at = ned_of(fix.lat * 1e-7, fix.lon * 1e-7, origin=ORIGIN)
    d = math.hypot(at.north - 60.0, at.east - 30.0)
    assert d <= 5.0 + DIST_TOL_M, f"want item 2 reached at its new place got {d:.1f} m away"
