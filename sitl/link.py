"""MAVLink links: one per (endpoint, peer), each with its own sequence numbers and stream rates.

A udpout endpoint starts with a link to its configured client; any other address that writes
to an endpoint gets a link of its own (up to ``MAX_PEERS`` per endpoint, oldest dropped), so
several ground stations on one port each get their own replies and stream rates.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.endpoints import Address, UdpEndpoint
from sitl.streams import StreamTable

log = logging.getLogger(__name__)

MAX_PEERS = 8


class Link:
    """One peer: an encoder (seq, ids), a parser and a stream table.

    ``endpoint=None`` makes a silent link (scripted commands): replies are dropped.
    """

    def __init__(
        self,
        endpoint: UdpEndpoint | None,
        peer: Address | None,
        *,
        ids: tuple[int, int],
        streams: StreamTable,
    ) -> None:
        self.endpoint, self.peer, self.streams = endpoint, peer, streams
        self.mav = mavlink.MAVLink(None, srcSystem=ids[0], srcComponent=ids[1])
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.rejected = 0  # bad CRC / truncated / unknown frames
        self.received = 0
        self.name = f"{endpoint.spec.url}<-{peer[0]}:{peer[1]}" if endpoint and peer else "script"

    def send(self, msg: Any) -> None:
        """Pack (own sequence number) and send one message."""
        if self.endpoint is None or self.peer is None:
            return
        mav = self.mav
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) % 256
        self.endpoint.send(buf, self.peer)

    def parse(self, data: bytes) -> list[Any]:
        """Decode one datagram; garbage is counted, never raised."""
        try:
            msgs = self.parser.parse_buffer(data) or []
        except Exception:  # pymavlink raises a zoo of types on hostile input
            self.rejected += 1
            self.parser.buf = bytearray()
            self.parser.buf_index = 0
            return []
        good = []
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                self.rejected += 1
            else:
                good.append(m)
        self.received += len(good)
        return good

    def set_ids(self, sysid: int, compid: int) -> None:
        """Change the vehicle's own ids (SYSID_THISMAV set live)."""
        self.mav.srcSystem, self.mav.srcComponent = sysid, compid


class LinkSet:
    """All endpoints and their links; polls sockets and fans out telemetry."""

    def __init__(
        self, endpoints: Iterable[UdpEndpoint], *, ids: tuple[int, int], dt: float,
        available: Iterable[int],
    ) -> None:  # fmt: skip
        self.endpoints = list(endpoints)
        self.ids, self.dt, self.available = ids, dt, frozenset(available)
        self.links: list[Link] = []
        self._by_peer: dict[tuple[int, Address], Link] = {}
        for i, ep in enumerate(self.endpoints):
            if ep.default_peer is not None:
                self._add(i, ep, ep.default_peer)

    def new_link(self, endpoint: UdpEndpoint | None, peer: Address | None) -> Link:
        """A link with this set's ids and default streams (not registered for polling)."""
        return Link(endpoint, peer, ids=self.ids,
                    streams=StreamTable(self.dt, available=self.available))  # fmt: skip

    def _add(self, index: int, ep: UdpEndpoint, peer: Address) -> Link:
        mine = [k for k in self._by_peer if k[0] == index]
        if len(mine) >= MAX_PEERS:
            oldest = self._by_peer.pop(mine[0])
            self.links.remove(oldest)
            log.info("dropping link %s (more than %d peers)", oldest.name, MAX_PEERS)
        link = self.new_link(ep, peer)
        self._by_peer[(index, peer)] = link
        self.links.append(link)
        if ep.default_peer != peer:
            log.info("new link %s", link.name)
        return link

    def poll(self) -> list[tuple[Link, Any]]:
        """Read every endpoint once: (link, message) in arrival order."""
        out: list[tuple[Link, Any]] = []
        for i, ep in enumerate(self.endpoints):
            for data, addr in ep.receive():
                link = self._by_peer.get((i, addr)) or self._add(i, ep, addr)
                out.extend((link, m) for m in link.parse(data))
        return out

    def broadcast(self, msg: Any) -> None:
        """Send one message on every link."""
        for link in self.links:
            link.send(msg)

    @property
    def rejected(self) -> int:
        """Rejected datagrams/frames over all links."""
        return sum(link.rejected for link in self.links)

    def set_ids(self, sysid: int, compid: int) -> None:
        """Apply new own ids to every link."""
        self.ids = (sysid, compid)
        for link in self.links:
            link.set_ids(sysid, compid)

    def close(self) -> None:
        """Close every socket."""
        for ep in self.endpoints:
            ep.close()
