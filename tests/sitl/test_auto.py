"""AUTO end to end over UDP: a real ``python -m sitl --speedup max`` flies the survey mission.

The client is plain pymavlink on loopback. Every wait is in simulated time (time_boot_ms of the
vehicle's messages), with a wall-time bound per wait (``sitl_client.WALL_TIMEOUT_S``).
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest
from pymavlink import mavutil, mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.sitl_client import REPO, WALL_TIMEOUT_S, stop_process

pytestmark = pytest.mark.integration
ML = mavutil.mavlink
SURVEY = REPO / "ground" / "data" / "survey.waypoints"
#: The survey file's home (its item 0), heading north along the first leg.
HOME = "41.524,-70.671,0,0"
M_PER_DEG_LAT = 0.011131884502145034 * 1e7  # ArduPilot's flat-earth scaling

ACCEPTANCE_M = 5.0  # the survey's param2 on every waypoint
FIX_TOL_M = 0.05  # GLOBAL_POSITION_INT lat/lon: 1e-7 deg (1.1 cm) steps, flat-earth scale
TURN_SETTLE_S = 20.0  # simulated s after a waypoint switch before cross-track is judged
XTRACK_TOL_M = 1.0
DEPTH_TOL_M = 0.5
SPEED_M_S, SPEED_TOL_M_S = 1.5, 0.1
SURFACE_DEPTH_M = 0.5
MISSION_SIM_S = 450.0  # budget for the whole survey (it takes about 340 s)
#: A reply's window (simulated s from the latest time the client has read). The client reads
#: behind the vehicle when it is starved of CPU: at ~1500x real time a 20 s window is 13 ms
#: of wall time, which a loaded 2-core machine can take from it. A reply comes at once.
TRANSFER_SIM_S = 600.0


@dataclass(frozen=True, slots=True)
class Fix:
    """One GLOBAL_POSITION_INT, in metres north/east of home."""

    t: float
    north: float
    east: float
    depth: float


@dataclass
class Flight:
    """What the client saw while the vehicle flew the mission."""

    fixes: list[Fix] = field(default_factory=list)
    reached: list[tuple[int, Fix]] = field(default_factory=list)  # seq, last fix before it
    do_items: list[int] = field(default_factory=list)  # the do-items reached
    xtrack: list[tuple[float, int, float]] = field(default_factory=list)  # t, current seq, m
    speeds: list[tuple[float, float]] = field(default_factory=list)  # t, VFR_HUD airspeed
    current: int = 0
    complete_at: float | None = None


class _Writer:
    """The file pymavlink's ``*_send`` methods write to: one datagram to the vehicle."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock, self.peer = sock, None

    def write(self, buf: bytes) -> None:
        assert self.peer is not None, "no datagram from the vehicle yet"
        self.sock.sendto(buf, self.peer)


class Client:
    """A raw-socket MAVLink client of a ``--speedup max`` SITL (fast enough not to drop).

    ``t`` is the latest simulated time seen (time_boot_ms); STATUSTEXTs collect in ``texts``.
    """

    def __init__(self, *extra: str) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self._writer = _Writer(self.sock)
        self.mav = mavlink.MAVLink(self._writer, srcSystem=255, srcComponent=190)
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._queue: list[Any] = []
        self.t, self.texts = 0.0, []
        self.log = tempfile.TemporaryFile()  # noqa: SIM115 (closed in close())
        port = self.sock.getsockname()[1]
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sitl", "--no-record", "--no-params", "--speedup", "max",
             "--out", f"udpout:127.0.0.1:{port}", *extra],
            cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)), stdout=subprocess.DEVNULL,
            stderr=self.log,
        )  # fmt: skip

    def recv(self) -> Any:
        """The next message (None after 0.2 s wall of silence)."""
        while not self._queue:
            try:
                data, self._writer.peer = self.sock.recvfrom(65535)
            except TimeoutError:
                return None
            self._queue = [m for m in self._parser.parse_buffer(data) or []
                           if m.get_type() != "BAD_DATA"]  # fmt: skip
        msg = self._queue.pop(0)
        tb = getattr(msg, "time_boot_ms", None)
        if tb is not None:
            self.t = max(self.t, tb / 1000.0)
        if msg.get_type() == "STATUSTEXT":
            self.texts.append(msg.text)
        return msg

    def heartbeat(self) -> Any:
        return first(self, {"HEARTBEAT"}, sim_s=TRANSFER_SIM_S)

    def command(self, command: int, *params: float) -> int | None:
        p = [*params, *[0.0] * (7 - len(params))]
        self.mav.command_long_send(1, 1, command, 0, *p)
        return first(self, {"COMMAND_ACK"}, lambda m: m.command == command).result

    def arm(self) -> int | None:
        return self.command(400, 1)

    def set_mode(self, number: int) -> int | None:
        return self.command(176, 1, number)

    def statustext_containing(self, needle: str) -> str | None:
        found = [t for t in self.texts if needle in t]
        if found:
            return found[0]
        return first(self, {"STATUSTEXT"}, lambda m: needle in m.text).text

    def log_tail(self) -> str:
        self.log.seek(0)
        return self.log.read().decode(errors="replace")[-2000:]

    def close(self) -> None:
        stop_process(self.proc)
        self.sock.close()
        self.log.close()


def to_ned(lat_e7: float, lon_e7: float) -> tuple[float, float]:
    lat0, lon0 = 41.524, -70.671
    north = (lat_e7 * 1e-7 - lat0) * M_PER_DEG_LAT
    east = (lon_e7 * 1e-7 - lon0) * M_PER_DEG_LAT * math.cos(math.radians(lat0))
    return north, east


def survey_items() -> list[Any]:
    loader = mavwp.MAVWPLoader()
    loader.load(str(SURVEY))
    return [loader.wp(i) for i in range(loader.count())]


def item_int(wp: Any, *, seq: int | None = None, command: int | None = None) -> dict[str, Any]:
    scale = 1e7 if wp.frame in (0, 3, 5, 6) else 1.0
    return {"seq": wp.seq if seq is None else seq, "frame": wp.frame,
            "command": wp.command if command is None else command, "current": 0,
            "autocontinue": 1, "param1": wp.param1, "param2": wp.param2, "param3": wp.param3,
            "param4": wp.param4, "x": round(wp.x * scale), "y": round(wp.y * scale), "z": wp.z,
            "mission_type": 0}  # fmt: skip


def stream(v: Client, sim_s: float) -> Iterator[Any]:
    """Every message for the next ``sim_s`` simulated seconds (bounded in wall time too)."""
    t_end, wall_end = v.t + sim_s, time.monotonic() + WALL_TIMEOUT_S
    while v.t <= t_end and time.monotonic() < wall_end:
        msg = v.recv()
        if msg is not None:
            yield msg
        if v.proc.poll() is not None:
            raise AssertionError(f"sitl exited: {v.log_tail()}")


def first(v: Client, kinds: set[str], cond: Callable[[Any], bool] = lambda m: True, *,
          sim_s: float = TRANSFER_SIM_S) -> Any:  # fmt: skip
    """The first message of one of ``kinds`` satisfying ``cond`` within ``sim_s``."""
    for msg in stream(v, sim_s):
        if msg.get_type() in kinds and cond(msg):
            return msg
    raise AssertionError(f"want one of {sorted(kinds)} within {sim_s} s got none at t={v.t:.2f}")


def _not_stale(m: Any) -> bool:
    """At max speed-up a retried request can bring a second ACCEPTED after an upload."""
    return m.get_type() != "MISSION_ACK" or m.type != ML.MAV_MISSION_ACCEPTED


def upload(v: Client, items: list[dict[str, Any]]) -> Any:
    """Answer MISSION_REQUEST(_INT) from ``items`` (by requested seq) until the MISSION_ACK."""
    v.mav.mission_count_send(1, 1, len(items), 0)
    kinds = {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}
    sent: set[int] = set()
    while True:
        msg = first(v, kinds, lambda m: len(items) - 1 in sent or _not_stale(m))
        if msg.get_type() == "MISSION_ACK":
            return msg
        v.mav.mission_item_int_send(1, 1, **items[msg.seq])
        sent.add(msg.seq)


def download(v: Client) -> list[Any]:
    v.mav.mission_request_list_send(1, 1, 0)
    count = first(v, {"MISSION_COUNT"}).count
    got = []
    for seq in range(count):
        v.mav.mission_request_int_send(1, 1, seq, 0)
        got.append(first(v, {"MISSION_ITEM_INT"}, lambda m, s=seq: m.seq == s))
    v.mav.mission_ack_send(1, 1, ML.MAV_MISSION_ACCEPTED, 0)
    return got


def quiet_streams(v: Client) -> None:
    """Only what the checks need, so nothing is dropped at max speed-up."""
    v.mav.request_data_stream_send(1, 1, 0, 0, 0)  # every group off
    for msgid, hz in ((33, 10), (62, 10), (74, 2), (42, 2), (2, 2)):
        v.mav.command_long_send(1, 1, 511, 0, msgid, 1e6 / hz, 0, 0, 0, 0, 0)


@pytest.fixture
def sub() -> Iterator[Client]:
    v = Client("--home", HOME)
    try:
        v.heartbeat()
        quiet_streams(v)
        yield v
    finally:
        v.close()


def fly(v: Client) -> Flight:
    """Upload the survey, arm, AUTO; record until the mission is complete at the surface."""
    wps = survey_items()
    ack = upload(v, [item_int(wp) for wp in wps])
    assert ack.type == ML.MAV_MISSION_ACCEPTED, f"want MISSION_ACK ACCEPTED got {ack.type}"
    assert v.arm() == ML.MAV_RESULT_ACCEPTED
    assert v.set_mode(3) == ML.MAV_RESULT_ACCEPTED, f"AUTO refused: {v.texts[-3:]}"
    f = Flight()
    fix = None
    for msg in stream(v, MISSION_SIM_S):
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            fix = Fix(v.t, *to_ned(msg.lat, msg.lon), -msg.relative_alt / 1000.0)
            f.fixes.append(fix)
        elif kind == "MISSION_ITEM_REACHED":
            if wps[msg.seq].command == ML.MAV_CMD_DO_CHANGE_SPEED:
                f.do_items.append(msg.seq)  # reached as AUTO starts, as ArduSub reports it
                continue
            assert fix is not None, f"want a fix before waypoint {msg.seq} was reached"
            f.reached.append((msg.seq, fix))
            f.current = msg.seq + 1
        elif kind == "NAV_CONTROLLER_OUTPUT":
            f.xtrack.append((v.t, f.current, msg.xtrack_error))
        elif kind == "VFR_HUD":
            f.speeds.append((v.t, msg.airspeed))
        elif kind == "MISSION_CURRENT":
            f.current = max(f.current, msg.seq)
            if msg.mission_state == ML.MISSION_STATE_COMPLETE:
                f.complete_at = v.t
                break
    return f


def _legs(f: Flight, wps: list[Any]) -> Iterator[tuple[int, float, float]]:
    """(seq, leg start t, leg end t) for the waypoint legs 2..6."""
    t_of = {seq: fix.t for seq, fix in f.reached}
    start = f.fixes[0].t
    for seq in range(2, 7):
        yield seq, (t_of[seq - 1] if seq > 2 else start), t_of[seq]


def test_survey_flown_in_auto(sub):
    wps = survey_items()
    f = fly(sub)
    seqs = [seq for seq, _ in f.reached]
    assert f.do_items == [1], f"want the speed item reached too got {f.do_items}"
    assert seqs == [2, 3, 4, 5, 6, 7], f"want MISSION_ITEM_REACHED 2..7 in order got {seqs}"
    for seq, fix in f.reached[:-1]:
        n, e = to_ned(wps[seq].x * 1e7, wps[seq].y * 1e7)
        d = math.hypot(fix.north - n, fix.east - e)
        assert d <= ACCEPTANCE_M + FIX_TOL_M, (
            f"wp {seq}: want <= {ACCEPTANCE_M} (+ {FIX_TOL_M}) m got {d:.3f} m at t={fix.t}"
        )
    for seq, t0, t1 in _legs(f, wps):
        a = to_ned(wps[seq - 1].x * 1e7, wps[seq - 1].y * 1e7) if seq > 2 else (0.0, 0.0)
        b = to_ned(wps[seq].x * 1e7, wps[seq].y * 1e7)
        settled = [x for x in f.fixes if t0 + TURN_SETTLE_S <= x.t <= t1]
        assert settled, f"leg {seq}: no fix after the turn settled ({t0:.1f}..{t1:.1f} s)"
        worst = max(settled, key=lambda x: abs(_cross_track(a, b, x)))
        got = abs(_cross_track(a, b, worst))
        assert got <= XTRACK_TOL_M, (
            f"leg to {seq}: want cross-track <= {XTRACK_TOL_M} m got {got:.2f} m at t={worst.t:.1f}"
        )
        nco = [abs(x) for t, cur, x in f.xtrack if cur == seq and t0 + TURN_SETTLE_S <= t <= t1]
        assert max(nco) <= XTRACK_TOL_M, f"leg to {seq}: NAV_CONTROLLER_OUTPUT xtrack {max(nco)}"
        _check_leg_depth(f, seq, t0, t1, want=-wps[seq].z, before=-wps[seq - 1].z)
        speed = [u for t, u in f.speeds if t0 + TURN_SETTLE_S <= t <= t1]
        bad = [u for u in speed if abs(u - SPEED_M_S) > SPEED_TOL_M_S]
        assert not bad, f"leg to {seq}: want {SPEED_M_S} (± {SPEED_TOL_M_S}) m/s got {bad[:3]}"
    t7, fix7 = f.reached[-1][1].t, f.reached[-1][1]
    assert fix7.depth <= SURFACE_DEPTH_M + 0.1, f"NAV_LAND: want surfaced got {fix7.depth} at {t7}"
    assert f.complete_at is not None, f"want MISSION_CURRENT COMPLETE got none by t={sub.t:.1f}"
    assert "Mission complete: holding at the surface" in sub.texts
    hb = first(sub, {"HEARTBEAT"})
    assert hb.custom_mode == 3, f"want AUTO (3) after the mission got {hb.custom_mode}"


def _cross_track(a: tuple[float, float], b: tuple[float, float], x: Fix) -> float:
    alpha = math.atan2(b[1] - a[1], b[0] - a[0])
    return -(x.north - a[0]) * math.sin(alpha) + (x.east - a[1]) * math.cos(alpha)


def _check_leg_depth(f: Flight, seq: int, t0: float, t1: float, *, want: float,
                     before: float) -> None:  # fmt: skip
    """Depth within tolerance on the leg: all of it, or once reached when the depth changes."""
    leg = [x for x in f.fixes if t0 <= x.t <= t1]
    if seq > 2 and want == before:
        on = leg
    else:
        i = next((i for i, x in enumerate(leg) if abs(x.depth - want) <= DEPTH_TOL_M), None)
        assert i is not None, f"leg to {seq}: want depth {want} (± {DEPTH_TOL_M}) m never reached"
        on = leg[i:]
    worst = max(on, key=lambda x: abs(x.depth - want))
    assert abs(worst.depth - want) <= DEPTH_TOL_M, (
        f"leg to {seq}: want depth {want} (± {DEPTH_TOL_M}) m "
        f"got {worst.depth:.2f} at t={worst.t:.1f}"
    )


def _same_as_file(got: list[Any], wps: list[Any]) -> None:
    assert len(got) == len(wps), f"want {len(wps)} items got {len(got)}"
    home = got[0]
    assert (home.seq, home.frame, home.command) == (0, 0, 16), (
        f"item 0: want home frame 0 got {home}"
    )
    assert (home.x, home.y) == (415240000, -706710000), f"item 0: want the home position got {home}"
    for g, w in zip(got[1:], wps[1:], strict=True):
        want = item_int(w)
        fields = ("seq", "frame", "command", "param1", "param2", "param3", "param4", "x", "y", "z")
        diff = {k: (want[k], getattr(g, k)) for k in fields if getattr(g, k) != want[k]}
        assert not diff, f"item {w.seq}: want == got, differing (want, got): {diff}"


def test_round_trip_and_refusals_over_udp(sub):
    assert sub.set_mode(3) == ML.MAV_RESULT_DENIED
    assert sub.statustext_containing("Mode AUTO refused: no mission loaded")
    wps = survey_items()
    assert upload(sub, [item_int(wp) for wp in wps]).type == ML.MAV_MISSION_ACCEPTED
    _same_as_file(download(sub), wps)
    assert sub.command(300) == ML.MAV_RESULT_FAILED  # MISSION_START disarmed, as ArduSub
    assert sub.command(300, 2, 0) == ML.MAV_RESULT_DENIED  # first item not supported


def test_bad_transfers_keep_the_previous_mission(sub):
    wps = survey_items()
    assert upload(sub, [item_int(wp) for wp in wps]).type == ML.MAV_MISSION_ACCEPTED
    # out of sequence: answer the request for item 1 with item 3
    sub.mav.mission_count_send(1, 1, 4, 0)
    kinds = {"MISSION_REQUEST_INT", "MISSION_ACK"}
    req = first(sub, kinds, _not_stale)
    assert (req.get_type(), req.seq) == ("MISSION_REQUEST_INT", 0), f"got {req}"
    sub.mav.mission_item_int_send(1, 1, **item_int(wps[0]))
    req = first(sub, kinds, lambda m: m.get_type() == "MISSION_ACK" or m.seq == 1)
    assert req.get_type() == "MISSION_REQUEST_INT", f"want a request for item 1 got {req}"
    sub.mav.mission_item_int_send(1, 1, **item_int(wps[3]))
    ack = first(sub, {"MISSION_ACK"}, _not_stale)
    assert ack.type == ML.MAV_MISSION_INVALID_SEQUENCE, f"want INVALID_SEQUENCE got {ack.type}"
    _same_as_file(download(sub), wps)
    # malformed: an item an AUV cannot fly (NAV_TAKEOFF) in an otherwise good upload
    bad = [item_int(wp) for wp in wps]
    bad[3] = item_int(wps[3], command=ML.MAV_CMD_NAV_TAKEOFF)
    ack = upload(sub, bad)
    assert ack.type == ML.MAV_MISSION_UNSUPPORTED, f"want UNSUPPORTED got {ack.type}"
    assert sub.statustext_containing("NAV_TAKEOFF"), (
        f"want a STATUSTEXT naming the item: {sub.texts}"
    )
    _same_as_file(download(sub), wps)
    # and the intact mission still flies: AUTO accepted
    assert sub.arm() == ML.MAV_RESULT_ACCEPTED
    assert sub.command(300) == ML.MAV_RESULT_ACCEPTED
    hb = first(sub, {"HEARTBEAT"}, lambda m: m.custom_mode == 3)
    assert hb.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED
