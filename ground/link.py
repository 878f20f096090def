"""The MAVLink connection: a receive thread, per-call subscriptions and a GCS heartbeat.

Only this module and its owner (:mod:`ground.vehicle`) touch the pymavlink connection. The
receive thread decodes every packet, folds the vehicle's telemetry into a tracker and hands
copies to subscribers (``with link.subscribe({"COMMAND_ACK"}) as sub: ... sub.get(...)``), so a
command subscribes before it sends and never misses its answer; ``subscribe_all()`` receives
every message from the vehicle, in arrival order (the journal that waits and lock-step read).
Gaps in the vehicle's MAVLink sequence numbers are counted in ``lost``: on loopback nothing is
lost unless the receive buffer overflowed, and a lock-step run that lost telemetry says so. The
GCS heartbeat (1 Hz wall clock, type GCS / autopilot INVALID) lets vehicle-side GCS failsafes
see us.
"""

from __future__ import annotations

import logging
import os
import queue
import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.errors import ConnectError
from ground.parse import parse_datagram
from ground.telemetry import TelemetryTracker
from ground.texts import TextLog

_log = logging.getLogger(__name__)

HEARTBEAT_PERIOD_S = 1.0  # wall clock, what GCS failsafes expect
_RX_POLL_S = 0.1
_NON_VEHICLE_TYPES = {6, 18, 26, 27}  # GCS, ONBOARD_CONTROLLER, GIMBAL, ADSB
#: Receive buffer asked for (bytes; the kernel caps it at net.core.rmem_max): a burst of
#: telemetry while this process is descheduled must not overflow it.
RECEIVE_BUFFER_BYTES = 4 << 20


class Subscription:
    """Messages of some types (None: every type) delivered by the receive thread, in order."""

    def __init__(self, types: frozenset[str] | None) -> None:
        self.types = types
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()

    def put(self, msg: Any) -> None:
        """Deliver one message (receive thread)."""
        self._queue.put(msg)

    def get(self, timeout_s: float) -> Any | None:
        """Return the next message, or None after ``timeout_s`` wall seconds."""
        try:
            return self._queue.get(timeout=max(timeout_s, 0.0))
        except queue.Empty:
            return None

    def wait_for(self, match: Callable[[Any], bool], timeout_s: float) -> Any | None:
        """Return the first message satisfying ``match`` within ``timeout_s`` wall seconds."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.get(remaining)
            if msg is not None and match(msg):
                return msg
        return None


def is_vehicle_heartbeat(msg: Any) -> bool:
    """Return True for a HEARTBEAT from an autopilot (not a GCS, gimbal, ...)."""
    return bool(
        msg.get_type() == "HEARTBEAT"
        and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
        and msg.type not in _NON_VEHICLE_TYPES
    )


class Link:
    """A pymavlink connection served by a receive thread and a heartbeat thread."""

    def __init__(
        self, url: str, *, source_system: int, source_component: int, conn: Any = None
    ) -> None:
        """Open ``url`` with pymavlink, or use ``conn``.

        Args:
            url: pymavlink connection string (with ``conn``: only a name for messages).
            source_system: our MAVLink system id.
            source_component: our component id.
            conn: an open connection with pymavlink's interface (``mav.send``,
                ``recv_match(blocking=, timeout=)``, ``close``), e.g. an in-process
                vehicle's; None opens ``url``.
        """
        # ArduSub-compatible vehicles speak MAVLink 2 (pymavlink would switch on the first
        # v2 frame anyway); choosing it up front keeps the mav object stable for signing.
        # pymavlink's global dialect follows (mavwp's mission files read through it): set
        # here too for a connection given (``conn``), which ``mavlink_connection`` would set.
        os.environ.setdefault("MAVLINK20", "1")
        mavutil.set_dialect("ardupilotmega")
        self.url = url
        try:
            self.conn = conn if conn is not None else mavutil.mavlink_connection(
                url,
                source_system=source_system,
                source_component=source_component,
                dialect="ardupilotmega",
                autoreconnect=False,
            )  # fmt: skip
        except (OSError, ValueError) as exc:
            raise ConnectError(f"cannot open {url}: {exc}") from exc
        self.cond = threading.Condition()
        self.tracker: TelemetryTracker | None = None
        #: What the vehicle said, each text stamped with its time (``ground.texts``).
        self.texts = TextLog()
        self.last_rx_wall = time.monotonic()
        self.lost = 0  # vehicle messages missing from the sequence numbers, ever
        self._last_seq: int | None = None
        #: Messages the receive thread could not read or handle (``_failed``), ever.
        self.rx_errors = 0
        self._rx_error_kinds: set[tuple[str, str]] = set()
        self._grow_receive_buffer()
        self._send_lock = threading.Lock()
        self._subs: list[Subscription] = []
        self._stop = threading.Event()
        self._threads = [
            threading.Thread(target=self._rx_loop, name="ground-rx", daemon=True),
            threading.Thread(target=self._heartbeat_loop, name="ground-hb", daemon=True),
        ]
        for thread in self._threads:
            thread.start()

    @property
    def local_port(self) -> int | None:
        """The local UDP port (useful with ``udpin:127.0.0.1:0``), None for other links."""
        sock: Any = getattr(self.conn, "port", None)
        return int(sock.getsockname()[1]) if hasattr(sock, "getsockname") else None

    def _grow_receive_buffer(self) -> None:
        sock: Any = getattr(self.conn, "port", None)
        if isinstance(sock, socket.socket):
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
            except OSError as exc:  # best effort: the default buffer still works when idle
                _log.debug("cannot grow the receive buffer: %s", exc)

    def send(self, name: str, **fields: Any) -> None:
        """Send one message by name with keyword fields, e.g. ``send("heartbeat", type=6, ...)``.

        Thread safe (pymavlink's sequence numbers and signing state are not).
        """
        msg = getattr(mavlink, f"MAVLink_{name}_message")(**fields)
        with self._send_lock:
            self.conn.mav.send(msg)

    def setup_signing(self, key: bytes) -> None:
        """Sign everything we send with ``key`` (32 bytes, MAVLink 2 signing)."""
        with self._send_lock:
            self.conn.setup_signing(key, sign_outgoing=True)

    @contextmanager
    def subscribe(self, types: set[str]) -> Iterator[Subscription]:
        """Receive copies of every message of ``types`` while the block runs."""
        sub = self.open_subscription(frozenset(types))
        try:
            yield sub
        finally:
            self.close_subscription(sub)

    def open_subscription(self, types: frozenset[str] | None) -> Subscription:
        """Start receiving ``types`` (None: everything); the caller must close it again.

        Call it holding ``cond`` to start at a known message: the tracker's state then and
        the subscription's first message are consecutive.
        """
        sub = Subscription(types)
        with self.cond:
            self._subs.append(sub)
        return sub

    def close_subscription(self, sub: Subscription) -> None:
        """Stop delivering to ``sub`` (idempotent)."""
        with self.cond:
            if sub in self._subs:
                self._subs.remove(sub)

    def close(self) -> None:
        """Stop the threads and close the socket (idempotent, bounded time)."""
        if self._stop.is_set():
            return
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self.conn.close()

    def _rx_loop(self) -> None:
        read = self._read_datagram if isinstance(self.conn, mavutil.mavudp) else self._read_one
        while not self._stop.is_set():
            try:
                msgs = read()
            except (OSError, ValueError) as exc:  # closed socket or garbage
                if self._stop.is_set():
                    return
                _log.debug("receive error: %s", exc)
                continue
            except Exception as exc:  # the thread must outlive any input
                self._failed("reading a datagram", exc)
                continue
            for msg in msgs:
                if msg.get_type() != "BAD_DATA":
                    try:
                        self._dispatch(msg)
                    except Exception as exc:  # as above
                        self._failed(f"handling a {msg.get_type()}", exc)

    def _failed(self, what: str, exc: Exception) -> None:
        """A message the receive thread could not take: said once per kind, then it goes on.

        Without this the thread would end and every wait run into its timeout, blaming a
        silent vehicle.
        """
        key = (what, type(exc).__name__)
        self.rx_errors += 1
        if key not in self._rx_error_kinds:
            self._rx_error_kinds.add(key)
            _log.error("%s on %s failed, skipped (the link goes on): %s: %s", what, self.url,
                       type(exc).__name__, exc, exc_info=exc)  # fmt: skip

    def _read_one(self) -> list[Any]:
        """The next message, through pymavlink's ``recv_match`` (any connection)."""
        msg = self.conn.recv_match(blocking=True, timeout=_RX_POLL_S)
        return [] if msg is None else [msg]

    def _read_datagram(self) -> list[Any]:
        """Every message of the next datagram (UDP), about 3x cheaper than ``recv_match``.

        mavutil's own ``recv`` reads it (and keeps the peer's address, where replies go) and
        its parser decodes it (``ground.parse``: pymavlink's messages, unsigned telemetry
        read faster; signatures checked, as ``recv_match`` does); what is skipped is
        mavutil's per-message bookkeeping (its message table, flight mode, sequence counts),
        which nothing here reads. A client of a SITL at ``--speedup max`` keeps up longer.
        """
        conn = self.conn
        data = conn.recv()
        if not data:
            conn.select(_RX_POLL_S)
            return []
        if conn.first_byte:
            conn.auto_mavlink_version(data)
        return parse_datagram(conn.mav, data)

    def _dispatch(self, msg: Any) -> None:
        with self.cond:
            tracker = self.tracker
            if tracker is not None:
                if not tracker.is_from_vehicle(msg):
                    return
                self._count_lost(msg)
                tracker.update(msg)
                self.last_rx_wall = time.monotonic()
            kind = msg.get_type()
            if kind == "STATUSTEXT" and tracker is not None:
                self.texts.add(tracker.time_boot_s, msg)
            for sub in self._subs:
                if sub.types is None or kind in sub.types:
                    sub.put(msg)
            self.cond.notify_all()

    def _count_lost(self, msg: Any) -> None:
        seq = int(msg.get_seq())
        if self._last_seq is not None:
            self.lost += (seq - self._last_seq - 1) % 256
        self._last_seq = seq

    def _heartbeat_loop(self) -> None:
        while not self._stop.wait(HEARTBEAT_PERIOD_S if self.tracker else 0.2):
            if self.tracker is None:
                continue  # a udpin link has nobody to talk to before the vehicle speaks
            try:
                self.send(
                    "heartbeat",
                    type=mavlink.MAV_TYPE_GCS,
                    autopilot=mavlink.MAV_AUTOPILOT_INVALID,
                    base_mode=0,
                    custom_mode=0,
                    system_status=mavlink.MAV_STATE_ACTIVE,
                    mavlink_version=3,
                )
            except OSError as exc:
                _log.debug("heartbeat send failed: %s", exc)
