"""Connecting to a vehicle: the first HEARTBEAT, its ids, what kind it is, its rpm limit.

:class:`Connection` is the base of :class:`ground.vehicle.Vehicle`: it owns the
:class:`ground.link.Link` and the facts learnt at connect time, which every command needs.
"""

from __future__ import annotations

import hashlib
import math
import time
from typing import Self

from ground import commands
from ground.errors import ConnectError
from ground.identity import Identity, Kind, identify
from ground.link import Link, is_vehicle_heartbeat
from ground.telemetry import Telemetry, TelemetryTracker

#: Propeller limit of the REMUS 100 SITL's default vehicle (rpm); rpm <-> throttle % on the wire.
#: Used when the vehicle has no ``RPM_MAX`` parameter.
REMUS_MAX_RPM = 6000.0
#: Wall seconds to wait for ``RPM_MAX`` from a vehicle that is not remus-sitl (which may well
#: not have it; remus-sitl gets the full ACK timeout, as it must answer).
RPM_MAX_READ_S = 1.0


def signing_key(text: str) -> bytes:
    """A MAVLink 2 signing key from text (``--signing-key``, the pytest fixture's option).

    64 hex digits are the 32-byte key itself; anything else is a passphrase, hashed with
    SHA-256 (as MAVProxy's ``signing setup`` and ``remus-sitl --signing-key`` do), so every
    side accepts the same text.

    Raises:
        ValueError: ``text`` is empty.
    """
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) == 32:
        return key
    if not text:
        raise ValueError("want 64 hex digits or a non-empty passphrase")
    return hashlib.sha256(text.encode()).digest()


class Connection:
    """The link to one vehicle and what was learnt when it connected."""

    def __init__(self, link: Link, *, ack_timeout_s: float, max_rpm: float | None) -> None:
        self._link = link
        self.ack_timeout_s = ack_timeout_s
        self._read_max_rpm = max_rpm is None
        self.max_rpm = REMUS_MAX_RPM if max_rpm is None else max_rpm
        self.target_system = 0
        self.target_component = 0
        self.identity = Identity(kind=Kind.OTHER)
        #: Whether the vehicle echoes accepted setpoints (None: learn from the first one).
        self.echoes_setpoints: bool | None = None

    @classmethod
    def listen(
        cls,
        url: str = "udpin:127.0.0.1:0",
        *,
        source_system: int = 255,
        source_component: int = 190,
        ack_timeout_s: float = 3.0,
        max_rpm: float | None = None,
    ) -> Self:
        """Open the link without waiting; call :meth:`wait` next (``local_port`` is bound)."""
        link = Link(url, source_system=source_system, source_component=source_component)
        return cls(link, ack_timeout_s=ack_timeout_s, max_rpm=max_rpm)

    @classmethod
    def connect(
        cls,
        url: str,
        *,
        timeout_s: float = 10.0,
        source_system: int = 255,
        source_component: int = 190,
        signing_key: bytes | None = None,
        ack_timeout_s: float = 3.0,
        max_rpm: float | None = None,
    ) -> Self:
        """Open ``url`` (pymavlink syntax, e.g. ``udpin:127.0.0.1:14550``) and wait for a vehicle.

        Args:
            url: pymavlink connection string.
            timeout_s: wall seconds to wait for the vehicle's HEARTBEAT.
            source_system: our MAVLink system id (255 = the usual GCS id).
            source_component: our component id (190 = MAV_COMP_ID_MISSIONPLANNER).
            signing_key: 32-byte MAVLink 2 signing key; outgoing packets are signed.
            ack_timeout_s: wall seconds to wait for each answer a command needs (its
                COMMAND_ACK, then the HEARTBEAT or echo that confirms it).
            max_rpm: the vehicle's propeller limit (rpm), for rpm <-> throttle % on the wire;
                None reads the vehicle's ``RPM_MAX`` parameter at connect (REMUS_MAX_RPM if
                it has none).

        Raises:
            ConnectError: nothing answered on ``url`` within ``timeout_s``.
        """
        vehicle = cls.listen(
            url,
            source_system=source_system,
            source_component=source_component,
            ack_timeout_s=ack_timeout_s,
            max_rpm=max_rpm,
        )
        try:
            vehicle.wait(timeout_s=timeout_s, signing_key=signing_key)
        except BaseException:
            vehicle.close()
            raise
        return vehicle

    @property
    def link(self) -> Link:
        """The MAVLink link (subscribe to it to see every message the vehicle sends)."""
        return self._link

    @property
    def url(self) -> str:
        """The pymavlink URL of the link."""
        return self._link.url

    @property
    def local_port(self) -> int | None:
        """The local UDP port we listen on (None for non-UDP links)."""
        return self._link.local_port

    def wait(self, *, timeout_s: float = 10.0, signing_key: bytes | None = None) -> None:
        """Wait for the first vehicle HEARTBEAT, lock onto its ids and find out what it is.

        After the HEARTBEAT: AUTOPILOT_VERSION (which kind of vehicle, whether it echoes
        setpoints) and, with ``max_rpm=None``, the ``RPM_MAX`` parameter.
        """
        if signing_key is not None and len(signing_key) != 32:
            raise ValueError(f"signing_key must be 32 bytes, got {len(signing_key)}")
        with self._link.subscribe({"HEARTBEAT"}) as sub:
            beat = sub.wait_for(is_vehicle_heartbeat, timeout_s)
        if beat is None:
            raise ConnectError(f"no vehicle heartbeat on {self.url} within {timeout_s:g} s")
        if signing_key is not None:
            self._link.setup_signing(signing_key)
        self.target_system = beat.get_srcSystem()
        self.target_component = beat.get_srcComponent()
        self.identity = identify(self._ctx(), beat)
        self.echoes_setpoints = self.identity.echoes
        if self._read_max_rpm:
            wait_s = self.ack_timeout_s if self.identity.steppable else RPM_MAX_READ_S
            value = commands.read_param(self._ctx(), "RPM_MAX", timeout_s=wait_s)
            if value is not None and math.isfinite(value) and value > 0.0:
                self.max_rpm = value  # else REMUS_MAX_RPM
        tracker = TelemetryTracker(
            target_system=self.target_system,
            target_component=self.target_component,
            max_rpm=self.max_rpm,
        )
        tracker.update(beat)
        with self._link.cond:
            self._link.tracker = tracker
            self._link.last_rx_wall = time.monotonic()

    def close(self) -> None:
        """Close the link (idempotent)."""
        self._link.close()

    def _ctx(self) -> commands.Context:
        return commands.Context(
            link=self._link,
            target_system=self.target_system,
            target_component=self.target_component,
            ack_timeout_s=self.ack_timeout_s,
        )

    def _live(self) -> Telemetry:
        """The latest telemetry the link has folded in (free-running view)."""
        with self._link.cond:
            tracker = self._link.tracker
            return tracker.snapshot() if tracker else Telemetry()
