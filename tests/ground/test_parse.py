"""ground/parse.py: one datagram's messages are exactly pymavlink's, whatever the datagram."""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.campaign import inprocess
from ground.campaign.host import build_vehicle
from ground.campaign.plan import draw_run, run_setup
from ground.campaign.spec import load_campaign
from ground.parse import parse_datagram
from tests.ground.campaign.test_inprocess import DATA

COUNTERS = ("total_bytes_received", "total_packets_received", "total_receive_errors")


def _parser() -> Any:
    mav = mavlink.MAVLink(None)
    mav.robust_parsing = True
    return mav


def _frame(msgid: int, payload: bytes, *, seq: int = 7, flags: int = 0) -> bytes:
    """A MAVLink 2 frame from system 1, component 190, with a good CRC (``flags``: incompat
    flags, no signature appended)."""
    head = bytes((0xFD, len(payload), flags, 0, seq, 1, 190, msgid & 0xFF, (msgid >> 8) & 0xFF,
                  msgid >> 16))  # fmt: skip
    extra = mavlink.mavlink_map[msgid].crc_extra if msgid in mavlink.mavlink_map else 0
    crc = mavlink.x25crc(head[1:] + payload + bytes((extra,))).crc
    return head + payload + struct.pack("<H", crc)


def _same_value(a: Any, b: Any) -> bool:
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(map(_same_value, a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and a == b


def _assert_same(got: list[Any], want: list[Any], what: str) -> None:
    """The same objects: class, and every attribute (fields, raw char fields, buffers, header)."""
    assert [type(m) for m in got] == [type(m) for m in want], f"{what}: the message types differ"
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        gv, wv = dict(vars(g)), dict(vars(w))
        assert gv.keys() == wv.keys(), f"{what}: message {i}: attributes {gv.keys()} {wv.keys()}"
        gh, wh = gv.pop("_header", None), wv.pop("_header", None)
        assert (gh is None) == (wh is None), f"{what}: message {i}: a header on one side only"
        if wh is not None:
            assert vars(gh) == vars(wh), f"{what}: message {i} header: {vars(gh)} {vars(wh)}"
        for name, value in wv.items():
            assert _same_value(gv[name], value), (
                f"{what}: message {i} ({w.get_type()}) {name}: want {value!r} got {gv[name]!r}"
            )


def _compare(datagrams: list[bytes], what: str) -> int:
    """Both parsers through the same datagrams: the same messages, counters and state.

    Returns:
        The messages read.
    """
    fast, slow = _parser(), _parser()
    for j, data in enumerate(datagrams):
        got = parse_datagram(fast, data)
        want = slow.parse_buffer(data) or []
        _assert_same(got, want, f"{what}, datagram {j}")
        for c in COUNTERS:
            assert getattr(fast, c) == getattr(slow, c), f"{what}, datagram {j}: {c}"
        assert bytes(fast.buf[fast.buf_index :]) == bytes(slow.buf[slow.buf_index :]), what
    return int(slow.total_packets_received)


def test_every_message_of_the_dialect_reads_as_pymavlink_reads_it() -> None:
    """Random payloads of every message id, full and cut short (MAVLink 2 drops zeros)."""
    rng = np.random.default_rng(np.random.SeedSequence(20261224))
    ids = sorted(mavlink.mavlink_map)
    frames = []
    for msgid in ids:
        size = mavlink.mavlink_map[msgid].unpacker.size
        for n in (size, int(rng.integers(1, size + 1))):
            frames.append(_frame(msgid, rng.bytes(n), seq=int(rng.integers(256))))
    order = rng.permutation(len(frames))
    datagrams = [b"".join(frames[k] for k in order[i : i + 7]) for i in range(0, len(order), 7)]
    _compare(datagrams, "random payloads")
    fast = _parser()
    msgs = [m for d in datagrams for m in parse_datagram(fast, d)]
    assert len(msgs) == len(frames), f"want {len(frames)} messages got {len(msgs)}"
    bad = [m for m in msgs if isinstance(m, mavlink.MAVLink_bad_data)]
    assert not bad, f"want every random frame read as its message got {bad[:3]}"


@pytest.mark.parametrize(
    "case",
    ["bad crc", "garbage first", "cut at the end", "mavlink 1", "signed flag", "unknown id",
     "longer payload", "empty"],
)  # fmt: skip
def test_what_it_does_not_read_itself_goes_to_pymavlink(case: str) -> None:
    att = _frame(30, bytes(range(28)))
    hud = _frame(74, bytes(range(40, 60)), seq=8)
    if case == "bad crc":
        bad = bytearray(hud)
        bad[12] ^= 0xFF
        datagrams = [att + bytes(bad) + att, att]
    elif case == "garbage first":
        datagrams = [b"\x01\x02garbage" + att + hud, hud]
    elif case == "cut at the end":
        datagrams = [att + hud[:9], hud[9:] + att, att]
    elif case == "mavlink 1":
        v1 = mavlink.MAVLink(None)
        v1.WIRE_PROTOCOL_VERSION = "1.0"
        raw = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(v1, force_mavlink1=True)
        datagrams = [att + bytes(raw) + hud, att]
    elif case == "signed flag":
        datagrams = [att + _frame(74, bytes(20), flags=mavlink.MAVLINK_IFLAG_SIGNED) + att, att]
    elif case == "unknown id":
        datagrams = [att + _frame(60_001, bytes(5)) + hud, hud]
    elif case == "longer payload":
        datagrams = [_frame(30, bytes(range(40))) + hud]
    else:
        datagrams = [b"", att]
    _compare(datagrams, case)


def test_a_vehicle_flight_reads_as_pymavlink_reads_it() -> None:
    """Every datagram an in-process vehicle sends over 30 simulated s (every default stream)."""
    c = load_campaign(DATA / "sensors.toml")
    vehicle = build_vehicle(run_setup(c, draw_run(c, 0)), [inprocess.MemoryEndpoint()],
                            paused=False)  # fmt: skip
    try:
        vehicle.sim.arm()
        vehicle.sim.set_mode("GUIDED")
        vehicle.sim.set_rpm(1500)
        vehicle.sim.set_depth(5.0)
        for _ in range(3000):
            vehicle.step(1)
        endpoint = vehicle.links.endpoints[0]
        assert isinstance(endpoint, inprocess.MemoryEndpoint)
        datagrams = []
        while not endpoint.outbox.empty():
            datagrams.append(endpoint.outbox.get())
    finally:
        vehicle.close()
    read = _compare(datagrams, "a flight")
    assert read > 60 * 30, f"want the telemetry of 30 s got {read} messages"
