"""Upload bookkeeping of the mission protocol: the transfer in progress and its wire messages.

Pure (no sockets, no clocks: time is passed in). ``sitl.mavlink.mission_protocol`` owns the stored
missions and the dispatch; this module holds what one upload needs: the ``Upload`` record, the
checks on each received item (``receive_item``) and the request and ACK messages.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypeAlias

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.mission_items import ItemError, WireItem, validate

Message: TypeAlias = Any  # a pymavlink MAVLink_message (pymavlink ships no type hints)
Client: TypeAlias = tuple[int, int]  # (sysid, compid) of a requester


@dataclass(slots=True)
class Upload:
    """An upload in progress from ``client``: ``count`` items of ``mission_type`` wanted.

    A whole list from seq 0, or a partial write (MISSION_WRITE_PARTIAL_LIST) of seq ``start``
    on; ``total`` is the list's length once written (a DO_JUMP's target must be in it).
    """

    client: Client
    mission_type: int
    count: int
    last_request_s: float
    items: list[WireItem] = field(default_factory=list)
    retries: int = 0
    is_legacy: bool = False
    start: int = 0
    total: int = 0
    is_partial: bool = False

    def __post_init__(self) -> None:
        self.total = max(self.total, self.start + self.count)

    @property
    def next_seq(self) -> int:
        """The seq wanted next."""
        return self.start + len(self.items)


@dataclass(frozen=True, slots=True, kw_only=True)
class Rejection:
    """A received item that ends the upload: MAV_MISSION_RESULT and the reason (for a text)."""

    result: int
    reason: str


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemLimits:
    """Validation limits for uploaded items: depth (m), speed (m/s), home altitude (m)."""

    max_depth_m: float
    max_speed_m_s: float
    home_alt_m: float


def receive_item(up: Upload, msg: Message, *, limits: ItemLimits) -> WireItem | Rejection | None:
    """Check one MISSION_ITEM(_INT) against the upload in progress.

    A legacy MISSION_ITEM switches the upload to legacy requests. Item 0 of a mission (type 0)
    is home and is not validated.

    Args:
        up: The upload the item belongs to (same client).
        msg: The decoded item message.
        limits: Validation limits.

    Returns:
        The item to append, a ``Rejection`` that ends the upload, or None for a repeat of the
        item just received (re-request the next one).
    """
    if msg.get_type() == "MISSION_ITEM":
        up.is_legacy = True
    expected = up.next_seq
    if msg.mission_type != up.mission_type:
        return Rejection(
            result=mavlink.MAV_MISSION_INVALID,
            reason=f"Mission item {msg.seq}: wrong mission_type {msg.mission_type}",
        )
    if msg.seq == expected - 1 and up.items:  # a repeat: re-request the one we want
        return None
    if msg.seq != expected:
        return Rejection(
            result=mavlink.MAV_MISSION_INVALID_SEQUENCE,
            reason=f"Mission item {msg.seq} out of sequence, want {expected}",
        )
    try:
        item = WireItem.from_message(msg)
        if not (up.mission_type == 0 and item.seq == 0):  # item 0 is home: not checked
            validate(item, max_depth_m=limits.max_depth_m, max_speed_m_s=limits.max_speed_m_s,
                     home_alt_m=limits.home_alt_m, count=up.total)  # fmt: skip
    except ItemError as exc:
        return Rejection(result=exc.result, reason=f"Mission {exc}")
    return item


def request_message(up: Upload, now_s: float) -> Message:
    """MISSION_REQUEST_INT (or legacy MISSION_REQUEST) for the next item; restarts the timer."""
    up.last_request_s = now_s
    cls = mavlink.MAVLink_mission_request_message if up.is_legacy else (
        mavlink.MAVLink_mission_request_int_message)  # fmt: skip
    return cls(*up.client, up.next_seq, up.mission_type)


def ack_message(client: Client, mission_type: int, result: int) -> Message:
    """MISSION_ACK with ``result`` (a MAV_MISSION_RESULT) addressed to ``client``."""
    return mavlink.MAVLink_mission_ack_message(*client, result, mission_type)
