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


class _Capture:
    """An endpoint that keeps the datagrams it is asked to send."""

    class spec:  # noqa: N801 - stands in for EndpointSpec
        url = "udpout:127.0.0.1:9"

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def send(self, data: bytes, addr: object) -> None:
        self.sent.append(data)


def _held_link() -> tuple[object, _Capture]:
    from sitl.mavlink.link import Link
    from sitl.mavlink.streams import StreamTable

    cap = _Capture()
    link = Link(cap, ("127.0.0.1", 9), ids=Ids(1, 1), streams=StreamTable(0.01, available={0}))
    return link, cap


def _attitudes(n: int) -> list:
    return [mavlink.MAVLink_attitude_message(i, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0) for i in range(n)]


def test_held_telemetry_leaves_in_full_datagrams_with_the_same_bytes_in_the_same_order():
    from sitl.mavlink.framing import MAX_BATCH_BYTES

    plain, plain_cap = _held_link()
    held, held_cap = _held_link()
    held.holding = True
    for _ in range(40):  # 40 steps of 3 messages
        plain.send_all(_attitudes(3))
        held.send_all(_attitudes(3))
    assert len(plain_cap.sent) == 40, f"want one datagram a step got {len(plain_cap.sent)}"
    full = len(held_cap.sent)
    assert all(len(d) > MAX_BATCH_BYTES - 40 for d in held_cap.sent), (
        f"want only full datagrams before the flush got sizes {[len(d) for d in held_cap.sent]}"
    )
    held.flush()
    sizes = [len(d) for d in held_cap.sent]
    assert max(sizes) <= MAX_BATCH_BYTES, f"want <= {MAX_BATCH_BYTES} bytes got {max(sizes)}"
    assert len(held_cap.sent) == full + 1, f"want the rest in one datagram got {sizes[full:]}"
    assert b"".join(held_cap.sent) == b"".join(plain_cap.sent), "bytes or order differ"
    held.flush()
    assert len(held_cap.sent) == full + 1, "a second flush sent something"


def test_a_reply_takes_the_held_telemetry_with_it_and_never_overtakes_it():
    link, cap = _held_link()
    link.holding = True
    link.send_all(_attitudes(2))
    assert cap.sent == [], f"want nothing sent while held got {len(cap.sent)} datagrams"
    link.send(mavlink.MAVLink_command_ack_message(400, 0))
    parser = mavlink.MAVLink(None)
    got = [m.get_type() for d in cap.sent for m in parser.parse_buffer(d) or []]
    assert got == ["ATTITUDE", "ATTITUDE", "COMMAND_ACK"], f"want telemetry then ACK got {got}"


def test_hold_applies_to_links_made_later_and_releasing_it_sends_what_waits():
    links, addr = _linkset()
    links.hold(True)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.settimeout(5.0)
        s.sendto(frame(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), encoder()), addr)
        _poll_all(links)
        (link,) = links.links
        assert link.holding, "a link made while held does not hold"
        link.send_all(_attitudes(2))
        links.hold(False)
        data, _ = s.recvfrom(65535)
    got = [m.get_type() for m in mavlink.MAVLink(None).parse_buffer(data) or []]
    assert got == ["ATTITUDE", "ATTITUDE"], f"want both held messages got {got}"
    links.close()


def _attitude_values(n: int) -> list:
    return [(mavlink.MAVLINK_MSG_ID_ATTITUDE, (i, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)) for i in range(n)]


def test_wire_values_leave_as_their_messages_would_held_or_not_sequence_numbers_shared():
    for holding in (False, True):
        objects, objects_cap = _held_link()
        values, values_cap = _held_link()
        objects.holding = values.holding = holding
        for _ in range(100):  # past a sequence-number wrap, several full datagrams
            objects.send_all(_attitudes(3))
            values.send_values(_attitude_values(3))
            objects.send(mavlink.MAVLink_command_ack_message(400, 0))
            values.send(mavlink.MAVLink_command_ack_message(400, 0))
        objects.flush()
        values.flush()
        assert values_cap.sent == objects_cap.sent, f"holding {holding}: datagrams differ"


def test_a_signed_link_signs_wire_values():
    from sitl.mavlink.link import Link
    from sitl.mavlink.streams import StreamTable

    cap = _Capture()
    link = Link(cap, ("127.0.0.1", 9), ids=Ids(1, 1), streams=StreamTable(0.01, available={0}),
                signing_key=KEY)  # fmt: skip
    link.send_values(_attitude_values(2))
    strict = mavlink.MAVLink(None)
    strict.signing.secret_key = KEY
    got = [m for d in cap.sent for m in strict.parse_buffer(d) or []]
    assert [m.get_type() for m in got] == ["ATTITUDE", "ATTITUDE"], f"got {got}"
    assert all(m.get_signed() for m in got), "want every frame signed with the key"
    assert [m.time_boot_ms for m in got] == [0, 1]
