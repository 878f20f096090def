"""remus-sitl's MAVLink vehicle and the ground client in one process, with no sockets.

A headless campaign run is the lock-step scenario run ``remus-ground run --spawn`` does,
with the UDP socket pair replaced by memory: the ground ``Vehicle`` (its link, lock-step
driver, waits and runner: the same code) talks MAVLink bytes to the vehicle's ``LinkSet``
through :class:`MemoryEndpoint` and :class:`InProcessConnection`. So a check sees exactly
what it sees over UDP: the same encoded, quantised messages at the same steps in the same
order, and a row of a headless run equals the row of the same run with ``--sitl``.

The vehicle runs on the thread that sends to it: each datagram the client writes is handled
at once (the vehicle is paused: it stands at the step the client sees), and when that makes
it runnable (SIM_STEP) the steps run right there, before the write returns, exactly as far
as the client asked. What the vehicle sends is queued for the client's receive thread. Like
remus-sitl's loop, the vehicle sends a HEARTBEAT of its own when a wall second passed
without one (the lock-step client ignores those), and the first ones at once, so the client
connects without waiting.
"""

from __future__ import annotations

import queue
import threading
import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.parse import parse_datagram
from ground.vehicle import Vehicle
from sitl.mavlink.endpoints import Address, EndpointSpec, UdpEndpoint
from sitl.mavlink.vehicle import MAX_BLOCK_STEPS, MavlinkVehicle

#: The client's address as the vehicle's link sees it (nothing is bound there).
CLIENT: Address = ("127.0.0.1", 14550)
#: Wall seconds the client's receive thread waits per call (its stop check runs between).
RECEIVE_POLL_S = 0.02
#: The vehicle's own HEARTBEAT: at least this often (wall s), as remus-sitl's loop.
HEARTBEAT_FLOOR_S = 1.0
#: Before the client first writes (it is waiting for a HEARTBEAT), this often (wall s).
CONNECT_HEARTBEAT_S = 0.01
#: Steps the vehicle may run as one block (remus-sitl's at ``--speedup max``): each block
#: still ends at every probe instant, lock-step budget and event (``CampaignVehicle.step``).
BLOCK_STEPS = MAX_BLOCK_STEPS


class MemoryEndpoint(UdpEndpoint):
    """A vehicle endpoint without a socket: datagrams in from a list, out to a queue."""

    def __init__(self) -> None:  # no socket, so not UdpEndpoint.__init__
        self.spec = EndpointSpec("udpout", CLIENT[0], CLIENT[1])
        self.default_peer = CLIENT
        self.local_address = ("127.0.0.1", 0)
        self.inbox: list[tuple[bytes, Address]] = []
        self.outbox: queue.SimpleQueue[bytes] = queue.SimpleQueue()

    def receive(self) -> list[tuple[bytes, Address]]:
        """Every datagram the client wrote since the last call."""
        got, self.inbox = self.inbox, []
        return got

    def send(self, data: bytes, addr: Address) -> None:
        """Queue one datagram for the client."""
        self.outbox.put(data)

    def fileno(self) -> int:
        """No socket (-1, as a closed one): nothing for a run loop to wait on."""
        return -1

    def close(self) -> None:
        """Nothing to close."""


class InProcessConnection:
    """What ``ground.link.Link`` needs of a pymavlink connection, wired to one vehicle."""

    def __init__(
        self, vehicle: MavlinkVehicle, endpoint: MemoryEndpoint, *, source_system: int = 255,
        source_component: int = 190,
    ) -> None:  # fmt: skip
        self.vehicle, self._endpoint, self._outbox = vehicle, endpoint, endpoint.outbox
        self.mav = mavlink.MAVLink(self, srcSystem=source_system, srcComponent=source_component)
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._pending: list[Any] = []
        self._lock = threading.Lock()  # the client's threads both write
        self._spoken = False  # has the client written anything yet
        self._last_beat = -float("inf")

    def write(self, buf: bytes | bytearray) -> None:
        """One datagram from the client: handled now, and any steps it allows run now."""
        with self._lock:
            self._spoken = True
            self._endpoint.inbox.append((bytes(buf), CLIENT))
            v = self.vehicle
            v.wall_now = time.monotonic()
            v.service()
            while v.pacing.runnable:
                v.step(BLOCK_STEPS)

    def recv_match(self, *, blocking: bool = True, timeout: float | None = None) -> Any:
        """The next message from the vehicle, or None after ``timeout`` wall seconds."""
        if self._pending:
            return self._pending.pop(0)
        wait = min(timeout if timeout is not None else RECEIVE_POLL_S, RECEIVE_POLL_S)
        try:
            data = self._outbox.get(timeout=wait) if blocking else self._outbox.get_nowait()
        except queue.Empty:
            self._heartbeat_floor()
            return None
        msgs = [m for m in parse_datagram(self._parser, data)
                if not isinstance(m, mavlink.MAVLink_bad_data)]  # fmt: skip
        self._pending.extend(msgs[1:])
        return msgs[0] if msgs else None

    def _heartbeat_floor(self) -> None:
        now = time.monotonic()
        period = HEARTBEAT_FLOOR_S if self._spoken else CONNECT_HEARTBEAT_S
        if now - self._last_beat < period:
            return
        with self._lock:
            self._last_beat = now
            self.vehicle.wall_now = now
            self.vehicle.send_heartbeat()

    def setup_signing(self, *args: Any, **kwargs: Any) -> None:
        """Signing protects a radio link; there is none here."""

    def close(self) -> None:
        """Nothing to close (the vehicle is closed by its owner)."""


def connect(vehicle: MavlinkVehicle, *, ack_timeout_s: float, connect_timeout_s: float) -> Vehicle:
    """A ground ``Vehicle`` connected to ``vehicle`` (built on a :class:`MemoryEndpoint`).

    Args:
        vehicle: The MAVLink vehicle; its first endpoint must be a MemoryEndpoint.
        ack_timeout_s: The client's answer timeout (wall s; answers come at once here).
        connect_timeout_s: Wall seconds to wait for the first HEARTBEAT.
    """
    from ground.link import Link

    endpoint = vehicle.links.endpoints[0]
    if not isinstance(endpoint, MemoryEndpoint):
        raise TypeError("connect() needs a vehicle built on a MemoryEndpoint")
    conn = InProcessConnection(vehicle, endpoint)
    link = Link("in-process", source_system=255, source_component=190, conn=conn)
    client = Vehicle(link, ack_timeout_s=ack_timeout_s, max_rpm=None)
    try:
        client.wait(timeout_s=connect_timeout_s)
    except BaseException:
        client.close()
        raise
    return client
