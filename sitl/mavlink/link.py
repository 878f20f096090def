"""MAVLink links: one per (endpoint, peer), each with its own sequence numbers and stream rates.

A udpout endpoint starts with a link to its configured client; any other address that writes
to an endpoint gets a link of its own (up to ``MAX_PEERS`` per endpoint, oldest dropped), so
several ground stations on one port each get their own replies and stream rates.

Hostile input: every datagram is parsed on its own (UDP keeps message boundaries, so a
truncated frame never swallows the start of the next datagram); a datagram holding anything
that is not a valid frame of a known message counts once in ``rejected``. A peer gets at most
``MAX_PARSE_PER_STEP`` datagrams parsed per physics step; the rest are read and dropped
(``dropped``), so a flood costs a bounded amount of work per step and the physics keeps its
rate. With a signing key (MAVLink 2 signing) everything sent is signed, and unsigned or
wrongly signed frames are dropped and counted in ``badsig`` (only RADIO_STATUS may come
unsigned, as in ArduPilot).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Sequence
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.addressing import Ids
from sitl.mavlink.endpoints import Address, UdpEndpoint, is_loopback
from sitl.mavlink.framing import (
    MAX_BATCH_BYTES,
    WIRE_FRAMERS,
    Values,
    batches,
    message,
    pack,
    wire_framer,
)
from sitl.mavlink.state_telemetry import StateFramer
from sitl.mavlink.streams import StreamTable

log = logging.getLogger(__name__)

MAX_PEERS = 8
#: Datagrams parsed per peer per physics step (100 Hz: 6,400 per second at speed-up 1).
MAX_PARSE_PER_STEP = 64
#: Unsigned messages accepted when signing is on (ArduPilot: RADIO_STATUS only).
UNSIGNED_OK = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS})
#: MAVLink 2 signing epoch (2015-01-01 UTC) and timestamp unit (10 us).
SIGNING_EPOCH_S = 1420070400
SIGNING_TICKS_PER_S = 100_000


def signing_timestamp(unix_s: float | None = None) -> int:
    """MAVLink 2 signing timestamp (10 us ticks since 2015-01-01) for a Unix time (now)."""
    now = time.time() if unix_s is None else unix_s
    return int((now - SIGNING_EPOCH_S) * SIGNING_TICKS_PER_S)


#: What pymavlink returns for garbage (BAD_DATA) and for ids no dialect knows (UNKNOWN_n).
_NOT_MESSAGES = (mavlink.MAVLink_bad_data, mavlink.MAVLink_unknown)


def _allow_unsigned(mav: Any, msgid: int) -> bool:
    return msgid in UNSIGNED_OK


class Link:
    """One peer: an encoder (seq, ids), a parser and a stream table.

    ``endpoint=None`` makes a silent link (scripted commands): replies are dropped.
    """

    def __init__(
        self,
        endpoint: UdpEndpoint | None,
        peer: Address | None,
        *,
        ids: Ids,
        streams: StreamTable,
        signing_key: bytes | None = None,
        link_id: int = 0,
        endpoint_index: int | None = None,
    ) -> None:
        self.endpoint, self.peer, self.streams = endpoint, peer, streams
        #: Which endpoint (``--out`` order) the link belongs to: its SRn_* stream rates.
        self.endpoint_index = endpoint_index
        self.ids = ids
        self.mav = mavlink.MAVLink(None, srcSystem=ids.sysid, srcComponent=ids.compid)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.rejected = 0  # datagrams with garbage / bad CRC / truncated or unknown frames
        self.badsig = 0  # unsigned or wrongly signed frames (signing on)
        self.dropped = 0  # datagrams not parsed (over the per-step budget)
        self.received = 0
        #: Hold telemetry back until a datagram is full or ``flush`` (``LinkSet.holding``).
        self.holding = False
        self._held: list[bytes] = []
        self._held_bytes = 0
        self.signed = signing_key is not None
        if signing_key is not None:
            self._setup_signing(signing_key, link_id)
        self.name = f"{endpoint.spec.url}<-{peer[0]}:{peer[1]}" if endpoint and peer else "script"

    def _setup_signing(self, key: bytes, link_id: int) -> None:
        out, inp = self.mav.signing, self.parser.signing
        out.secret_key, out.link_id, out.sign_outgoing = key, link_id % 256, True
        out.timestamp = signing_timestamp()
        inp.secret_key, inp.timestamp = key, signing_timestamp()
        inp.allow_unsigned_callback = _allow_unsigned

    def send(self, msg: Any) -> None:
        """Pack (own sequence number, signed when signing is on) and send one message.

        Telemetry held back (``holding``) leaves first, in the same datagram where it fits:
        a reply never overtakes what was encoded before it.
        """
        self.send_all([msg], now=True)

    def send_all(self, msgs: list[Any], *, now: bool = False) -> None:
        """Send messages in this order, several to a datagram (one step's telemetry).

        The frames and their sequence numbers are those ``send`` would give one by one; only
        the number of ``sendto`` calls changes (``framing.batches``). While ``holding``
        (``now`` False), frames wait until they fill a datagram or ``flush`` is called.
        """
        if self.endpoint is None or self.peer is None:
            return
        held = self._held
        for m in msgs:
            frame = self._frame(m)
            held.append(frame)
            self._held_bytes += len(frame)
        self._after_held(now=now)

    def send_values(self, items: list[tuple[int, Values]]) -> None:
        """Send telemetry given as (message id, wire values), in this order (``send_all``).

        Framed from the values (``framing.wire_framer``) with no message object, the same
        bytes and sequence numbers as ``send_all`` of their messages; a signed link builds
        the objects and signs them as pymavlink does.
        """
        if self.endpoint is None or self.peer is None:
            return
        if self.signed:
            self.send_all([message(m, v) for m, v in items])
            return
        mav, held = self.mav, self._held
        seq, sysid, compid = mav.seq, self.ids.sysid, self.ids.compid  # SYSID_THISMAV live
        size = self._held_bytes
        framers = WIRE_FRAMERS
        for m, v in items:
            frame = (framers.get(m) or wire_framer(m))(v, seq, sysid, compid)
            held.append(frame)
            size += len(frame)
            seq = (seq + 1) & 0xFF
        mav.seq, self._held_bytes = seq, size
        self._after_held(now=False)

    @property
    def sends_raw_frames(self) -> bool:
        """Whether telemetry may be framed outside pymavlink: connected and not signing."""
        return not self.signed and self.endpoint is not None and self.peer is not None

    def send_state(
        self, framer: StateFramer, steps: Sequence[tuple[int, tuple[Any, ...]]], *,
        more: bool = False,
    ) -> None:  # fmt: skip
        """Send the compiled messages of steps: (mask, inputs) each (``StateFramer.frames_of``).

        Only where ``sends_raw_frames``; they take this link's next sequence numbers, as
        ``send_values`` of the same messages' values would. ``more``: the last step's other
        messages follow at once (``send_values``), and these wait for them, so that the step
        still leaves in as few datagrams as before.
        """
        ids = self.ids
        self.send_framed(framer.frames_of(steps, self.mav.seq, ids.sysid, ids.compid),
                         framer.count, more=more)  # fmt: skip

    def send_framed(self, parts: Sequence[bytes], count: int, *, more: bool = False) -> None:
        """Send frames made for this link: each step's as one part, ``count`` frames in all.

        They were framed from this link's next sequence number (``mav.seq``) on, which moves
        past them; ``more`` as in ``send_state``.
        """
        held = self._held
        for data in parts:
            if data:
                held.append(data)
                self._held_bytes += len(data)
        self.mav.seq = (self.mav.seq + count) & 0xFF
        if not more:
            self._after_held(now=False)

    def _after_held(self, *, now: bool) -> None:
        """Frames were added: send them (``now`` or not ``holding``), else full datagrams."""
        if now or not self.holding:
            self.flush()
        elif self._held_bytes >= MAX_BATCH_BYTES:
            self.flush(full_only=True)

    def flush(self, *, full_only: bool = False) -> None:
        """Send the frames held back; ``full_only`` keeps the last datagram (it may not be full).

        What is kept is one joined frame group, which ``batches`` fills up further exactly
        as it would have filled the frames it joins.
        """
        if not self._held or self.endpoint is None or self.peer is None:
            return
        out = batches(self._held)
        keep = out.pop() if full_only else b""
        for data in out:
            self.endpoint.send(data, self.peer)
        self._held = [keep] if keep else []
        self._held_bytes = len(keep)

    def _frame(self, msg: Any) -> bytes:
        mav = self.mav
        mav.srcSystem, mav.srcComponent = self.ids.sysid, self.ids.compid  # SYSID_THISMAV live
        if self.signed:  # keep the signing clock at least at wall time (receivers' replay check)
            mav.signing.timestamp = max(mav.signing.timestamp, signing_timestamp())
        buf = pack(msg, mav)
        mav.seq = (mav.seq + 1) % 256
        return buf

    def parse(self, data: bytes) -> list[Any]:
        """Decode one datagram; garbage is counted (once per datagram), never raised."""
        parser = self.parser
        refused = parser.signing.reject_count
        try:
            msgs = parser.parse_buffer(data) or []
            bad = parser.buf_len() > 0  # a truncated frame at the end of the datagram
        except Exception:  # pymavlink raises a zoo of types on hostile input
            msgs, bad = [], True
        parser.buf, parser.buf_index = bytearray(), 0
        parser.expected_length = mavlink.HEADER_LEN_V1 + 2
        good = [m for m in msgs if not isinstance(m, _NOT_MESSAGES)]
        refused = parser.signing.reject_count - refused
        self.badsig += refused
        if refused < len(msgs) - len(good) or (bad and not refused):
            self.rejected += 1
        self.received += len(good)
        return good


class LinkSet:
    """All endpoints and their links; polls sockets and fans out telemetry."""

    def __init__(
        self, endpoints: Iterable[UdpEndpoint], *, ids: Ids, dt: float,
        available: Iterable[int], signing_key: bytes | None = None,
    ) -> None:  # fmt: skip
        self.endpoints = list(endpoints)
        self.ids, self.dt, self.available = ids, dt, frozenset(available)
        self.signing_key = signing_key
        self.links: list[Link] = []
        self._by_peer: dict[tuple[int, Address], Link] = {}
        self._gone = {"rejected": 0, "badsig": 0, "dropped": 0}  # counts of dropped links
        self._next_link_id = 0
        self._holding = False
        #: Per endpoint: group stream rates (Hz) new links start with (SRn_* parameters).
        self.rates: list[dict[int, float]] = [{} for _ in self.endpoints]
        for i, ep in enumerate(self.endpoints):
            if ep.default_peer is not None:
                self._add(i, ep, ep.default_peer)

    def new_link(
        self, endpoint: UdpEndpoint | None, peer: Address | None, index: int | None = None
    ) -> Link:
        """A link with this set's ids and its endpoint's streams (not registered for polling)."""
        key = self.signing_key if endpoint is not None else None  # scripts are trusted
        self._next_link_id += 1
        return Link(endpoint, peer, ids=self.ids, signing_key=key, link_id=self._next_link_id,
                    streams=self._streams(index), endpoint_index=index)  # fmt: skip

    def _streams(self, index: int | None) -> StreamTable:
        """A new link's schedule: its endpoint's stream rates (``SRn_*``), or the defaults."""
        rates = self.rates[index] if index is not None else None
        return StreamTable(self.dt, available=self.available, rates=rates)

    def set_stream_rate(self, index: int, group: int, rate_hz: float) -> None:
        """SRn_*: a group's rate (Hz) on every link of endpoint ``index``, and its new links."""
        self.rates[index][group] = rate_hz
        for link in self.links:
            if link.endpoint_index == index:
                link.streams.request_data_stream(group, rate_hz, start=rate_hz > 0.0)

    def reset_streams(self) -> None:
        """After a reboot: every link back to its endpoint's rates, intervals forgotten."""
        for link in self.links:
            link.streams = self._streams(link.endpoint_index)

    def _add(self, index: int, ep: UdpEndpoint, peer: Address) -> Link:
        mine = [k for k in self._by_peer if k[0] == index]
        if len(mine) >= MAX_PEERS:
            oldest = self._by_peer.pop(mine[0])
            oldest.flush()
            self.links.remove(oldest)
            for name in self._gone:
                self._gone[name] += getattr(oldest, name)
            log.info("dropping link %s (more than %d peers)", oldest.name, MAX_PEERS)
        link = self.new_link(ep, peer, index)
        link.holding = self._holding
        self._by_peer[(index, peer)] = link
        self.links.append(link)
        if ep.default_peer != peer:
            log.info("new link %s", link.name)
        return link

    def poll(self) -> list[tuple[Link, Any]]:
        """Read every endpoint once: (link, message) in arrival order, bounded per peer."""
        out: list[tuple[Link, Any]] = []
        for i, ep in enumerate(self.endpoints):
            budget: dict[Address, int] = {}
            for data, addr in ep.receive():
                link = self._by_peer.get((i, addr)) or self._add(i, ep, addr)
                used = budget.get(addr, 0)
                if used >= MAX_PARSE_PER_STEP:
                    link.dropped += 1
                    continue
                budget[addr] = used + 1
                out.extend((link, m) for m in link.parse(data))
        return out

    def filenos(self) -> list[int]:
        """The open endpoints' file descriptors (what input arrives on)."""
        return [fd for ep in self.endpoints if (fd := ep.fileno()) >= 0]

    def broadcast(self, msg: Any) -> None:
        """Send one message on every link."""
        for link in self.links:
            link.send(msg)

    def loopback_peers(self) -> frozenset[Address]:
        """The peers on this host's loopback interface (their receive queues are local)."""
        return frozenset(link.peer for link in self.links
                         if link.peer is not None and is_loopback(link.peer))  # fmt: skip

    def hold(self, on: bool) -> None:
        """Telemetry waits for a full datagram (or ``flush``) on every link, new ones too.

        For ``--speedup max``: a step's telemetry is a few hundred bytes, and one ``sendto``
        (and one wake-up of each client) per step would cost more than the step. Turning
        it off sends what is held.
        """
        self._holding = on
        for link in self.links:
            link.holding = on
        if not on:
            self.flush()

    def flush(self) -> None:
        """Send what every link holds back."""
        for link in self.links:
            link.flush()

    def _total(self, name: str) -> int:
        total: int = self._gone[name] + sum(getattr(link, name) for link in self.links)
        return total

    @property
    def rejected(self) -> int:
        """Rejected datagrams and messages (garbage, bad fields) over all links, ever."""
        return self._total("rejected")

    @property
    def badsig(self) -> int:
        """Frames refused for a missing or wrong signature (signing on), ever."""
        return self._total("badsig")

    @property
    def dropped(self) -> int:
        """Datagrams dropped unparsed because a peer exceeded its per-step budget, ever."""
        return self._total("dropped")

    def close(self) -> None:
        """Close every socket."""
        for ep in self.endpoints:
            ep.close()
