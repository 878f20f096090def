"""One datagram's MAVLink messages, as pymavlink's ``parse_buffer`` gives them, in half the time.

A client of remus-sitl reads 80-odd telemetry messages per simulated second; pymavlink's
parser spends about 12 us on each (its byte-wise state machine, the generic field sorting,
the checks it needs for every kind of input), which is most of what a lock-step campaign
run costs the ground side, and more than a client of a ``--speedup max`` vehicle has.

:func:`parse_datagram` reads the frames remus-sitl sends (MAVLink 2, unsigned, no other
incompatibility flag, a known message id, a good CRC) itself, with a plan per message built
once from pymavlink's own message classes (the one definition of the wire formats: struct
layout, field order, arrays, CRC extra), and builds the same message objects pymavlink
builds: the same class and fields, header, buffers, CRC and signing flag, and the parser's
counters moved alike. Anything else, from the first frame it does not take on (a bad CRC, a
signed or MAVLink 1 frame, garbage, a frame cut at the datagram's end, a parser holding a
partial frame, signing or a callback set up), goes to pymavlink's ``parse_buffer`` as it
stands, so what comes out is exactly what pymavlink gives (``tests/ground/test_parse.py``).
"""

from __future__ import annotations

import struct
import sys
from types import ModuleType
from typing import Any

_HEADER = struct.Struct("<BBBBBBBHB")
_V2_MARKER = 0xFD
_V2_HEADER = 10  # bytes before the payload; the CRC's 2 follow it
_V2_OVERHEAD = _V2_HEADER + 2

#: A message's plan: its class, payload struct, size, CRC extra byte, and per field (in the
#: order of the class's constructor) its first item in the unpacked tuple and its item
#: count (None: one item, as is; a char array is one ``bytes`` item).
Plan = tuple[type, struct.Struct, int, bytes, tuple[tuple[int, int | None], ...], bool]


def _plan(cls: Any) -> Plan:
    """The plan of one message class (pymavlink's ``decode``, its field sorting, done once)."""
    lengths, orders = cls.lengths, cls.orders
    first = [sum(lengths[:i]) for i in range(len(lengths))]
    items = []
    for order in orders:
        n = lengths[order]
        items.append((first[order], None if n == 1 else n))
    has_bytes = "s" in cls.unpacker.format
    return (cls, cls.unpacker, cls.unpacker.size, bytes((cls.crc_extra,)), tuple(items),
            has_bytes)  # fmt: skip


#: A dialect module's plans (id -> plan), None for a module this does not read (MAVLink 1).
_DIALECTS: dict[str, dict[int, Plan] | None] = {}


def _plans(mav: Any) -> tuple[ModuleType, dict[int, Plan]] | None:
    """The parser's dialect module and its plans (built on first use), or None."""
    name = type(mav).__module__
    module = sys.modules[name]
    if name not in _DIALECTS:
        ok = getattr(module, "PROTOCOL_MARKER_V2", None) == _V2_MARKER and hasattr(
            module, "MAVLink_header"
        )
        _DIALECTS[name] = {m: _plan(c) for m, c in module.mavlink_map.items()} if ok else None
    plans = _DIALECTS[name]
    return None if plans is None else (module, plans)


def _message(
    module: ModuleType, plan: Plan, frame: bytes, header: tuple[int, ...], crc: int
) -> Any:
    """The message object pymavlink's ``decode`` makes of one good, unsigned v2 frame."""
    cls, unpacker, size, _, items, has_bytes = plan
    mlen = header[1]
    payload = frame[_V2_HEADER : _V2_HEADER + mlen]
    if mlen < size:  # MAVLink 2 drops trailing zero bytes
        payload += bytes(size - mlen)
    t = unpacker.unpack(payload[:size])
    fields: list[Any] = []
    for at, n in items:
        field = t[at]
        if n is None or isinstance(field, bytes):
            fields.append(field)
        else:
            fields.append(list(t[at : at + n]))
    if has_bytes:
        fields = [f.rstrip(b"\x00") if isinstance(f, bytes) else f for f in fields]
    msg = cls(*fields)
    msg._signed = False
    buf = bytearray(frame)
    msg._msgbuf = buf
    msg._payload = buf[6:-2]
    msg._crc = crc
    msgid = header[7] | (header[8] << 16)
    msg._header = module.MAVLink_header(msgid, header[2], header[3], mlen, header[4],
                                        header[5], header[6])  # fmt: skip
    return msg


def parse_datagram(mav: Any, data: bytes) -> list[Any]:
    """Every message in ``data``, as ``mav.parse_buffer(data) or []`` returns them.

    Args:
        mav: The link's pymavlink parser (``MAVLink``); its state and counters move as its
            own ``parse_buffer`` would move them.
        data: One datagram.
    """
    dialect = _plans(mav)
    if dialect is None:
        return mav.parse_buffer(data) or []
    module, plans = dialect
    crc16 = getattr(module, "mcrf4xx", None)
    if (mav.buf_len() or mav.signing.secret_key is not None or mav.callback is not None
            or crc16 is None or module.MAVLINK_IGNORE_CRC):  # fmt: skip
        return mav.parse_buffer(data) or []
    data = bytes(data)
    out: list[Any] = []
    i, n = 0, len(data)
    while i + _V2_OVERHEAD <= n and data[i] == _V2_MARKER and data[i + 2] == 0:
        end = i + _V2_OVERHEAD + data[i + 1]
        plan = plans.get(data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16))
        if end > n or plan is None:
            break
        crc = data[end - 2] | (data[end - 1] << 8)
        if crc16(data[i + 1 : end - 2] + plan[3], 0xFFFF) != crc:
            break
        frame = data[i:end]
        out.append(_message(module, plan, frame, _HEADER.unpack_from(frame), crc))
        i = end
    if i:
        mav.total_bytes_received += i
        mav.total_packets_received += len(out)
    if i < n:
        out += mav.parse_buffer(data[i:]) or []
    return out
