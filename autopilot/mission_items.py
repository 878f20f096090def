"""Typed SI mission items the AUTO-mode executor walks (item 0 is always ``Home``).

Pure data; ``sitl.mavlink.mission_items`` converts MAVLink items into these dataclasses and
``autopilot.mission_executor`` flies them (it re-exports every name here).

Item semantics (a torpedo cannot hover):

* ``Waypoint``: LOS along the leg from the previous waypoint (or from the vehicle's position when
  the leg starts after AUTO entry, a loiter, a heading change or a MISSION_SET_CURRENT) at the
  waypoint's depth. Reached by the rule of ``autopilot.guidance`` (captured within the acceptance
  radius, or passed the perpendicular plane; a pass is reported with ``is_missed``).
* ``Loiter``: circle at depth. Reached (event) when the vehicle gets onto the circle (radial error
  within ``loiter_capture_m``); the item then completes after ``turns`` full turns or
  ``duration_s`` seconds on the circle, as ArduPilot does, or never (NAV_LOITER_UNLIM: neither).
* ``ReturnHome`` (NAV_RETURN_TO_LAUNCH): a waypoint at home (item 0, where home is when the item
  is flown) at the depth held; the end of the mission then surfaces there. ArduSub climbs to
  home's altitude, the surface, on the way; a torpedo cannot steer at the surface (this one,
  0.04 m deep, makes 0.35 m/s and circles), so it comes back submerged.
* ``Delay`` (NAV_DELAY): ``seconds`` circling where the delay starts (the circle's centre to
  starboard, so the vehicle is on it at once) at the depth held; reached when the time is up.
* ``ChangeSpeed``: immediate; sets the speed reference (or resets it to the cruise speed).
* ``ChangeHeading`` (CONDITION_YAW): turns to the heading at the current target depth and
  completes once the heading error is within ``heading_tolerance_rad``.
* ``Condition`` (CONDITION_DELAY, CONDITION_DISTANCE): as ArduPilot's mission library runs
  conditions, the vehicle flies on to the next navigation item at once while the items between
  the condition and it wait: they run when ``seconds`` have passed since the condition began,
  or once the distance to that item's target is below ``distance_m``; if the navigation item
  completes first they are skipped.
* ``Jump`` (DO_JUMP): go on at item ``target``, ``repeat`` times (-1: for ever); then past it.
  The counts start afresh when the mission starts again.
* ``SetHome`` (DO_SET_HOME): home moves to ``location``, or to where the vehicle is (None).
* ``Surface`` (NAV_LAND): depth reference 0 holding the current heading; reached when the depth
  is within ``surface_depth_m``. The mission is then complete.
* ``GuidedEnable`` (NAV_GUIDED_ENABLE): with ``enable``, the mission hands the vehicle to an
  external controller (a companion computer steering it as in GUIDED) until one of the
  ``GuidedLimits`` in force is reached, as ArduSub's ``guided_limit_check``: the time since the
  hand-over, a depth beyond ``max_depth_m`` or above ``min_depth_m``, a horizontal distance
  from where it began beyond ``horizontal_m``; without limits until a GCS moves the mission on.
  Without ``enable`` it completes at once.
* ``GuidedLimits`` (DO_GUIDED_LIMITS): the limits of the hand-overs after it (None: no such
  limit). Like every do-item it runs once the navigation item before it is done (ArduPilot's
  mission library), so the limits of a ``GuidedEnable`` go before it.

A mission that runs out of items without ``Surface`` also surfaces (the safe end for an AUV).
When complete the speed reference is zero once at the surface.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.guidance import Point


@dataclass(frozen=True, slots=True, kw_only=True)
class Home:
    """Mission item 0: home, at the water surface (NED, m)."""

    position: Point


@dataclass(frozen=True, slots=True, kw_only=True)
class Waypoint:
    """NAV_WAYPOINT: ``depth`` in m (positive down); ``acceptance_m`` None = default radius.

    ``is_spline``: a NAV_SPLINE_WAYPOINT, flown as the same straight leg (only its name differs).
    """

    position: Point
    depth: float
    acceptance_m: float | None = None
    is_spline: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class Loiter:
    """NAV_LOITER_TURNS (``turns``), NAV_LOITER_TIME (``duration_s``): a circle at depth.

    ``radius_m`` None = default radius. At most one of ``turns`` / ``duration_s`` is set;
    neither is NAV_LOITER_UNLIM (a circle with no end).
    """

    center: Point
    depth: float
    radius_m: float | None = None
    is_clockwise: bool = True
    turns: float | None = None
    duration_s: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class ChangeSpeed:
    """DO_CHANGE_SPEED: ``speed_m_s`` through water; None = no change; ``is_reset``: cruise."""

    speed_m_s: float | None
    is_reset: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class ChangeHeading:
    """CONDITION_YAW: ``heading`` (rad); if ``is_relative`` an offset, ``direction`` -1 = port."""

    heading: float
    is_relative: bool = False
    direction: int = 1


@dataclass(frozen=True, slots=True, kw_only=True)
class Surface:
    """NAV_LAND: surface where the vehicle is, holding heading."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ReturnHome:
    """NAV_RETURN_TO_LAUNCH: to home (item 0) at the depth held."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Delay:
    """NAV_DELAY: ``seconds`` circling where the delay starts."""

    seconds: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Condition:
    """CONDITION_DELAY (``seconds``) or CONDITION_DISTANCE (``distance_m``, to the next target).

    Exactly one is set; the items after it, up to the next navigation item, wait for it.
    """

    seconds: float | None = None
    distance_m: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Jump:
    """DO_JUMP: on at item ``target``, ``repeat`` times (-1: for ever)."""

    target: int
    repeat: int


@dataclass(frozen=True, slots=True, kw_only=True)
class SetHome:
    """DO_SET_HOME: home to ``location`` (NED, m), or None: to where the vehicle is."""

    location: Point | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class GuidedEnable:
    """NAV_GUIDED_ENABLE: ``enable`` hands the vehicle to an external controller (else: done)."""

    enable: bool = True


@dataclass(frozen=True, slots=True, kw_only=True)
class GuidedLimits:
    """DO_GUIDED_LIMITS: when a hand-over (``GuidedEnable``) ends; None: no such limit.

    Attributes:
        timeout_s: Time since the hand-over began (s).
        max_depth_m: Deeper than this (m, down) ends it (ArduSub's alt_min, -depth).
        min_depth_m: Shallower than this (m) ends it (ArduSub's alt_max).
        horizontal_m: Farther than this from where it began (m) ends it.
    """

    timeout_s: float | None = None
    max_depth_m: float | None = None
    min_depth_m: float | None = None
    horizontal_m: float | None = None


MissionItem = (Home | Waypoint | Loiter | ChangeSpeed | ChangeHeading | Surface | ReturnHome
               | Delay | Condition | Jump | SetHome | GuidedEnable | GuidedLimits)  # fmt: skip
#: The navigation items (ArduPilot's "nav commands"): the others are done on the way.
NAV_ITEMS = (Waypoint, Loiter, Surface, ReturnHome, Delay, GuidedEnable)
