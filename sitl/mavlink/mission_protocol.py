"""The MAVLink mission protocol as a pure state machine (no sockets, no clocks: time is passed in).

``handle(msg, now_s)`` takes one decoded pymavlink message and returns the replies;
``poll(now_s)`` runs the retry/timeout timers. Replies carry their target (sysid, compid) = the
requester's source ids. Texts for the operator (why an upload failed) are kept for the caller
to send (``take_texts``). The mission the vehicle flies, its current item and whether it runs
live in the simulation core (``sitl.vehicle.auto.MissionState``): a completed upload or
partial write of a mission bumps ``version``, and the caller hands ``items`` to the core.

Behaviour (ArduPilot conventions, see docs/missions.md):

* Upload: MISSION_COUNT -> MISSION_REQUEST_INT seq 0..n-1 -> MISSION_ITEM_INT (legacy
  MISSION_ITEM accepted; the requests then switch to legacy MISSION_REQUEST) -> MISSION_ACK.
  A request is repeated after ``retry_s`` without an answer; after ``max_retries`` repeats the
  transfer ends with MAV_MISSION_OPERATION_CANCELLED. Items are validated as they arrive
  (``sitl.mavlink.mission_items.validate``); the first bad item ends the transfer with its
  MAV_MISSION_RESULT and a text for the operator. A repeat of the item just received is
  ignored (the next one is re-requested); any other seq is MAV_MISSION_INVALID_SEQUENCE, a
  different mission_type MAV_MISSION_INVALID.
  Double buffered: only a complete, valid upload replaces the stored mission. A mission's
  upload ends with the text "Flight plan received", as ArduPilot's; an unanswered one with
  "Mission upload timeout".
* Partial write (MAVProxy's ``wp move``, ``wp changealt``, ``wp update``...):
  MISSION_WRITE_PARTIAL_LIST start..end -> MISSION_REQUEST_INT seq start..end -> items ->
  MISSION_ACK, as ArduPilot's ``handle_mission_write_partial_list``: each item replaces the
  stored one of its seq, or is appended (seq = the list's length); a range beyond the list
  (end past the length, end before start) is MAV_MISSION_ERROR with "Flight plan update
  rejected", one while an upload runs MAV_MISSION_DENIED. Either way the stored mission is
  replaced; a running mission goes on with the item it flies (``sitl.vehicle.auto``).
* Item 0 of a mission (type 0) is home. An uploaded item 0 is accepted without checks and
  discarded (home is the vehicle's, set with ``set_home``); a download returns home as item 0.
* MISSION_SET_CURRENT is the vehicle's business (the core's current item), not this module's.
* A second MISSION_COUNT from the same client restarts its upload; from another client, or a
  MISSION_CLEAR_ALL from another client, is answered MAV_MISSION_DENIED while busy.
* Download: MISSION_REQUEST_LIST -> MISSION_COUNT; MISSION_REQUEST_INT / MISSION_REQUEST ->
  MISSION_ITEM_INT / MISSION_ITEM, answered statelessly from the stored mission at any time.
* Mission types 0 (mission), 1 (fence) and 2 (rally) are each stored; fence and rally may be
  empty (count 0). MISSION_CLEAR_ALL with type 255 clears all three.
* MISSION_CLEAR_ALL of the mission (type 0 or 255) while it runs (``running``: AUTO, not
  finished) is MAV_MISSION_ERROR, as ArduPilot's ``AP_Mission::clear`` refuses it, with the
  text "Mission clear refused: mission running (AUTO)"; nothing is
  cleared. A MISSION_COUNT of 0 still empties it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.mission_executor import MissionItem
from sitl.geo import Home
from sitl.mavlink.addressing import Ids, is_for_us
from sitl.mavlink.mission_items import ItemError, WireItem, home_item, to_fence, to_mission
from sitl.mavlink.mission_transfer import (
    Client,
    ItemLimits,
    Message,
    Rejection,
    Upload,
    ack_message,
    receive_item,
    request_message,
)
from sitl.vehicle.events import Severity
from sitl.vehicle.fence import Zone

__all__ = ["MISSION_MESSAGES", "MISSION_TYPES", "MISSION_TYPE_ALL", "Client", "Message",
           "MissionProtocol"]  # fmt: skip

log = logging.getLogger(__name__)
MISSION_TYPES = (0, 1, 2)
MISSION_TYPE_ALL = 255


class MissionProtocol:
    """Vehicle side of the mission protocol for one vehicle component.

    Args:
        ids: Our MAVLink ids (read at every message: SYSID_THISMAV may change them).
        max_depth_m: Items deeper than this are rejected (m).
        home: Home (water surface); item 0 of every download.
        origin: NED origin for typed items; defaults to ``home``.
        max_speed_m_s: DO_CHANGE_SPEED above this is rejected (m/s).
        retry_s: Re-request an unanswered item after this long (s).
        max_retries: Unanswered repeats before the upload is cancelled.
        max_items: Largest accepted MISSION_COUNT (MAV_MISSION_NO_SPACE above).
        running: Whether the vehicle runs the mission now (MISSION_CLEAR_ALL is refused).
    """

    def __init__(
        self,
        *,
        ids: Ids,
        max_depth_m: float = 100.0,
        home: Home,
        origin: Home | None = None,
        max_speed_m_s: float = 5.0,
        retry_s: float = 1.0,
        max_retries: int = 5,
        max_items: int = 700,
        running: Callable[[], bool] = lambda: False,
    ) -> None:
        self.ids = ids
        self.max_depth_m, self.max_speed_m_s = max_depth_m, max_speed_m_s
        self.retry_s, self.max_retries, self.max_items = retry_s, max_retries, max_items
        self._home = home
        self._origin = origin if origin is not None else home
        self._stored: dict[int, tuple[WireItem, ...]] = {0: (home_item(home),), 1: (), 2: ()}
        self._items: tuple[MissionItem, ...] = ()
        self._upload: Upload | None = None
        self._last_done: tuple[Client, int, int] | None = None  # client, type, last seq
        self._texts: list[tuple[Severity, str]] = []
        self._running = running
        self.version = 0  # +1 each time the mission (type 0) is replaced, edited or cleared
        self._fence: tuple[Zone, ...] = ()
        self.fence_version = 0  # +1 each time the fence (type 1) is replaced or cleared

    # ----- public API -------------------------------------------------------------------------

    @property
    def items(self) -> tuple[MissionItem, ...]:
        """The accepted mission as typed SI items of seq 1..n (home, item 0, is not here)."""
        return self._items

    @property
    def fence(self) -> tuple[Zone, ...]:
        """The accepted fence (type 1) as geofence zones (NED)."""
        return self._fence

    @property
    def is_busy(self) -> bool:
        """True while an upload is in progress."""
        return self._upload is not None

    @property
    def home(self) -> Home:
        """Home position (the water surface above the launch point)."""
        return self._home

    def wire_items(self, mission_type: int = 0) -> tuple[WireItem, ...]:
        """Stored items of one type as a download returns them (type 0: item 0 = home)."""
        return self._stored[mission_type]

    def set_home(self, home: Home) -> None:
        """Home moved (DO_SET_HOME): item 0 of downloads follows (the mission is unchanged)."""
        self._home = home
        self._stored[0] = (home_item(home), *self._stored[0][1:])

    def abort_transfer(self) -> None:
        """End an upload in progress without a reply (the vehicle rebooted)."""
        self._upload = None

    def take_texts(self) -> list[tuple[Severity, str]]:
        """Texts for the operator since the last call (why an upload failed, ...), by severity."""
        out, self._texts = self._texts, []
        return out

    def handle(self, msg: Message, now_s: float) -> list[Message]:
        """Process one received message; returns the replies (empty if not a mission message)."""
        handler = _HANDLERS.get(msg.get_type())
        if handler is None or not is_for_us(msg, self.ids):
            return []
        client = (msg.get_srcSystem(), msg.get_srcComponent())
        return handler(self, msg, client, now_s)

    def poll(self, now_s: float) -> list[Message]:
        """Run timers: re-request an unanswered item, cancel a stalled upload."""
        up = self._upload
        if up is None or now_s - up.last_request_s < self.retry_s - 1e-9:  # float sim times
            return []
        if up.retries >= self.max_retries:
            self._upload = None
            log.warning("mission upload from %s timed out", up.client)
            self._texts.append((Severity.WARNING, "Mission upload timeout"))  # ArduPilot's
            return [self._ack(up.client, up.mission_type, mavlink.MAV_MISSION_OPERATION_CANCELLED)]
        up.retries += 1
        return [request_message(up, now_s)]

    # ----- handlers ---------------------------------------------------------------------------

    def _on_count(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        mtype = msg.mission_type
        if mtype not in MISSION_TYPES:
            return [self._ack(client, mtype, mavlink.MAV_MISSION_UNSUPPORTED)]
        if self._upload is not None and self._upload.client != client:
            self._texts.append((Severity.WARNING, "Mission upload denied: busy"))
            return [self._ack(client, mtype, mavlink.MAV_MISSION_DENIED)]
        self._upload = None
        if msg.count > self.max_items:
            return [self._ack(client, mtype, mavlink.MAV_MISSION_NO_SPACE)]
        if msg.count == 0:
            self._clear(mtype)
            return [self._ack(client, mtype, mavlink.MAV_MISSION_ACCEPTED)]
        self._upload = Upload(client=client, mission_type=mtype, count=msg.count,
                               last_request_s=now_s)  # fmt: skip
        return [request_message(self._upload, now_s)]

    def _on_item(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        up = self._upload
        if up is None or up.client != client:
            if self._last_done == (client, msg.mission_type, msg.seq):
                return [self._ack(client, msg.mission_type, mavlink.MAV_MISSION_ACCEPTED)]
            log.info("ignoring %s seq %d from %s: no upload", msg.get_type(), msg.seq, client)
            return []
        limits = ItemLimits(max_depth_m=self.max_depth_m, max_speed_m_s=self.max_speed_m_s,
                            home_alt_m=self._home.alt_m)  # fmt: skip
        item = receive_item(up, msg, limits=limits)
        if item is None:  # a repeat: re-request the one we want
            return [request_message(up, now_s)]
        if isinstance(item, Rejection):
            return self._fail(up, item.result, item.reason)
        up.items.append(item)
        up.retries = 0
        if len(up.items) < up.count:
            return [request_message(up, now_s)]
        return self._commit(up)

    def _on_write_partial(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        mtype = msg.mission_type
        if mtype not in MISSION_TYPES:
            return [self._ack(client, mtype, mavlink.MAV_MISSION_UNSUPPORTED)]
        if self._upload is not None:  # it may be writing the items this one would edit
            self._texts.append((Severity.WARNING, "Mission upload denied: busy"))
            return [self._ack(client, mtype, mavlink.MAV_MISSION_DENIED)]
        n, start, end = len(self._stored[mtype]), msg.start_index, msg.end_index
        if not (0 <= start <= n and 0 <= end <= n and start <= end):
            self._texts.append((Severity.WARNING, "Flight plan update rejected"))
            return [self._ack(client, mtype, mavlink.MAV_MISSION_ERROR)]
        self._upload = Upload(client=client, mission_type=mtype, count=end - start + 1,
                              last_request_s=now_s, start=start, total=n,
                              is_partial=True)  # fmt: skip
        return [request_message(self._upload, now_s)]

    def _commit(self, up: Upload) -> list[Message]:
        self._upload = None
        items = tuple(up.items)
        if up.is_partial:  # into the stored list: replaced in place, or one appended
            old = self._stored[up.mission_type]
            items = old[: up.start] + items + old[up.start + len(items) :]
        if up.mission_type == 0:
            items = (home_item(self._home), *items[1:])
            self._items = to_mission(items, home=self._home, origin=self._origin)
            self.version += 1
            self._texts.append((Severity.INFO, "Flight plan received"))
        elif up.mission_type == 1:
            try:
                self._fence = to_fence(items, origin=self._origin)
            except ItemError as exc:
                return self._fail(up, exc.result, f"Mission {exc}")
            self.fence_version += 1
        self._stored[up.mission_type] = items
        self._last_done = (up.client, up.mission_type, up.next_seq - 1)
        log.info("mission type %d accepted: %d items from %d", up.mission_type, up.count,
                 up.start)  # fmt: skip
        return [self._ack(up.client, up.mission_type, mavlink.MAV_MISSION_ACCEPTED)]

    def _on_request_list(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        mtype = msg.mission_type
        if mtype not in MISSION_TYPES:
            return [self._ack(client, mtype, mavlink.MAV_MISSION_UNSUPPORTED)]
        count = len(self._stored[mtype])
        return [mavlink.MAVLink_mission_count_message(*client, count, mtype)]

    def _on_request(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        mtype = msg.mission_type
        if mtype not in MISSION_TYPES:
            return [self._ack(client, mtype, mavlink.MAV_MISSION_UNSUPPORTED)]
        stored = self._stored[mtype]
        if not 0 <= msg.seq < len(stored):
            return [self._ack(client, mtype, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        item = stored[msg.seq]
        if msg.get_type() == "MISSION_REQUEST":
            return [item.to_float_message(client)]
        return [item.to_int_message(client)]

    def _on_clear(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        mtype = msg.mission_type
        if mtype not in (*MISSION_TYPES, MISSION_TYPE_ALL):
            return [self._ack(client, mtype, mavlink.MAV_MISSION_UNSUPPORTED)]
        if self._upload is not None and self._upload.client != client:
            return [self._ack(client, mtype, mavlink.MAV_MISSION_DENIED)]
        if mtype in (0, MISSION_TYPE_ALL) and self._running():
            self._texts.append((Severity.WARNING, "Mission clear refused: mission running (AUTO)"))
            return [self._ack(client, mtype, mavlink.MAV_MISSION_ERROR)]
        self._upload = None
        for t in MISSION_TYPES if mtype == MISSION_TYPE_ALL else (mtype,):
            self._clear(t)
        return [self._ack(client, mtype, mavlink.MAV_MISSION_ACCEPTED)]

    def _on_ack(self, msg: Message, client: Client, now_s: float) -> list[Message]:
        up = self._upload
        if up is not None and up.client == client and msg.mission_type == up.mission_type:
            log.info("mission upload cancelled by %s (result %d)", client, msg.type)
            self._upload = None  # the client gave up; the stored mission is untouched
        return []

    # ----- helpers ----------------------------------------------------------------------------

    def _clear(self, mission_type: int) -> None:
        if mission_type == 0:
            self._stored[0] = (home_item(self._home),)
            self._items = ()
            self.version += 1
        else:
            self._stored[mission_type] = ()
            if mission_type == 1:
                self._fence, self.fence_version = (), self.fence_version + 1

    def _fail(self, up: Upload, result: int, reason: str) -> list[Message]:
        self._upload = None
        log.warning("mission upload from %s rejected: %s", up.client, reason)
        self._texts.append((Severity.WARNING, reason))
        return [self._ack(up.client, up.mission_type, result)]

    _ack = staticmethod(ack_message)


_HANDLERS = {
    "MISSION_COUNT": MissionProtocol._on_count,
    "MISSION_WRITE_PARTIAL_LIST": MissionProtocol._on_write_partial,
    "MISSION_ITEM_INT": MissionProtocol._on_item,
    "MISSION_ITEM": MissionProtocol._on_item,
    "MISSION_REQUEST_LIST": MissionProtocol._on_request_list,
    "MISSION_REQUEST_INT": MissionProtocol._on_request,
    "MISSION_REQUEST": MissionProtocol._on_request,
    "MISSION_CLEAR_ALL": MissionProtocol._on_clear,
    "MISSION_ACK": MissionProtocol._on_ack,
}
#: The messages the protocol takes (the vehicle routes them here).
MISSION_MESSAGES = frozenset(_HANDLERS)
