"""Who we are on MAVLink, and whether a message is for us: one definition of each.

``Ids`` is the one place the vehicle's system and component ids live (``SYSID_THISMAV``
changes it live); links, the mission protocol and the dispatcher all read this object.
"""

from __future__ import annotations

from typing import Any

#: Broadcast address (target_system / target_component 0 means "everyone").
BROADCAST = 0


class Ids:
    """The vehicle's own MAVLink ids (mutable: SYSID_THISMAV)."""

    __slots__ = ("compid", "sysid")

    def __init__(self, sysid: int, compid: int) -> None:
        self.sysid, self.compid = sysid, compid


def is_for_us(msg: Any, ids: Ids, *, component: bool = True) -> bool:
    """Addressed to this vehicle (or broadcast; target component 0 counts as every component).

    Messages without a target_component field (MANUAL_CONTROL's ``target``, SET_MODE) are
    checked on the system id only; ``component=False`` does that for any message.
    """
    system = getattr(msg, "target_system", None)
    if system is None:
        system = getattr(msg, "target", BROADCAST)
    if system not in (BROADCAST, ids.sysid):
        return False
    if not component or not hasattr(msg, "target_component"):
        return True
    return bool(msg.target_component in (BROADCAST, ids.compid))
