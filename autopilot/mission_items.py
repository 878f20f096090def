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
  ``duration_s`` seconds on the circle, as ArduPilot does.
* ``ChangeSpeed``: immediate; sets the speed reference (or resets it to the cruise speed).
* ``ChangeHeading`` (CONDITION_YAW): turns to the heading at the current target depth and
  completes once the heading error is within ``heading_tolerance_rad``.
* ``Surface`` (NAV_LAND): depth reference 0 holding the current heading; reached when the depth
  is within ``surface_depth_m``. The mission is then complete.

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
    """NAV_WAYPOINT: ``depth`` in m (positive down); ``acceptance_m`` None = default radius."""

    position: Point
    depth: float
    acceptance_m: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Loiter:
    """NAV_LOITER_TURNS (``turns``) or NAV_LOITER_TIME (``duration_s``): a circle at depth.

    ``radius_m`` None = default radius. Exactly one of ``turns`` / ``duration_s`` is set.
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


MissionItem = Home | Waypoint | Loiter | ChangeSpeed | ChangeHeading | Surface
NAV_ITEMS = (Waypoint, Loiter, Surface)
