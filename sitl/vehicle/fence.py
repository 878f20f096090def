"""The geofence: ArduPilot's AC_Fence checks in a vehicle's NED frame (pure of I/O).

Four fences, ArduPilot's ``FENCE_TYPE`` bits, on the navigation's position (what the vehicle
knows) with home at the water surface, so altitude = -depth:

* ``MAX_ALT`` (1): breached at an altitude >= ``FENCE_ALT_MAX`` (for a submarine a ceiling
  below the surface when negative);
* ``CIRCLE`` (2): breached at ``FENCE_RADIUS`` or more from home;
* ``POLYGON`` (4): the uploaded fence (mission type 1): breached outside any inclusion
  polygon or circle, or inside any exclusion one (all inclusion zones at once: their
  intersection, ArduPilot's default);
* ``MIN_ALT`` (8): breached at an altitude <= ``FENCE_ALT_MIN``, a floor (the deepest the
  vehicle may go); it arms itself once the vehicle is ``FENCE_MARGIN`` above it.

A breach is new once (then again ``BACKUP_M`` further out, as AC_Fence's backup fences) and
clears as soon as the vehicle is back inside. ``FenceWatch.check`` gives the new breaches
and the cleared ones of one check; what the vehicle does about them is the caller's.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.guidance import Point

MAX_ALT, CIRCLE, POLYGON, MIN_ALT = 1, 2, 4, 8
ALL_FENCES = MAX_ALT | CIRCLE | POLYGON | MIN_ALT
#: AC_Fence's names of the fences, in bit order (its messages: "Circle fence breached").
NAMES = {MAX_ALT: "Max Alt", CIRCLE: "Circle", POLYGON: "Polygon", MIN_ALT: "Min Alt"}
#: A breached fence breaches again this much further out (m): AC_Fence's backup fences.
BACKUP_M = 20.0


class FenceAction(enum.IntEnum):
    """FENCE_ACTION: what a new breach does (ArduSub itself only reports)."""

    REPORT = 0
    SURFACE = 1


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceSettings:
    """The FENCE_* parameters (SI; altitudes up from the surface, so depth = -altitude).

    Attributes:
        enabled: FENCE_ENABLE. types: FENCE_TYPE (the bits above). action: FENCE_ACTION.
        alt_max_m: FENCE_ALT_MAX. alt_min_m: FENCE_ALT_MIN. radius_m: FENCE_RADIUS.
        margin_m: FENCE_MARGIN.
    """

    enabled: bool = False
    types: int = MAX_ALT | CIRCLE | POLYGON
    action: FenceAction = FenceAction.REPORT
    alt_max_m: float = 100.0
    alt_min_m: float = -10.0
    radius_m: float = 300.0
    margin_m: float = 2.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Zone:
    """One zone of the uploaded fence: a polygon (``vertices``) or a circle (``radius_m``)."""

    inclusion: bool
    vertices: tuple[Point, ...] = ()
    center: Point | None = None
    radius_m: float = 0.0

    def distance_out(self, p: Point) -> float:
        """How far ``p`` is on the wrong side of the zone's edge (m; <= 0: on the right side)."""
        inside = _inside_circle(p, self) if self.center is not None else _inside(p, self.vertices)
        edge = _edge_distance(p, self)
        return (-edge if inside else edge) if self.inclusion else (edge if inside else -edge)


def _inside_circle(p: Point, zone: Zone) -> bool:
    assert zone.center is not None
    return math.hypot(p.north - zone.center.north, p.east - zone.center.east) < zone.radius_m


def _inside(p: Point, vertices: Sequence[Point]) -> bool:
    """Whether ``p`` is inside the polygon (even-odd ray casting along east)."""
    inside = False
    n = len(vertices)
    for i in range(n):
        a, b = vertices[i], vertices[(i + 1) % n]
        if (a.north > p.north) != (b.north > p.north):
            east = a.east + (p.north - a.north) * (b.east - a.east) / (b.north - a.north)
            if p.east < east:
                inside = not inside
    return inside


def _edge_distance(p: Point, zone: Zone) -> float:
    """Distance from ``p`` to the zone's edge (m)."""
    if zone.center is not None:
        d = math.hypot(p.north - zone.center.north, p.east - zone.center.east)
        return abs(d - zone.radius_m)
    best = math.inf
    v = zone.vertices
    for i in range(len(v)):
        a, b = v[i], v[(i + 1) % len(v)]
        dn, de = b.north - a.north, b.east - a.east
        seg = dn * dn + de * de
        u = 0.0 if seg == 0.0 else ((p.north - a.north) * dn + (p.east - a.east) * de) / seg
        u = min(max(u, 0.0), 1.0)
        best = min(best, math.hypot(p.north - a.north - u * dn, p.east - a.east - u * de))
    return best


def fence_names(fences: int) -> str:
    """AC_Fence's words for a set of fences: "Circle fence", "Max Alt and Polygon fences"."""
    names = [NAMES[bit] for bit in (MAX_ALT, CIRCLE, POLYGON, MIN_ALT) if fences & bit]
    if not names:
        return ""
    text = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    return f"{text} fence{'s' if len(names) > 1 else ''}"


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceCheck:
    """One check: the fences on, those newly breached and cleared, how far out each is (m)."""

    on: int = 0
    new: int = 0
    cleared: int = 0
    outside_m: tuple[tuple[int, float], ...] = ()


class FenceWatch:
    """The fence state of one vehicle: zones, the fences on, the breaches and their count.

    The fences on follow FENCE_ENABLE (all of FENCE_TYPE, or none) whenever it changes, and
    ``enable`` (MAV_CMD_DO_FENCE_ENABLE) switches some on or off in between without
    touching the parameter, as AC_Fence does.
    """

    def __init__(self, zones: tuple[Zone, ...] = ()) -> None:
        #: The uploaded fence (mission type 1) as zones; empty: no polygon fence.
        self.zones = zones
        self.enabled_fences = 0
        self.breached = 0
        self.count = 0
        #: When the last new breach happened (simulated s), None before any.
        self.breach_t: float | None = None
        self._last_enabled = False
        self._floor_armed = False
        self._backup: dict[int, float] = {}

    def _follow(self, settings: FenceSettings) -> None:
        if settings.enabled != self._last_enabled:
            self._last_enabled = settings.enabled
            self.enabled_fences = settings.types & ALL_FENCES if settings.enabled else 0

    def present(self, settings: FenceSettings) -> int:
        """The fences that are on: enabled, of the types set, with zones for the polygon."""
        self._follow(settings)
        on = self.enabled_fences & settings.types & ALL_FENCES
        return on if self.zones else on & ~POLYGON

    def enable(self, settings: FenceSettings, on: bool, fences: int = ALL_FENCES) -> int:
        """Switch the fences of ``fences`` (of FENCE_TYPE) on or off; the ones that changed."""
        self._follow(settings)
        mask = settings.types & fences & ALL_FENCES
        now = self.enabled_fences | mask if on else self.enabled_fences & ~mask
        changed, self.enabled_fences = now ^ self.enabled_fences, now
        return changed

    def check(
        self, settings: FenceSettings, *, position: Point, depth_m: float, home: Point, t: float
    ) -> FenceCheck:
        """Check the fences at a position and depth (NED, m) at time ``t`` (s)."""
        on = self.present(settings)
        if not on and not self.breached:
            return FenceCheck()
        altitude = -depth_m
        if not on & MIN_ALT:
            self._floor_armed = False
        elif altitude >= settings.alt_min_m + settings.margin_m:
            self._floor_armed = True
        out: dict[int, float] = {}  # fence -> how far beyond it (m; < 0 inside)
        if on & MAX_ALT:
            out[MAX_ALT] = altitude - settings.alt_max_m
        if on & MIN_ALT and self._floor_armed:
            out[MIN_ALT] = settings.alt_min_m - altitude
        if on & CIRCLE:
            d = math.hypot(position.north - home.north, position.east - home.east)
            out[CIRCLE] = d - settings.radius_m
        if on & POLYGON:
            out[POLYGON] = max(z.distance_out(position) for z in self.zones)
        new, cleared = 0, self.breached & ~on  # a fence switched off is no longer breached
        for bit, beyond in out.items():
            if beyond >= 0.0:
                backup = self._backup.get(bit)
                if not self.breached & bit or (backup is not None and beyond >= backup):
                    new |= bit
                    self._backup[bit] = beyond + BACKUP_M
            elif self.breached & bit:
                cleared |= bit
                self._backup.pop(bit, None)
        self.breached = (self.breached | new) & ~cleared
        if new:
            self.count += 1
            self.breach_t = t
        return FenceCheck(on=on, new=new, cleared=cleared,
                          outside_m=tuple((b, out[b]) for b in sorted(out) if new & b))  # fmt: skip
