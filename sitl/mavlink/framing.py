"""MAVLink 2 framing of outgoing messages, the same bytes as pymavlink's ``pack``, cheaper.

Telemetry never builds a pymavlink message: an encoder returns the message's *wire values*
(``Values``: the fields in the order of the pymavlink class's constructor, arrays as
sequences, ``char`` arrays as bytes; trailing fields left out take the constructor's
defaults, as MAVLink 2 extensions do), and ``frame`` packs them with the dialect's own
precompiled payload ``struct`` (``unpacker``), one cached header ``struct`` and one CRC call
(``fastcrc``, pymavlink's own CRC backend, called directly). pymavlink stays the definition of
every wire format: the field order on the wire, the array lengths, the defaults and
``crc_extra`` are read from its message classes when a message id is first framed.
A value outside its field's range (a plant state far outside anything physical) is sent
saturated, with one warning per message, where pymavlink's ``pack`` would raise: the
vehicle keeps running and its telemetry says "as far as this field goes".
``message`` builds the pymavlink object from the same values where something needs one
(REQUEST_MESSAGE replies, signed links, tests); ``pack`` frames an object (a reply) the same
way, from the values its constructor was given (``values_of``). Signed links keep pymavlink's
framing. ``tests/sitl/mavlink/test_framing.py`` checks the bytes equal pymavlink's for every
message the vehicle streams and for its replies.
"""

from __future__ import annotations

import inspect
import logging
import math
import re
import struct
from collections.abc import Callable
from operator import attrgetter, itemgetter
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

#: Frames a message's wire values: (values, seq, sysid, compid) -> the frame.
WireFramer = Callable[[Values, int, int, int], bytes]
#: The wire framers built so far, by message id (``wire_framer`` builds the others).
WIRE_FRAMERS: dict[int, WireFramer] = {}
#: The payload packers built so far, by message id (``payload_packer``).
PAYLOAD_PACKERS: dict[int, Callable[[Values], bytes]] = {}
_READERS: dict[int, Callable[[Any], Values]] = {}  # message id -> its values (``values_of``)
#: A required field in ``constructor_defaults``.
NO_DEFAULT = inspect.Parameter.empty
#: ``struct`` integer codes -> their (least, greatest) value.
INT_RANGES: dict[str, tuple[int, int]] = {
    c: ((-(1 << (8 * size - 1)), (1 << (8 * size - 1)) - 1) if c.islower() else
        (0, (1 << (8 * size)) - 1))
    for c, size in (("b", 1), ("B", 1), ("h", 2), ("H", 2), ("i", 4), ("I", 4), ("q", 8),
                    ("Q", 8))
}  # fmt: skip
#: The least magnitude a ``float`` field rounds to infinity (largest float32 + half an ulp).
FLOAT32_INF_FROM = 2.0**128 - 2.0**103
_FORMAT_ITEM = re.compile(r"(\d*)([a-zA-Z?])")
log = logging.getLogger(__name__)


def message_class(msgid: int) -> Any:
    """The dialect's message class of an id (KeyError: no such message)."""
    return mavlink.mavlink_map[msgid]


def constructor_defaults(cls: Any) -> Values:
    """Each field's default in the class's constructor (``NO_DEFAULT``: required), in order.

    Raises:
        TypeError: The constructor's arguments are not the message's fields.
    """
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    if [p.name for p in params] != list(cls.fieldnames):
        raise TypeError(f"{cls.msgname}: constructor arguments are not its fields")
    return tuple(p.default for p in params)


def _wire_plan(cls: Any) -> tuple[int, Callable[[Values], Values], bool, Any]:
    """How constructor-order values become the payload struct's arguments, from the class.

    Returns ``(n, complete, arrays, pick)``: a message with ``n`` fields; ``complete`` gives
    trailing fields left out the constructor's defaults and flattens arrays (all but
    ``char`` ones) to their length, as pymavlink's ``pack`` does (needed when the length is
    not ``n`` or when the message has ``arrays``); ``pick`` (an ``itemgetter``, None when
    the order is the same) puts the fields in their wire order.
    """
    names = list(cls.fieldnames)
    n = len(names)
    defaults = constructor_defaults(cls)
    tails = {i: defaults[i:] for i in range(n + 1) if NO_DEFAULT not in defaults[i:]}
    types = dict(zip(names, cls.fieldtypes, strict=True))
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    arrays = [(i, lengths[f]) for i, f in enumerate(names) if lengths[f] and types[f] != "char"]
    start: dict[str, int] = {}  # a field's first index once its arrays are flattened
    flat_n = 0
    for i, f in enumerate(names):
        start[f] = flat_n
        flat_n += lengths[f] if (i, lengths[f]) in arrays else 1
    order = [start[f] + j for f in cls.ordered_fieldnames
             for j in range(lengths[f] if types[f] != "char" and lengths[f] else 1)]  # fmt: skip

    def complete(v: Values) -> Values:
        if len(v) != n:
            tail = tails.get(len(v))
            if tail is None:
                raise TypeError(f"{cls.msgname}: want {n} values got {len(v)}")
            v = v + tail
        if arrays:
            flat: Values = ()
            j = 0
            for i, length in arrays:
                flat += v[j:i] + tuple(v[i][:length])
                j = i + 1
            v = flat + v[j:]
        return v

    pick = None if order == list(range(flat_n)) else itemgetter(*order)
    return n, complete, bool(arrays), pick


def _saturator(cls: Any) -> Callable[[Values], Values]:
    """Payload arguments (wire order) with each number put inside its field's range.

    Integers are clamped to their type's range, floats beyond a ``float``'s become +-inf
    (the value a C cast gives, as the compiled framer's); the first time per message a
    warning names the fields (say, a plant state far outside anything physical). Arguments
    of another type pass unchanged, so a wrong type still raises.
    """
    codes = [c for count, c in _FORMAT_ITEM.findall(cls.unpacker.format[1:])
             for _ in range(1 if c == "s" else int(count or 1))]  # fmt: skip
    types = dict(zip(cls.fieldnames, cls.fieldtypes, strict=True))
    names = [f"{f}[{j}]" if length and types[f] != "char" else f
             for f, length in zip(cls.ordered_fieldnames, cls.array_lengths, strict=True)
             for j in range(length if length and types[f] != "char" else 1)]  # fmt: skip
    warned = False

    def saturate(args: Values) -> Values:
        nonlocal warned
        out, wide = list(args), []
        for i, (code, a) in enumerate(zip(codes, args, strict=True)):
            if code in INT_RANGES and isinstance(a, int):
                lo, hi = INT_RANGES[code]
                out[i] = min(max(a, lo), hi)
            elif code == "f" and isinstance(a, float) and abs(a) >= FLOAT32_INF_FROM:
                out[i] = math.copysign(math.inf, a)
            if out[i] is not a:
                wide.append(names[i])
        if not warned and wide:
            warned = True
            log.warning("%s: %s out of range, sent saturated (first time only)", cls.msgname,
                        ", ".join(wide))  # fmt: skip
        return tuple(out)

    return saturate


def payload_packer(msgid: int) -> Callable[[Values], bytes]:
    """The payload (before MAVLink 2's trimming) of one message id's wire values.

    Packed by the dialect's own ``struct``; a value outside its field is saturated
    (``_saturator``) instead of raising. Built from the dialect on first use.

    Raises:
        KeyError: The dialect has no such message.
    """
    packer = PAYLOAD_PACKERS.get(msgid)
    if packer is not None:
        return packer
    cls = message_class(msgid)
    n, complete, arrays, pick = _wire_plan(cls)
    saturate = _saturator(cls)
    payload_pack = cls.unpacker.pack

    def payload(v: Values) -> bytes:
        if arrays or len(v) != n:
            v = complete(v)
        args = v if pick is None else pick(v)
        try:
            packed: bytes = payload_pack(*args)
        except (struct.error, OverflowError):  # a value outside its field: saturate it
            packed = payload_pack(*saturate(args))
        return packed

    PAYLOAD_PACKERS[msgid] = payload
    return payload


def wire_framer(msgid: int) -> WireFramer:
    """The framer of one message id's wire values, built from the dialect on first use.

    The frame is unsigned MAVLink 2, byte for byte what pymavlink's ``pack`` gives (where
    every value fits its field; see ``payload_packer``).

    Raises:
        KeyError: The dialect has no such message.
    """
    framer = WIRE_FRAMERS.get(msgid)
    if framer is not None:
        return framer
    payload_of, head_pack, crc_pack = payload_packer(msgid), _HEADER.pack, _CRC.pack
    lo, hi, extra = msgid & 0xFFFF, msgid >> 16, bytes((message_class(msgid).crc_extra,))

    def framed(v: Values, seq: int, sysid: int, compid: int) -> bytes:
        payload = payload_of(v)
        body = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 trims trailing zeros
        head = head_pack(len(body), 0, 0, seq, sysid, compid, lo, hi) + body
        return MAGIC_V2 + head + crc_pack(mcrf4xx(head + extra))

    WIRE_FRAMERS[msgid] = framed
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


def values_of(msg: Any) -> Values:
    """A pymavlink message's wire values: what its constructor was given.

    ``char`` fields as the bytes pymavlink keeps for its own ``pack`` (``_<name>_raw``).
    """
    msgid = msg.get_msgId()  # not msg.id: a field of that name shadows it (BATTERY_STATUS)
    read = _READERS.get(msgid)
    if read is None:
        cls = message_class(msgid)
        names = [
            f"_{f}_raw" if t == "char" else f
            for f, t in zip(cls.fieldnames, cls.fieldtypes, strict=True)
        ]
        get = attrgetter(*names)
        read = _READERS[msgid] = get if len(names) > 1 else lambda m: (get(m),)
    values: Values = read(msg)
    return values


def pack(msg: Any, mav: Any) -> bytes:
    """``msg.pack(mav)``: the same bytes, framed from its values when the link does not sign.

    Args:
        msg: A pymavlink message.
        mav: The link's ``MAVLink`` object (sequence number, ids, signing state).

    Returns:
        The wire frame (MAVLink 2; pymavlink's own for a signed link).
    """
    if mav.signing.sign_outgoing:
        try:
            return bytes(msg.pack(mav))
        except (struct.error, OverflowError):  # pymavlink frames and signs our saturated payload
            payload = payload_packer(msg.get_msgId())(values_of(msg))
            return bytes(msg._pack(mav, msg.crc_extra, payload))
    framer = wire_framer(msg.get_msgId())
    return framer(values_of(msg), mav.seq, mav.srcSystem, mav.srcComponent)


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
