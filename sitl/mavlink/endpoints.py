"""UDP endpoints with pymavlink URL syntax; the only module that opens sockets.

``udpout:HOST:PORT`` sends to a listening client (the vehicle binds an ephemeral port on the
matching interface); ``udpin:HOST:PORT`` (also ``udp:``) listens. Either way the endpoint
answers whoever writes to it. Sockets are non-blocking and are polled once per physics step:
a zero-timeout ``poll`` readiness check first (about 0.5 us), so an idle socket costs no
failing ``recvfrom`` (a BlockingIOError raised and caught, about 1.5-2 us).
"""

from __future__ import annotations

import contextlib
import errno
import ipaddress
import select
import socket
import struct
from dataclasses import dataclass

#: Default client ports: ground stations (QGC, MAVProxy) and API clients (MAVSDK).
DEFAULT_OUT_PORTS = (14550, 14540)
#: Largest datagram read (MAVLink 2 frames are <= 280 bytes; clients may batch).
MAX_DATAGRAM = 65535
#: Datagrams read per endpoint per poll, so a flood cannot starve the physics.
MAX_READS_PER_POLL = 256

Address = tuple[str, int]
#: Linux's socket-diagnostics netlink (``sock_diag``): a dump of this host's UDP sockets
#: with each one's receive-queue memory, buffer size and drops (``SK_MEMINFO_*``).
_NETLINK_SOCK_DIAG, _SOCK_DIAG_BY_FAMILY, _INET_DIAG_SKMEMINFO = 4, 20, 7
_NLM_F_REQUEST_DUMP, _NLMSG_ERROR, _NLMSG_DONE = 0x301, 2, 3
_NLMSG = struct.Struct("=IHHII")  # length, type, flags, sequence, port id
_DIAG_REQ = struct.Struct("=BBBBI48x")  # family, protocol, extensions, pad, states, any id
_DIAG_MSG_BYTES = 72  # inet_diag_msg: header, socket id, timers, queues, uid, inode
_ATTR = struct.Struct("=HH")
_MEMINFO = struct.Struct("=II")  # SK_MEMINFO_RMEM_ALLOC, SK_MEMINFO_RCVBUF


def is_loopback(addr: Address) -> bool:
    """Whether a peer is on this host's loopback interface."""
    try:
        return ipaddress.ip_address(addr[0]).is_loopback
    except ValueError:
        return False


def local_queues(ports: frozenset[int], *, ipv6: bool = False) -> dict[int, tuple[int, int]]:
    """(bytes queued unread, receive buffer bytes) of this host's UDP socket on each port.

    For peers on the loopback interface (their sockets are this host's), from Linux's
    socket diagnostics (one netlink dump of the UDP sockets, about 40 us): the kernel's
    count of the receive queue's memory and the buffer it may grow to (where several
    sockets share a port, the fullest). Ports with no socket are left out; empty where the
    system cannot be asked (not Linux).
    """
    out: dict[int, tuple[int, int]] = {}
    try:
        nl = socket.socket(socket.AF_NETLINK, socket.SOCK_DGRAM, _NETLINK_SOCK_DIAG)
    except (AttributeError, OSError):
        return out
    with nl:
        families = (socket.AF_INET, socket.AF_INET6) if ipv6 else (socket.AF_INET,)
        for seq, family in enumerate(families, start=1):
            req = _DIAG_REQ.pack(family, socket.IPPROTO_UDP, 1 << (_INET_DIAG_SKMEMINFO - 1), 0,
                                 0xFFFFFFFF)  # fmt: skip
            try:
                nl.send(_NLMSG.pack(_NLMSG.size + len(req), _SOCK_DIAG_BY_FAMILY,
                                    _NLM_F_REQUEST_DUMP, seq, 0) + req)  # fmt: skip
                _read_dump(nl, ports, out)
            except OSError:
                return out
    return out


def _read_dump(nl: socket.socket, ports: frozenset[int], out: dict[int, tuple[int, int]]) -> None:
    """The sockets of one sock_diag dump on ``ports`` into ``out`` (``local_queues``)."""
    while True:
        data = nl.recv(1 << 16)
        off = 0
        while off + _NLMSG.size <= len(data):
            length, kind = _NLMSG.unpack_from(data, off)[:2]
            if kind in (_NLMSG_DONE, _NLMSG_ERROR) or length < _NLMSG.size:
                return
            body, end = off + _NLMSG.size, off + length
            port = int.from_bytes(data[body + 4 : body + 6], "big")
            if port in ports:
                attr = body + _DIAG_MSG_BYTES
                while attr + _ATTR.size <= end:
                    size, kind = _ATTR.unpack_from(data, attr)
                    if size < _ATTR.size:
                        break
                    if kind == _INET_DIAG_SKMEMINFO and size >= _ATTR.size + _MEMINFO.size:
                        queued, capacity = _MEMINFO.unpack_from(data, attr + _ATTR.size)
                        if queued >= out.get(port, (-1, 0))[0]:
                            out[port] = (queued, capacity)
                    attr += (size + 3) & ~3
            off += (length + 3) & ~3


class EndpointError(ValueError):
    """A bad endpoint URL or a socket that cannot be opened (one clear line)."""


@dataclass(frozen=True, slots=True)
class EndpointSpec:
    """A parsed endpoint URL."""

    kind: str  # "udpout" or "udpin"
    host: str
    port: int

    @property
    def url(self) -> str:
        """The URL in pymavlink syntax."""
        return f"{self.kind}:{self.host}:{self.port}"


def parse_url(url: str) -> EndpointSpec:
    """Parse ``udpout:HOST:PORT`` / ``udpin:HOST:PORT`` / ``udp:HOST:PORT``.

    Raises:
        EndpointError: anything else, with the accepted syntax in the message.
    """
    text = url.strip().replace("://", ":")
    parts = text.split(":")
    if len(parts) != 3 or parts[0] not in ("udpout", "udpin", "udp"):
        raise EndpointError(f"bad endpoint '{url}': expected udpout:HOST:PORT or udpin:HOST:PORT")
    kind = "udpin" if parts[0] == "udp" else parts[0]
    try:
        port = int(parts[2])
    except ValueError:
        raise EndpointError(f"bad endpoint '{url}': port '{parts[2]}' is not a number") from None
    if not 0 <= port <= 65535 or (kind == "udpout" and port == 0):
        raise EndpointError(f"bad endpoint '{url}': port {port} out of range")
    host = parts[1] or "127.0.0.1"
    try:
        host = socket.gethostbyname(host)
    except OSError:
        raise EndpointError(f"bad endpoint '{url}': unknown host '{parts[1]}'") from None
    return EndpointSpec(kind, host, port)


def offset_spec(spec: EndpointSpec, instance: int) -> EndpointSpec:
    """The same endpoint with its port moved by 10 * instance (``-I N``)."""
    return EndpointSpec(spec.kind, spec.host, spec.port + 10 * instance)


class UdpEndpoint:
    """One non-blocking UDP socket."""

    def __init__(self, spec: EndpointSpec) -> None:
        self.spec = spec
        self.default_peer: Address | None = None
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if spec.kind == "udpin":
                sock.bind((spec.host, spec.port))
            else:
                loopback = ipaddress.ip_address(spec.host).is_loopback
                sock.bind(("127.0.0.1" if loopback else "0.0.0.0", 0))
                self.default_peer = (spec.host, spec.port)
            sock.setblocking(False)
        except OSError as exc:
            sock.close()
            if exc.errno == errno.EADDRINUSE:
                raise EndpointError(f"{spec.url}: port {spec.port} is already in use") from None
            raise EndpointError(f"{spec.url}: cannot open: {exc.strerror or exc}") from None
        self.sock = sock
        self.local_address: Address = sock.getsockname()
        self._poller = select.poll()
        self._poller.register(sock, select.POLLIN)

    def receive(self) -> list[tuple[bytes, Address]]:
        """Every datagram waiting (bounded per call); never blocks."""
        if not self._poller.poll(0):  # nothing readable, no pending error
            return []
        out = []
        recv = self.sock.recvfrom
        for _ in range(MAX_READS_PER_POLL):
            try:
                data, addr = recv(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP port unreachable reported late; keep going
                continue
            out.append((data, addr))
        return out

    def fileno(self) -> int:
        """The socket's file descriptor (-1 once closed), for a wait on input (``sitl.loop``)."""
        return self.sock.fileno()

    def send(self, data: bytes, addr: Address) -> None:
        """Send one datagram; a full buffer or an absent listener drops it (UDP semantics)."""
        with contextlib.suppress(OSError):
            self.sock.sendto(data, addr)

    def close(self) -> None:
        """Close the socket (idempotent)."""
        with contextlib.suppress(KeyError, ValueError):  # already unregistered / closed
            self._poller.unregister(self.sock)
        self.sock.close()
