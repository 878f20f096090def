"""ground/link.py: the receive thread's datagram reader on a real UDP socket (loopback)."""

from __future__ import annotations

import socket

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.link import Link

WAIT_S = 10.0  # wall bound on one delivery (a loaded machine); normally milliseconds


def _frames(mav: mavlink.MAVLink, n: int) -> bytes:
    hb = mavlink.MAVLink_heartbeat_message(12, 3, 81, 19, 3, 3).pack(mav)
    return hb + b"".join(
        mavlink.MAVLink_attitude_message(i, 0.1 * i, 0.0, 0.0, 0.0, 0.0, 0.0).pack(mav)
        for i in range(n)
    )


def test_every_frame_of_a_datagram_arrives_in_order_and_replies_go_back():
    link = Link("udpin:127.0.0.1:0", source_system=255, source_component=190)
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    peer.settimeout(WAIT_S)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    try:
        with link.subscribe({"HEARTBEAT", "ATTITUDE"}) as sub:
            garbage = b"not mavlink"  # bytes before the first frame: skipped
            peer.sendto(garbage + _frames(mav, 5), ("127.0.0.1", link.local_port))
            got = [sub.get(WAIT_S) for _ in range(6)]
        kinds = [None if m is None else m.get_type() for m in got]
        assert kinds == ["HEARTBEAT"] + ["ATTITUDE"] * 5, f"want HEARTBEAT, 5 ATTITUDE got {kinds}"
        times = [m.time_boot_ms for m in got[1:]]
        assert times == [0, 1, 2, 3, 4], f"want the datagram's order got {times}"
        link.send("ping", time_usec=7, seq=1, target_system=1, target_component=1)
        data, _ = peer.recvfrom(2048)  # the reply went to the datagram's sender
        kinds = [m.get_type() for m in mavlink.MAVLink(None).parse_buffer(data) or []]
        assert kinds == ["PING"], f"want our PING got {kinds} from {data!r}"
        (ping,) = mavlink.MAVLink(None).parse_buffer(data)
        assert ping.time_usec == 7, f"want time_usec 7 got {ping.time_usec}"
    finally:
        link.close()
        peer.close()


def test_a_message_the_client_cannot_handle_is_skipped_and_the_link_goes_on(monkeypatch, caplog):
    link = Link("udpin:127.0.0.1:0", source_system=255, source_component=190)
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    real = Link._dispatch

    def dispatch(self, msg):
        if msg.get_type() == "ATTITUDE" and msg.time_boot_ms % 2:
            raise KeyError("odd")  # a handler that trips on some messages
        real(self, msg)

    monkeypatch.setattr(Link, "_dispatch", dispatch)
    try:
        with link.subscribe({"ATTITUDE"}) as sub:
            for _ in range(2):
                peer.sendto(_frames(mav, 6), ("127.0.0.1", link.local_port))
            got = [sub.get(WAIT_S) for _ in range(6)]
        times = [None if m is None else m.time_boot_ms for m in got]
        assert times == [0, 2, 4, 0, 2, 4], f"want the even ATTITUDEs of both datagrams got {times}"
        assert link.rx_errors == 6, f"want 6 skipped messages counted got {link.rx_errors}"
        said = [r for r in caplog.records if "handling a ATTITUDE" in r.getMessage()]
        assert len(said) == 1, f"want the failure said once got {len(said)}"
        assert "KeyError: 'odd'" in said[0].getMessage(), said[0].getMessage()
    finally:
        link.close()
        peer.close()
