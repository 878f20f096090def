"""MAVLink 2 framing of outgoing messages, the same bytes as pymavlink's ``pack``, cheaper.

Telemetry never builds a pymavlink message: an encoder returns the message's *wire values*
(``Values``: the fields in the order of the pymavlink class's constructor, arrays as
sequences, ``char`` arrays as bytes; trailing fields left out take the constructor's
defaults, as MAVLink 2 extensions do), and ``frame`` packs them with the dialect's own
precompiled payload ``struct`` (``unpacker``), one cached header ``struct`` and one CRC call
(``fastcrc``, pymavlink's own CRC backend, called directly). pymavlink stays the definition of
every wire format: the field order on the wire, the array lengths, the defaults and
``crc_extra`` are read from its message classes when a message id is first framed.
``message`` builds the pymavlink object from the same values where something needs one
(REQUEST_MESSAGE replies, signed links, tests). Objects (replies) are framed by ``pack``: the
message's own ``pack`` builds the payload and this module frames it. Signed links keep
pymavlink's framing. ``tests/sitl/mavlink/test_framing.py`` checks the bytes equal pymavlink's
for every message the vehicle streams.
"""

from __future__ import annotations

import inspect
import struct
from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

from fastcrc.crc16 import mcrf4xx
from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: A message's wire values: its fields in the constructor's order (``framing`` docstring).
Values = tuple[Any, ...]
#: MAVLink 2 header after the magic byte: len, incompat, compat, seq, sysid, compid, msgid.
_HEADER = struct.Struct("<BBBBBBHB")
_CRC = struct.Struct("<H")
MAGIC_V2 = b"\xfd"
#: Largest datagram a telemetry batch fills (bytes): one Ethernet frame, unfragmented
#: (1500 MTU - 20 IP - 8 UDP header).
MAX_BATCH_BYTES = 1472

Framer = Callable[..., bytes]
#: Frames a message's wire values: (values, seq, sysid, compid) -> the frame.
WireFramer = Callable[[Values, int, int, int], bytes]
_FRAMERS: dict[int, Framer] = {}
_WIRE_FRAMERS: dict[int, WireFramer] = {}
_NO_DEFAULT = inspect.Parameter.empty


def message_class(msgid: int) -> Any:
    """The dialect's message class of an id (KeyError: no such message)."""
    return mavlink.mavlink_map[msgid]


def _wire_order(cls: Any) -> tuple[Callable[[Values], Sequence[Any]] | None, Values]:
    """(constructor-order values -> payload struct arguments, None if the same; defaults).

    The defaults hold one entry per field (``inspect.Parameter.empty`` where there is none);
    the reorder flattens arrays (all but ``char`` ones) as pymavlink's ``pack`` does.
    """
    names = list(cls.fieldnames)
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    if [p.name for p in params] != names:
        raise TypeError(f"{cls.msgname}: constructor arguments are not its fields")
    defaults = tuple(p.default for p in params)
    types = dict(zip(names, cls.fieldtypes, strict=True))
    wire = zip(cls.ordered_fieldnames, cls.array_lengths, strict=True)
    plan = [(names.index(n), 0 if types[n] == "char" else length) for n, length in wire]
    if any(length for _, length in plan):

        def flat(v: Values) -> list[Any]:
            out: list[Any] = []
            for i, length in plan:
                if length:
                    out.extend(v[i][j] for j in range(length))
                else:
                    out.append(v[i])
            return out

        return flat, defaults
    perm = [i for i, _ in plan]
    if perm == list(range(len(names))):
        return None, defaults
    return itemgetter(*perm), defaults


def _framed(payload: bytes, seq: int, sysid: int, compid: int, msgid: int, extra: bytes) -> bytes:
    """The unsigned MAVLink 2 frame of a payload (``extra``: the message's crc_extra byte)."""
    body = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 trims trailing zeros
    head = _HEADER.pack(len(body), 0, 0, seq, sysid, compid, msgid & 0xFFFF, msgid >> 16) + body
    return MAGIC_V2 + head + _CRC.pack(mcrf4xx(head + extra))


def wire_framer(msgid: int) -> WireFramer:
    """The framer of one message id's wire values, built from the dialect on first use.

    The frame is unsigned MAVLink 2, byte for byte what pymavlink's ``pack`` gives.

    Raises:
        KeyError: The dialect has no such message.
    """
    framer = _WIRE_FRAMERS.get(msgid)
    if framer is not None:
        return framer
    cls = message_class(msgid)
    order, defaults = _wire_order(cls)
    n = len(defaults)
    payload_pack, extra = cls.unpacker.pack, bytes((cls.crc_extra,))

    def complete(v: Values) -> Values:
        if len(v) > n or any(d is _NO_DEFAULT for d in defaults[len(v) :]):
            raise TypeError(f"{cls.msgname}: want {n} values got {len(v)}")
        return v + defaults[len(v) :]

    def framed(v: Values, seq: int, sysid: int, compid: int) -> bytes:
        if len(v) != n:
            v = complete(v)
        payload = payload_pack(*v) if order is None else payload_pack(*order(v))
        return _framed(payload, seq, sysid, compid, msgid, extra)

    _WIRE_FRAMERS[msgid] = framed
    return framed


def frame(msgid: int, values: Values, seq: int, sysid: int, compid: int) -> bytes:
    """One unsigned MAVLink 2 frame of a message's wire values (``wire_framer``).

    Args:
        msgid: The message id (the dialect's).
        values: Its wire values (module docstring).
        seq: The header's sequence number (0..255).
        sysid: Source system id.
        compid: Source component id.
    """
    return wire_framer(msgid)(values, seq, sysid, compid)


def message(msgid: int, values: Values) -> Any:
    """The pymavlink message of these wire values (for a reply, a signed link or a test)."""
    return message_class(msgid)(*values)


def _framer(msgid: int) -> Framer:
    """The framing of one message id: called by the message's ``pack`` with its payload."""

    def framing(mav: Any, crc_extra: int, payload: bytes, force_mavlink1: bool = False) -> bytes:
        return _framed(payload, mav.seq, mav.srcSystem, mav.srcComponent, msgid,
                       bytes((crc_extra,)))  # fmt: skip

    return framing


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
