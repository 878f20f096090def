"""sitl/mavlink/link.py: per-datagram garbage counting, the per-peer parse budget, signing."""

from __future__ import annotations

import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.addressing import Ids
from sitl.mavlink.endpoints import UdpEndpoint, parse_url
from sitl.mavlink.link import MAX_PARSE_PER_STEP, LinkSet
from tests.sitl.reliability import encoder, frame

pytestmark = [pytest.mark.integration, pytest.mark.timeout(30)]

KEY = bytes(range(32))


def _linkset(**kw) -> tuple[LinkSet, tuple[str, int]]:
    ep = UdpEndpoint(parse_url("udpin:127.0.0.1:0"))
    return LinkSet([ep], ids=Ids(1, 1), dt=0.01, available={0}, **kw), ep.local_address


def _poll_all(links: LinkSet) -> list:
    out, end = [], time.monotonic() + 0.5
    while time.monotonic() < end:
        out += links.poll()
        time.sleep(0.01)
    return out


def test_truncated_frame_does_not_swallow_the_next_datagram_and_counts_once():
    links, addr = _linkset()
    good = frame(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), encoder())
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for data in (good[:7], good, b"\x00" * 100 + b"\xfd", good):
            s.sendto(data, addr)
        got = _poll_all(links)
    assert [m.get_type() for _, m in got] == ["HEARTBEAT", "HEARTBEAT"]
    assert links.rejected == 2, f"want 2 rejected datagrams got {links.rejected}"
    links.close()


def test_a_peer_over_its_budget_is_dropped_and_counted_not_parsed():
    links, addr = _linkset()
    good = frame(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), encoder())
    n = 3 * MAX_PARSE_PER_STEP
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for _ in range(n):
            s.sendto(good, addr)
        time.sleep(0.1)
        first = links.poll()
    assert len(first) == MAX_PARSE_PER_STEP, f"want {MAX_PARSE_PER_STEP} parsed got {len(first)}"
    assert links.dropped == n - MAX_PARSE_PER_STEP
    links.close()


def test_signing_refuses_unsigned_and_counts_it_and_signs_what_it_sends():
    links, addr = _linkset(signing_key=KEY)
    hb = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.sendto(frame(hb, encoder()), addr)
        s.sendto(frame(hb, encoder(signing_key=KEY)), addr)
        got = _poll_all(links)
        assert len(got) == 1
        assert links.badsig == 1
        assert links.rejected == 0
        links.broadcast(hb)
        s.settimeout(2)
        data = s.recv(65535)
    strict = mavlink.MAVLink(None)
    strict.signing.secret_key = KEY
    msgs = strict.parse_buffer(data)
    assert msgs, "want our HEARTBEAT accepted by a strict receiver"
    assert msgs[0].get_signed(), "want our HEARTBEAT signed with the key"
    links.close()
