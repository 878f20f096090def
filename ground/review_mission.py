"""A recording's mission as a timeline: each item begun, when it was done, how it ended.

The vehicle says each mission item as it begins, as ArduPilot's mission library does
("Mission: 3 WP", "Mission: 5 Jump 1/3"), a waypoint reached ("Reached command #3") or
passed ("Missed waypoint #3 by 4.9 m"), and the end ("Mission complete..."); remus-sitl
records them on ``/events``. ``remus-ground review`` reads them back into one row per item
begun: a navigation item is done when the next one begins (or the mission completes); a
do-item or a condition has only its start. An item begun again (a jump, AUTO resumed) is a
row of its own.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace

from ground.review_events import RunEvent
from ground.tables import text_table

#: ArduPilot's names (``AP_Mission::Mission_Command::type``) of the navigation items.
NAV_NAMES = frozenset({"WP", "SplineWP", "LoitUnlim", "LoitTurns", "LoitTime", "RTL", "Land",
                       "Delay", "GuidedEnable"})  # fmt: skip
_BEGUN = re.compile(r"^Mission: (\d+) (\S+(?: \d+/-?\d+)?)$")
_REACHED = re.compile(r"^Reached command #(\d+)$")
_MISSED = re.compile(r"^Missed waypoint #(\d+) by ([\d.]+) m$")
_COMPLETE = "Mission complete"


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionRow:
    """One mission item begun.

    Attributes:
        seq: The item's number.
        item: Its name as the vehicle said it ("WP", "LoitTurns", "Jump 1/3").
        began_s: When it began (s of simulated time).
        done_s: When it was done (the next navigation item begun, or the mission complete);
            NaN for a do-item or a condition, or a navigation item still flown at the end.
        missed_m: How far a waypoint was passed outside its radius (m); NaN if it was not.
        reached: Whether the vehicle said the waypoint was reached.
    """

    seq: int
    item: str
    began_s: float
    done_s: float
    missed_m: float
    reached: bool

    @property
    def is_nav(self) -> bool:
        """Whether it is a navigation item (the others are done as they begin)."""
        return self.item in NAV_NAMES


def mission_of(events: Sequence[RunEvent]) -> list[MissionRow]:
    """The mission's rows from a run's events (none without a mission), in time order."""
    rows: list[MissionRow] = []
    flown: int | None = None  # the row of the navigation item being flown
    for e in sorted(events, key=lambda x: x.t_s):
        if (begun := _BEGUN.match(e.text)) is not None:
            row = MissionRow(seq=int(begun.group(1)), item=begun.group(2), began_s=e.t_s,
                             done_s=math.nan, missed_m=math.nan, reached=False)  # fmt: skip
            if row.is_nav:
                if flown is not None:
                    rows[flown] = replace(rows[flown], done_s=e.t_s)
                flown = len(rows)
            rows.append(row)
        elif flown is None:
            continue
        elif (hit := _REACHED.match(e.text) or _MISSED.match(e.text)) is not None:
            if int(hit.group(1)) == rows[flown].seq:
                missed = float(hit.group(2)) if hit.re is _MISSED else math.nan
                rows[flown] = replace(rows[flown], reached=hit.re is _REACHED, missed_m=missed)
        elif e.text.startswith(_COMPLETE):
            rows[flown] = replace(rows[flown], done_s=e.t_s)
            flown = None
    return rows


def render_mission(rows: Sequence[MissionRow]) -> str:
    """The review's mission table ("-": not a navigation item, or not done by the end)."""

    def t(x: float) -> str:
        return "-" if not math.isfinite(x) else f"{x:.2f}"

    head = ("seq", "item", "began [s]", "done [s]", "took [s]", "how")
    cells = []
    for r in rows:
        how = (f"missed by {r.missed_m:.1f} m" if math.isfinite(r.missed_m)
               else "reached" if r.reached else "")  # fmt: skip
        cells.append((str(r.seq), r.item, t(r.began_s), t(r.done_s),
                      t(r.done_s - r.began_s), how))  # fmt: skip
    note = "mission: each item as it began; a navigation item is done when the next one begins"
    lines = [x.rstrip() for x in text_table([head, *cells], left=(1, 5))]
    return "\n".join([*lines, "", note])
