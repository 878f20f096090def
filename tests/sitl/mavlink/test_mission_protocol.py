"""The mission protocol state machine, driven end to end with encoded MAVLink and no sockets."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.mission_executor import ChangeSpeed, Surface, Waypoint
from sitl.geo import Home
from sitl.mavlink.addressing import Ids
from sitl.mavlink.mission_items import WireItem
from sitl.mavlink.mission_protocol import MissionProtocol
from sitl.vehicle.events import Severity

SURVEY = Path(__file__).resolve().parents[3] / "ground" / "data" / "survey.waypoints"
HOME = Home(lat_deg=41.524, lon_deg=-70.671, alt_m=0.0)
GCS = (255, 190)
OTHER = (245, 190)
RETRY_S = 1.0
POSITION_TOL_E7 = 1  # 1e-7 deg: float lat/lon round to the nearest int on the wire
FLOAT32_TOL_E7 = 50  # legacy MISSION_ITEM carries lat/lon as float32: ~4e-6 deg (0.4 m) at 41 deg


class Wire:
    """Encode as the sender, decode as the receiver: what a UDP link would do, without one."""

    def __init__(self) -> None:
        self.vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.clients: dict[tuple[int, int], mavlink.MAVLink] = {}

    def _codec(self, src: tuple[int, int]) -> mavlink.MAVLink:
        if src not in self.clients:
            self.clients[src] = mavlink.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
        return self.clients[src]

    def send(self, proto: MissionProtocol, msg, *, src=GCS, t=0.0) -> list:
        decoded = self._codec(src).decode(bytearray(msg.pack(self._codec(src))))
        return [self.back(reply) for reply in proto.handle(decoded, t)]

    def back(self, msg):
        rx = mavlink.MAVLink(None)
        return rx.decode(bytearray(msg.pack(self.vehicle)))


def new_proto(**kw) -> MissionProtocol:
    return MissionProtocol(ids=Ids(1, 1), max_depth_m=100.0, home=HOME, **kw)


def survey_items() -> list[WireItem]:
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    loader.load(str(SURVEY))
    return [WireItem.from_message(loader.wp(i)) for i in range(loader.count())]


def upload(wire: Wire, proto: MissionProtocol, items: list[WireItem], *, src=GCS, t=0.0,
           mission_type: int = 0):  # fmt: skip
    """Answer every request until the ACK; returns the ACK (or the last reply)."""
    count = mavlink.MAVLink_mission_count_message(1, 1, len(items), mission_type)
    replies = wire.send(proto, count, src=src)
    for _ in range(len(items) + 1):
        reply = replies[0]
        if reply.get_type() != "MISSION_REQUEST_INT":
            return replies
        assert (reply.target_system, reply.target_component) == src
        replies = wire.send(proto, items[reply.seq].to_int_message((1, 1)), src=src, t=t)
    return replies


def download(wire: Wire, proto: MissionProtocol, mission_type=0, *, src=GCS) -> list[WireItem]:
    (count,) = wire.send(proto, mavlink.MAVLink_mission_request_list_message(1, 1, mission_type),
                         src=src)  # fmt: skip
    assert count.get_type() == "MISSION_COUNT"
    assert (count.target_system, count.target_component) == src
    items = []
    for seq in range(count.count):
        msg = mavlink.MAVLink_mission_request_int_message(1, 1, seq, mission_type)
        (item,) = wire.send(proto, msg, src=src)
        assert item.get_type() == "MISSION_ITEM_INT"
        assert item.seq == seq
        assert (item.target_system, item.target_component) == src
        items.append(WireItem.from_message(item))
    ack = mavlink.MAVLink_mission_ack_message(1, 1, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    assert wire.send(proto, ack, src=src) == []
    return items


def said(proto: MissionProtocol) -> list[str]:
    """The texts the protocol has for the operator since the last call (severities dropped)."""
    return [text for _, text in proto.take_texts()]


def assert_same_items(want: list[WireItem], got: list[WireItem], tol_e7=POSITION_TOL_E7) -> None:
    assert len(got) == len(want), f"want {len(want)} items got {len(got)}"
    for w, g in zip(want, got, strict=True):
        assert (g.seq, g.frame, g.command) == (w.seq, w.frame, w.command), f"item {w.seq}"
        assert abs(g.x - w.x) <= tol_e7, f"want {w} got {g}"
        assert abs(g.y - w.y) <= tol_e7, f"want {w} got {g}"
        for name in ("param1", "param2", "param3", "param4", "z"):
            assert getattr(g, name) == pytest.approx(getattr(w, name)), f"item {w.seq} {name}"


def test_mavwp_survey_upload_is_accepted_and_typed():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    (ack,) = upload(wire, proto, items)
    assert ack.get_type() == "MISSION_ACK"
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert (ack.target_system, ack.target_component) == GCS
    typed = proto.items  # seq 1..n: home (item 0) is the vehicle's
    assert len(typed) == len(items) - 1
    assert isinstance(typed[0], ChangeSpeed)
    assert isinstance(typed[-1], Surface)
    waypoints = [it for it in typed if isinstance(it, Waypoint)]
    assert len(waypoints) == 5
    assert all(10.0 <= wp.depth <= 20.0 for wp in waypoints), [wp.depth for wp in waypoints]
    assert proto.version == 1


def test_round_trip_upload_download_equal_with_home_as_item_0():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    got = download(wire, proto)
    assert_same_items(items[1:], got[1:])
    assert got[0].x == round(HOME.lat_deg * 1e7)
    assert got[0].y == round(HOME.lon_deg * 1e7)


def test_legacy_mission_request_answers_mission_item_in_degrees():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    (item,) = wire.send(proto, mavlink.MAVLink_mission_request_message(1, 1, 2, 0))
    assert item.get_type() == "MISSION_ITEM"
    assert item.x == pytest.approx(items[2].x * 1e-7, abs=1e-6)


def test_legacy_mission_item_upload_switches_to_legacy_requests():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    (req,) = wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    kinds = []
    for item in items:
        (req,) = wire.send(proto, item.to_float_message((1, 1)))
        kinds.append(req.get_type())
    assert kinds[:-1] == ["MISSION_REQUEST"] * (len(items) - 1), kinds
    assert req.get_type() == "MISSION_ACK"
    assert req.type == mavlink.MAV_MISSION_ACCEPTED
    assert_same_items(items[1:], download(wire, proto)[1:], tol_e7=FLOAT32_TOL_E7)


def _bad(items: list[WireItem], index: int, /, **changes) -> list[WireItem]:
    fields = {name: getattr(items[index], name) for name in WireItem.__slots__}
    fields.update(changes)
    out = list(items)
    out[index] = WireItem(**fields)
    return out


BAD_CASES = {
    "wrong seq": ({"seq": 5}, mavlink.MAV_MISSION_INVALID_SEQUENCE),
    "wrong mission_type": ({"mission_type": 2}, mavlink.MAV_MISSION_INVALID),
    "NaN acceptance radius": ({"param2": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM2),
    "above the surface": ({"z": 3.0}, mavlink.MAV_MISSION_INVALID_PARAM7),
    "beyond max depth": ({"z": -150.0}, mavlink.MAV_MISSION_INVALID_PARAM7),
    "NaN depth": ({"z": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM7),
    "terrain frame": ({"frame": 10}, mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
    "unsupported command": ({"command": 22}, mavlink.MAV_MISSION_UNSUPPORTED),
}


@pytest.mark.parametrize("case", BAD_CASES)
def test_malformed_upload_ends_with_error_and_keeps_previous_mission(case):
    changes, want = BAD_CASES[case]
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    assert said(proto) == ["Flight plan received"], "want ArduPilot's text for a mission"
    before, version = proto.items, proto.version
    replies = upload(wire, proto, _bad(items, 3, **changes))
    ack = replies[0]
    assert ack.get_type() == "MISSION_ACK", f"want MISSION_ACK got {ack}"
    assert ack.type == want, f"want {want} got {ack}"
    text = said(proto)
    assert text, "want a text for the operator"
    assert "item" in text[0], f"want a text naming the item, got {text}"
    assert not proto.is_busy
    assert proto.items == before
    assert proto.version == version
    assert_same_items(items[1:], download(wire, proto)[1:])


def test_unsupported_item_statustext_names_the_command():
    wire, proto = Wire(), new_proto()
    upload(wire, proto, _bad(survey_items(), 4, command=22))
    assert proto.take_texts() == [(Severity.WARNING, "Mission item 4 NAV_TAKEOFF unsupported")]


def test_nan_in_an_ignored_param_is_accepted():
    wire, proto = Wire(), new_proto()
    (ack,) = upload(wire, proto, _bad(survey_items(), 3, param4=math.nan))  # NAV_WAYPOINT yaw
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED


def test_unanswered_request_is_retried_then_cancelled():
    wire, proto = Wire(), new_proto(retry_s=RETRY_S)
    items = survey_items()
    upload(wire, proto, items)
    (req,) = wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, 3, 0), t=10.0)
    assert req.seq == 0
    assert proto.poll(10.0 + 0.5 * RETRY_S) == [], "want no retry before retry_s"
    retry = [wire.back(m) for m in proto.poll(10.0 + RETRY_S)]
    assert [(m.get_type(), m.seq, m.target_system) for m in retry] == [
        ("MISSION_REQUEST_INT", 0, GCS[0])
    ]
    # answering the retry makes progress; then silence until the transfer is cancelled
    (req,) = wire.send(proto, items[0].to_int_message((1, 1)), t=11.2)
    assert req.seq == 1
    k, t, sent = 0, 11.2, []
    while proto.is_busy and t < 30.0:
        k += 1
        t = 11.2 + 0.1 * k  # sim time = k * dt, never accumulated
        sent += [wire.back(m) for m in proto.poll(t)]
    requests = [m for m in sent if m.get_type() == "MISSION_REQUEST_INT"]
    acks = [m for m in sent if m.get_type() == "MISSION_ACK"]
    assert len(requests) == proto.max_retries
    assert all(m.seq == 1 for m in requests)
    assert acks
    assert acks[0].type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert t == pytest.approx(11.2 + (proto.max_retries + 1) * RETRY_S, abs=0.15), f"at t={t}"
    assert_same_items(items[1:], download(wire, proto)[1:])


def test_repeated_item_is_ignored_and_next_re_requested():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    wire.send(proto, items[0].to_int_message((1, 1)))
    (req,) = wire.send(proto, items[1].to_int_message((1, 1)))
    (again,) = wire.send(proto, items[1].to_int_message((1, 1)))
    assert (req.seq, again.seq, again.get_type()) == (2, 2, "MISSION_REQUEST_INT")
    assert proto.is_busy


def test_lost_final_ack_is_resent_on_repeat_of_last_item():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    (ack,) = wire.send(proto, items[-1].to_int_message((1, 1)))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert proto.version == 1


def test_second_count_same_client_restarts_other_client_denied():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    wire.send(proto, items[0].to_int_message((1, 1)))
    (req,) = wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    assert req.get_type() == "MISSION_REQUEST_INT"
    assert req.seq == 0
    denied = wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, 2, 0), src=OTHER)
    assert denied[0].type == mavlink.MAV_MISSION_DENIED
    assert (denied[0].target_system, denied[0].target_component) == OTHER
    clear = wire.send(proto, mavlink.MAVLink_mission_clear_all_message(1, 1, 0), src=OTHER)
    assert clear[0].type == mavlink.MAV_MISSION_DENIED
    # the other client may still download (from the stored mission) while the upload runs
    assert len(download(wire, proto, src=OTHER)) == 1
    (ack,) = upload(wire, proto, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED


def test_clear_all_leaves_home_only():
    wire, proto = Wire(), new_proto()
    upload(wire, proto, survey_items())
    (ack,) = wire.send(proto, mavlink.MAVLink_mission_clear_all_message(1, 1, 0))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert len(download(wire, proto)) == 1
    assert proto.items == ()
    assert proto.version == 2


def test_fence_and_rally_answered_and_stored():
    wire, proto = Wire(), new_proto()
    for mtype in (1, 2):
        assert download(wire, proto, mtype) == []
    rally = WireItem(seq=0, frame=3, command=mavlink.MAV_CMD_NAV_RALLY_POINT, x=415250000,
                     y=-706700000, z=0.0, mission_type=2)  # fmt: skip
    (ack,) = upload_typed(wire, proto, [rally], mission_type=2)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert ack.mission_type == 2
    assert_same_items([rally], download(wire, proto, 2))
    assert proto.version == 0, "a rally upload must not touch the mission"
    (bad,) = wire.send(proto, mavlink.MAVLink_mission_request_list_message(1, 1, 7))
    assert bad.type == mavlink.MAV_MISSION_UNSUPPORTED


def upload_typed(wire, proto, items, *, mission_type):
    (req,) = wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, len(items), mission_type))
    for item in items:
        assert req.get_type() == "MISSION_REQUEST_INT"
        assert req.mission_type == mission_type
        (req,) = wire.send(proto, item.to_int_message((1, 1)))
    return [req]


def test_messages_for_another_vehicle_are_ignored():
    wire, proto = Wire(), new_proto()
    assert wire.send(proto, mavlink.MAVLink_mission_request_list_message(2, 1, 0)) == []
    assert wire.send(proto, mavlink.MAVLink_mission_request_list_message(1, 5, 0)) == []
    assert len(wire.send(proto, mavlink.MAVLink_mission_request_list_message(1, 0, 0))) == 1


def test_client_ack_cancels_upload_and_keeps_mission():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    cancel = mavlink.MAVLink_mission_ack_message(1, 1, mavlink.MAV_MISSION_OPERATION_CANCELLED, 0)
    assert wire.send(proto, cancel) == []
    assert not proto.is_busy
    assert proto.version == 1


def _fence_items(polygon: list[tuple[float, float]], *, count: float | None = None) -> list:
    """An inclusion polygon (lat/lon deg), as QGC uploads a fence (mission type 1)."""
    n = float(len(polygon)) if count is None else count
    return [WireItem(seq=i, frame=0, command=mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                     param1=n, x=round(lat * 1e7), y=round(lon * 1e7), mission_type=1)
            for i, (lat, lon) in enumerate(polygon)]  # fmt: skip


def test_a_fence_upload_becomes_zones_and_a_broken_one_keeps_the_last():
    from sitl.geo import ned_of

    wire, proto = Wire(), new_proto()
    square = [(41.523, -70.672), (41.523, -70.670), (41.525, -70.670), (41.525, -70.672)]
    assert upload(wire, proto, _fence_items(square), mission_type=1)[0].type == 0
    assert proto.fence_version == 1
    (zone,) = proto.fence
    assert zone.inclusion
    want = ned_of(*square[2], origin=HOME)
    assert (zone.vertices[2].north, zone.vertices[2].east) == pytest.approx((want.north, want.east))
    broken = _fence_items(square[:3], count=4.0)  # says 4 vertices, has 3
    (ack,) = upload(wire, proto, broken, mission_type=1)
    assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM1
    assert proto.fence == (zone,), "want the previous fence kept"
    assert "want 4 (>= 3) vertices of one polygon in a row" in said(proto)[0]
    clear = mavlink.MAVLink_mission_clear_all_message(1, 1, 1)
    assert wire.send(proto, clear)[0].type == 0
    assert (proto.fence, proto.fence_version) == ((), 2)


def write_partial(wire: Wire, proto: MissionProtocol, start: int, items: list[WireItem], *,
                  mission_type: int = 0, src=GCS):  # fmt: skip
    """MAVProxy's partial write: MISSION_WRITE_PARTIAL_LIST, then answer each request."""
    msg = mavlink.MAVLink_mission_write_partial_list_message(
        1, 1, start, start + len(items) - 1, mission_type
    )
    replies = wire.send(proto, msg, src=src)
    for _ in range(len(items) + 1):
        reply = replies[0]
        if reply.get_type() != "MISSION_REQUEST_INT":
            return replies
        item = items[reply.seq - start]
        replies = wire.send(proto, item.to_int_message((1, 1)), src=src)
    return replies


def _moved(item: WireItem, *, seq: int, north_e7: int) -> WireItem:
    return WireItem(**{**{f: getattr(item, f) for f in WireItem.__slots__}, "seq": seq,
                       "x": item.x + north_e7})  # fmt: skip


def test_partial_write_replaces_items_in_place_and_keeps_the_mission():
    """MAVProxy's ``wp move 3``: one item rewritten, the others and the count unchanged."""
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    said(proto)
    version, typed = proto.version, proto.items
    moved = _moved(items[3], seq=3, north_e7=1000)
    (ack,) = write_partial(wire, proto, 3, [moved])
    assert (ack.get_type(), ack.type) == ("MISSION_ACK", mavlink.MAV_MISSION_ACCEPTED), ack
    assert said(proto) == ["Flight plan received"]
    assert proto.version == version + 1, "want the stored mission changed"
    got = download(wire, proto)
    assert_same_items([*items[1:3], moved, *items[4:]], got[1:])
    assert proto.items[:2] == typed[:2], "want the items before it unchanged"
    assert proto.items[3:] == typed[3:], "want the items after it unchanged"
    assert proto.items[2] != typed[2], "want the typed item 3 moved too"


def test_partial_write_appends_at_the_end_and_checks_jumps_against_the_new_length():
    wire, proto = Wire(), new_proto()
    items = survey_items()
    upload(wire, proto, items)
    n = len(items)
    jump = WireItem(seq=n, frame=2, command=177, param1=float(n), param2=1.0)  # to itself
    (ack,) = write_partial(wire, proto, n, [jump])
    assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM1, "want a jump to itself refused"
    extra = _moved(items[-2], seq=n, north_e7=500)
    (ack,) = write_partial(wire, proto, n, [extra])
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert len(download(wire, proto)) == n + 1, "want one item appended"


@pytest.mark.parametrize(("start", "end"), [(9, 9), (2, 9), (4, 3)])
def test_partial_write_beyond_the_list_is_rejected_with_ardupilots_text(start, end):
    wire, proto = Wire(), new_proto()
    items = survey_items()  # 8 items: 0..7; 8 appends
    upload(wire, proto, items)
    said(proto)
    msg = mavlink.MAVLink_mission_write_partial_list_message(1, 1, start, end, 0)
    (ack,) = wire.send(proto, msg)
    assert (ack.get_type(), ack.type) == ("MISSION_ACK", mavlink.MAV_MISSION_ERROR), ack
    assert said(proto) == ["Flight plan update rejected"]
    assert not proto.is_busy


def test_partial_write_while_an_upload_runs_is_denied():
    wire, proto = Wire(), new_proto()
    wire.send(proto, mavlink.MAVLink_mission_count_message(1, 1, 3, 0), src=OTHER)
    msg = mavlink.MAVLink_mission_write_partial_list_message(1, 1, 0, 0, 0)
    (ack,) = wire.send(proto, msg)
    assert ack.type == mavlink.MAV_MISSION_DENIED
    assert proto.is_busy, "want the other client's upload going on"
