"""MAVLink mission items -> SI items: geodesy, depth sign, validation and conversion."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.guidance import Point
from autopilot.mission_executor import (
    ChangeHeading,
    ChangeSpeed,
    Condition,
    Delay,
    GuidedEnable,
    GuidedLimits,
    Jump,
    Loiter,
    ReturnHome,
    SetHome,
    Surface,
    Waypoint,
)
from sitl.geo import Home, geo_of, ned_of
from sitl.mavlink.mission_items import ItemError, WireItem, to_mission, to_typed, validate

ORIGIN = Home(lat_deg=41.524, lon_deg=-70.671, alt_m=0.0)
M_PER_DEG_LAT = 111_318.845  # ArduPilot's LOCATION_SCALING_FACTOR * 1e7
GEO_TOL_M = 1e-6
LIMITS = {"max_depth_m": 100.0, "max_speed_m_s": 5.0, "home_alt_m": 0.0}


def wp(**kw) -> WireItem:
    base = {"seq": 1, "frame": 3, "command": 16, "x": 415250000, "y": -706700000, "z": -12.0}
    base.update(kw)
    return WireItem(**base)


def test_geo_to_ned_scaling_and_inverse():
    p = ned_of(ORIGIN.lat_deg + 1e-3, ORIGIN.lon_deg + 1e-3, origin=ORIGIN)
    want_east = M_PER_DEG_LAT * 1e-3 * math.cos(math.radians(ORIGIN.lat_deg))
    assert p.north == pytest.approx(M_PER_DEG_LAT * 1e-3, abs=GEO_TOL_M)
    assert p.east == pytest.approx(want_east, abs=GEO_TOL_M)
    back = geo_of(Point(north=123.0, east=-45.0), origin=ORIGIN)
    again = ned_of(back.lat_deg, back.lon_deg, origin=ORIGIN)
    assert (again.north, again.east) == pytest.approx((123.0, -45.0), abs=GEO_TOL_M)


def test_waypoint_depth_is_minus_relative_alt():
    item = to_typed(wp(z=-12.0, param2=3.0), home=ORIGIN, origin=ORIGIN)
    assert isinstance(item, Waypoint)
    assert item.depth == pytest.approx(12.0)
    assert item.acceptance_m == pytest.approx(3.0)
    assert to_typed(wp(param2=0.0), home=ORIGIN, origin=ORIGIN).acceptance_m is None


def test_absolute_frame_depth_uses_home_altitude():
    home = Home(lat_deg=ORIGIN.lat_deg, lon_deg=ORIGIN.lon_deg, alt_m=2.0)
    item = to_typed(wp(frame=0, z=-8.0), home=home, origin=ORIGIN)
    assert item.depth == pytest.approx(10.0)


def test_loiter_sign_gives_direction_and_default_radius():
    ccw = to_typed(wp(command=18, param1=2.0, param3=-20.0), home=ORIGIN, origin=ORIGIN)
    assert isinstance(ccw, Loiter)
    assert not ccw.is_clockwise
    assert ccw.radius_m == 20.0
    assert ccw.turns == 2.0
    assert ccw.duration_s is None
    timed = to_typed(wp(command=19, param1=30.0, param3=0.0), home=ORIGIN, origin=ORIGIN)
    assert timed.is_clockwise
    assert timed.radius_m is None
    assert timed.duration_s == 30.0


def test_do_items_and_land():
    assert to_typed(wp(command=21, frame=3, x=0, y=0, z=0.0), home=ORIGIN, origin=ORIGIN) == (
        Surface()
    )
    speed = to_typed(wp(command=178, frame=2, param2=1.2), home=ORIGIN, origin=ORIGIN)
    assert speed == ChangeSpeed(speed_m_s=1.2)
    keep = to_typed(wp(command=178, frame=2, param2=-1.0), home=ORIGIN, origin=ORIGIN)
    reset = to_typed(wp(command=178, frame=2, param2=-2.0), home=ORIGIN, origin=ORIGIN)
    assert keep == ChangeSpeed(speed_m_s=None)
    assert reset == ChangeSpeed(speed_m_s=None, is_reset=True)
    yaw = to_typed(wp(command=115, frame=2, param1=90.0, param3=-1.0, param4=1.0),
                   home=ORIGIN, origin=ORIGIN)  # fmt: skip
    assert yaw == ChangeHeading(heading=math.pi / 2, is_relative=True, direction=-1)


@pytest.mark.parametrize(
    ("changes", "want"),
    [
        ({"z": 1.0}, mavlink.MAV_MISSION_INVALID_PARAM7),
        ({"z": -101.0}, mavlink.MAV_MISSION_INVALID_PARAM7),
        ({"param2": -1.0}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"x": 0, "y": 0}, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        ({"x": 950_000_000}, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        ({"frame": 11}, mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
        ({"command": 18, "param1": 0.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 19, "param1": 10.0, "param3": 3.0}, mavlink.MAV_MISSION_INVALID_PARAM3),
        ({"command": 178, "param2": 9.0}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"command": 178, "param2": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"command": 115, "param1": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 115, "param3": 2.0}, mavlink.MAV_MISSION_INVALID_PARAM3),
        ({"command": 17, "param3": -5.0}, mavlink.MAV_MISSION_INVALID_PARAM3),
        ({"command": 17, "frame": 2}, mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
        ({"command": 82, "x": 0, "y": 0}, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        ({"command": 93, "param1": -1.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 93, "param1": math.inf}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 112, "param1": -2.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 114, "param1": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 177, "param1": 1.0, "param2": 1.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 177, "param1": 0.0, "param2": 1.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 177, "param1": 2.5, "param2": 1.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 177, "param1": math.nan, "param2": 1.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 177, "param1": 2.0, "param2": -2.0}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"command": 177, "param1": 2.0, "param2": math.inf}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"command": 179, "param1": 2.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 179, "frame": 2}, mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
        ({"command": 92, "param1": -1.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 92, "param1": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 222, "param1": -5.0}, mavlink.MAV_MISSION_INVALID_PARAM1),
        ({"command": 222, "param2": 5.0}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"command": 222, "param2": -5.0, "param3": -10.0}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"command": 222, "param3": math.nan}, mavlink.MAV_MISSION_INVALID_PARAM3),
        ({"command": 222, "param4": -1.0}, mavlink.MAV_MISSION_INVALID_PARAM4),
        ({"command": 183}, mavlink.MAV_MISSION_UNSUPPORTED),
        ({"command": 201}, mavlink.MAV_MISSION_UNSUPPORTED),
        ({"mission_type": 1}, mavlink.MAV_MISSION_UNSUPPORTED),
    ],
)
def test_validate_rejects_with_the_right_result(changes, want):
    with pytest.raises(ItemError) as err:
        validate(wp(**changes), **LIMITS)
    assert err.value.result == want, f"want {want} got {err.value.result}: {err.value}"
    assert "item 1" in str(err.value)


def test_jump_target_must_be_an_item_of_the_upload():
    jump = wp(seq=3, command=177, frame=2, x=0, y=0, z=0.0, param1=4.0, param2=1.0)
    validate(jump, **LIMITS)  # the upload's size unknown: any item >= 1
    validate(jump, **LIMITS, count=5)
    with pytest.raises(ItemError) as err:
        validate(jump, **LIMITS, count=4)
    assert err.value.result == mavlink.MAV_MISSION_INVALID_PARAM1
    assert "beyond the last item (4 items)" in str(err.value)


def test_new_commands_are_accepted_as_planners_send_them():
    """What QGC and MAVProxy write: no location where the command has none, frame 2 or 3."""
    for item in (
        wp(command=17, param3=-20.0), wp(command=82), wp(command=20, frame=2, x=0, y=0, z=0.0),
        wp(command=93, frame=2, x=0, y=0, z=0.0, param1=30.0, param2=-1, param3=-1, param4=-1),
        wp(command=112, frame=2, x=0, y=0, z=0.0, param1=5.0),
        wp(command=114, frame=2, x=0, y=0, z=0.0, param1=25.0),
        wp(seq=3, command=177, frame=2, x=0, y=0, z=0.0, param1=1.0, param2=-1.0),
        wp(command=179, frame=2, x=0, y=0, z=0.0, param1=1.0),
        wp(command=179, frame=0, param1=0.0),
        wp(command=92, frame=2, x=0, y=0, z=0.0, param1=1.0),  # QGC: MAV_FRAME_MISSION, no place
        wp(command=92, frame=3, param1=0.0),
        wp(command=222, frame=2, x=0, y=0, z=0.0, param1=60, param2=-30, param3=-2, param4=50),
        wp(command=222, frame=2, x=0, y=0, z=0.0),
    ):  # fmt: skip
        validate(item, **LIMITS)


def test_new_commands_to_typed_items():
    def typed(**kw):
        return to_typed(wp(**kw), home=ORIGIN, origin=ORIGIN)

    here = ned_of(41.525, -70.67, origin=ORIGIN)
    assert typed(command=17, param3=-20.0) == Loiter(center=here, depth=12.0, radius_m=20.0,
                                                     is_clockwise=False)  # fmt: skip
    assert typed(command=82, param2=9.0) == Waypoint(position=here, depth=12.0, is_spline=True)
    assert typed(command=20, frame=2, x=0, y=0, z=0.0) == ReturnHome()
    assert typed(command=93, frame=2, param1=30.0, param2=-1.0) == Delay(seconds=30.0)
    assert typed(command=112, frame=2, param1=5.0) == Condition(seconds=5.0)
    assert typed(command=114, frame=2, param1=25.0) == Condition(distance_m=25.0)
    assert typed(command=177, frame=2, param1=2.0, param2=-1.0) == Jump(target=2, repeat=-1)
    assert typed(command=179, param1=1.0) == SetHome(), "param1 1: where the vehicle is"
    assert typed(command=179, frame=2, x=0, y=0, z=0.0) == SetHome(), "no location: here"
    assert typed(command=92, frame=2, param1=1.0) == GuidedEnable()
    assert typed(command=92, frame=2, param1=0.0) == GuidedEnable(enable=False)
    assert typed(command=222, frame=2, param1=60.0, param2=-30.0, param3=-2.0,
                 param4=50.0) == GuidedLimits(timeout_s=60.0, max_depth_m=30.0, min_depth_m=2.0,
                                              horizontal_m=50.0), "alt = -depth"  # fmt: skip
    assert typed(command=222, frame=2) == GuidedLimits(), "0: no such limit (ArduSub)"
    at = typed(command=179, frame=0, param1=0.0)
    assert isinstance(at, SetHome)
    assert at.location is not None
    assert (at.location.north, at.location.east) == pytest.approx((here.north, here.east))


def test_validate_accepts_surface_and_max_depth_waypoint():
    validate(wp(z=0.0), **LIMITS)
    validate(wp(z=-100.0), **LIMITS)
    validate(wp(command=21, x=0, y=0, z=0.0), **LIMITS)


def test_legacy_item_with_nan_latitude_is_rejected():
    msg = mavlink.MAVLink_mission_item_message(1, 1, 1, 3, 16, 0, 1, 0, 0, 0, 0, math.nan, 0, -5, 0)
    with pytest.raises(ItemError) as err:
        WireItem.from_message(msg)
    assert err.value.result == mavlink.MAV_MISSION_INVALID_PARAM5_X


def test_to_mission_leaves_item_0_to_the_vehicle():
    """Item 0 is home, which the vehicle owns (``MissionState`` puts it first)."""
    mission = to_mission([wp(seq=0), wp()], home=ORIGIN, origin=ORIGIN)
    assert len(mission) == 1
    assert isinstance(mission[0], Waypoint)


def test_fence_circles_and_polygons_become_zones():
    from sitl.mavlink.mission_items import to_fence

    def fence(command: int, param1: float, x: int = 415250000, seq: int = 0) -> WireItem:
        return WireItem(seq=seq, frame=0, command=command, param1=param1, x=x, y=-706700000,
                        mission_type=1)  # fmt: skip

    ret = fence(5000, 0.0)
    hole = fence(5004, 12.5, seq=1)
    tri = [fence(5001, 3.0, x=415250000 + 1000 * i, seq=2 + i) for i in range(3)]
    zones = to_fence([ret, hole, *tri], origin=ORIGIN)
    assert len(zones) == 2, "want the return point left out"
    assert (zones[0].inclusion, zones[0].radius_m) == (False, 12.5)
    at = ned_of(41.525, -70.67, origin=ORIGIN)
    assert zones[0].center is not None
    assert (zones[0].center.north, zones[0].center.east) == pytest.approx((at.north, at.east))
    assert zones[1].inclusion
    assert len(zones[1].vertices) == 3
    for bad, want in (
        ([fence(5003, 0.0)], "want a radius > 0 m"),
        (tri[:2], r"want 3 \(>= 3\) vertices"),
        ([fence(5002, 2.0), fence(5002, 2.0, seq=1)], r"want 2 \(>= 3\) vertices"),
    ):
        with pytest.raises(ItemError, match=want) as err:
            to_fence(bad, origin=ORIGIN)
        assert err.value.result == mavlink.MAV_MISSION_INVALID_PARAM1
