"""MAVLink 2 framing of outgoing messages, the same bytes as pymavlink's ``pack``, cheaper.

pymavlink's ``msg.pack(mav)`` builds the payload with one precompiled ``struct`` call and then
frames it generically: a header object, a bytearray grown three times, a CRC object, two more
``struct`` calls (about 12 us per message on a slow machine, as much as encoding it). Here the
message's own ``pack`` still builds the payload (so every field, array and string is handled
exactly as pymavlink does), and the framing is one cached header ``struct``, one CRC call and
two concatenations (the dialect is MAVLink 2's). Signed links keep pymavlink's framing.
``tests/sitl/mavlink/test_framing.py`` checks the bytes equal pymavlink's for every message the
vehicle streams.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from pymavlink.generator.mavcrc import x25crc

#: MAVLink 2 header after the magic byte: len, incompat, compat, seq, sysid, compid, msgid.
_HEADER = struct.Struct("<BBBBBBHB")
_CRC = struct.Struct("<H")
MAGIC_V2 = b"\xfd"
#: Largest datagram a telemetry batch fills (bytes): one Ethernet frame, unfragmented
#: (1500 MTU - 20 IP - 8 UDP header).
MAX_BATCH_BYTES = 1472

Framer = Callable[..., bytes]
_FRAMERS: dict[int, Framer] = {}


def _crc16(data: bytes) -> int:
    """CRC-16/MCRF4XX (X.25) of ``data``, pymavlink's (fastcrc when installed)."""
    return int(x25crc(data).crc)


def _framer(msgid: int) -> Framer:
    """The framing of one message id: called by the message's ``pack`` with its payload."""

    def frame(mav: Any, crc_extra: int, payload: bytes, force_mavlink1: bool = False) -> bytes:
        body = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 trims trailing zeros
        head = _HEADER.pack(len(body), 0, 0, mav.seq, mav.srcSystem, mav.srcComponent,
                            msgid & 0xFFFF, msgid >> 16)  # fmt: skip
        framed = head + body
        return MAGIC_V2 + framed + _CRC.pack(_crc16(framed + bytes((crc_extra,))))

    return frame


def pack(msg: Any, mav: Any) -> bytes:
    """``msg.pack(mav)``: the same bytes, framed cheaply when the link does not sign.

    Args:
        msg: A pymavlink message (its ``pack`` builds the payload).
        mav: The link's ``MAVLink`` object (sequence number, ids, signing state).

    Returns:
        The wire frame (MAVLink 2; pymavlink's own for a signed link).
    """
    if mav.signing.sign_outgoing:
        return bytes(msg.pack(mav))
    msgid = msg.get_msgId()  # not msg.id: a field of that name shadows it (BATTERY_STATUS)
    framer = _FRAMERS.get(msgid)
    if framer is None:
        framer = _FRAMERS[msgid] = _framer(msgid)
    slot = msg.__dict__
    slot["_pack"] = framer  # shadows the generic framing for this one call
    try:
        return bytes(msg.pack(mav))
    finally:
        del slot["_pack"]


def batches(frames: list[bytes]) -> list[bytes]:
    """Frames joined into datagrams of at most ``MAX_BATCH_BYTES`` (a longer frame alone).

    UDP keeps datagram boundaries and every MAVLink parser reads several frames from one
    datagram (ArduPilot's own UDP links send them so).
    """
    out: list[bytes] = []
    group: list[bytes] = []
    size = 0
    for f in frames:
        if group and size + len(f) > MAX_BATCH_BYTES:
            out.append(b"".join(group))
            group, size = [], 0
        group.append(f)
        size += len(f)
    if group:
        out.append(b"".join(group))
    return out
