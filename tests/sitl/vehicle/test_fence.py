"""sitl/vehicle/fence.py: AC_Fence's checks on a vehicle's NED position and depth."""

from __future__ import annotations

import pytest

from autopilot.guidance import Point
from sitl.vehicle.fence import (
    ALL_FENCES,
    BACKUP_M,
    CIRCLE,
    MAX_ALT,
    MIN_ALT,
    POLYGON,
    FenceSettings,
    FenceWatch,
    Zone,
    fence_names,
)

HOME = Point(north=0.0, east=0.0)
ON = FenceSettings(enabled=True, types=ALL_FENCES, radius_m=100.0, alt_max_m=0.0,
                   alt_min_m=-20.0)  # fmt: skip
SQUARE = tuple(Point(north=n, east=e) for n, e in ((-50, -50), (-50, 50), (50, 50), (50, -50)))


def at(watch: FenceWatch, north: float, east: float = 0.0, depth: float = 5.0, *, t: float = 0.0,
       settings: FenceSettings = ON):  # fmt: skip
    return watch.check(settings, position=Point(north=north, east=east), depth_m=depth,
                       home=HOME, t=t)  # fmt: skip


def test_circle_breach_is_new_once_again_further_out_and_clears_inside():
    w = FenceWatch()
    assert at(w, 99.0).new == 0
    first = at(w, 100.0, t=1.0)
    assert first.new == CIRCLE
    assert first.outside_m == ((CIRCLE, 0.0),)
    assert at(w, 110.0).new == 0, "want one breach while it stays out"
    assert at(w, 100.0 + BACKUP_M).new == CIRCLE, "want the backup fence 20 m further out"
    assert (w.count, w.breached, w.breach_t) == (2, CIRCLE, 0.0)
    back = at(w, 50.0)
    assert (back.new, back.cleared, w.breached) == (0, CIRCLE, 0)


def test_polygons_inclusion_and_exclusion():
    w = FenceWatch()
    w.zones = (Zone(inclusion=True, vertices=SQUARE),
               Zone(inclusion=False, center=Point(north=20.0, east=0.0), radius_m=5.0))  # fmt: skip
    assert at(w, 0.0).new == 0
    inside_hole = at(w, 21.0)
    assert inside_hole.new == POLYGON, "want a breach inside the exclusion circle"
    assert inside_hole.outside_m[0][1] == pytest.approx(4.0), "4 m inside the 5 m hole"
    assert at(w, 0.0).cleared == POLYGON
    out = at(w, 0.0, 53.0)
    assert out.new == POLYGON
    assert out.outside_m == ((POLYGON, pytest.approx(3.0)),)


def test_every_inclusion_zone_must_hold_the_vehicle():
    w = FenceWatch()
    w.zones = (Zone(inclusion=True, vertices=SQUARE),
               Zone(inclusion=True, center=Point(north=40.0, east=0.0), radius_m=20.0))  # fmt: skip
    assert at(w, 40.0).new == 0, "in both"
    assert at(w, 0.0).new == POLYGON, "in the square, outside the circle: their intersection"


def test_no_zones_no_polygon_fence():
    w = FenceWatch()
    assert w.present(ON) == ALL_FENCES & ~POLYGON
    assert at(w, 0.0, 80.0).new == 0


def test_ceiling_and_a_floor_that_arms_once_above_it():
    w = FenceWatch()
    assert at(w, 0.0, depth=30.0).new == 0, "want the floor unarmed: never above it yet"
    assert at(w, 0.0, depth=17.0).new == 0, "arms at 2 m (the margin) above the floor"
    assert at(w, 0.0, depth=20.0).new == MIN_ALT
    w2 = FenceWatch()
    assert at(w2, 0.0, depth=-0.1).new == MAX_ALT, "alt max 0: breached above the surface"


def test_enable_switches_fences_and_the_parameter_resets_them():
    w, off = FenceWatch(), FenceSettings(types=CIRCLE | MIN_ALT, radius_m=100.0)
    assert w.present(off) == 0
    assert w.enable(off, True) == CIRCLE | MIN_ALT, "DO_FENCE_ENABLE 1 without FENCE_ENABLE"
    assert w.enable(off, False, MIN_ALT) == MIN_ALT
    assert w.present(off) == CIRCLE
    at(w, 150.0, settings=off)
    assert w.breached == CIRCLE
    w.enable(off, False)
    assert at(w, 150.0, settings=off).cleared == CIRCLE, "want a fence switched off cleared"
    assert w.present(FenceSettings(enabled=True, types=CIRCLE)) == CIRCLE, "FENCE_ENABLE 1"


def test_names_as_ac_fence_says_them():
    assert fence_names(CIRCLE) == "Circle fence"
    assert fence_names(MAX_ALT | POLYGON | MIN_ALT) == "Max Alt, Polygon and Min Alt fences"
    assert fence_names(0) == ""
