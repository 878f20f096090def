"""LOS and circle guidance geometry: signs, convergence on a kinematic vehicle, waypoint rule."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance import (
    Arrival,
    Point,
    circle_heading,
    los_heading,
    ssa,
    waypoint_arrival,
)

LOOKAHEAD_M = 6.0
ANGLE_TOL_RAD = 1e-9
CONVERGED_M = 0.1  # kinematic vehicle, no lag: the error must die out
SPEED_M_S = 1.5
DT_S = 0.1
R_MAX_RAD_S = math.radians(10.0)  # REMUS-like turn-rate limit
NORTH = (Point(north=0.0, east=0.0), Point(north=100.0, east=0.0))


def fly(heading_of, *, start: Point, psi: float, t_end_s: float):
    """Unicycle at constant speed, heading rate limited, following heading_of(position)."""
    pos = start
    for _ in range(round(t_end_s / DT_S)):
        psi_d = heading_of(pos)
        r = max(-R_MAX_RAD_S, min(R_MAX_RAD_S, 1.0 * ssa(psi_d - psi)))
        psi = ssa(psi + r * DT_S)
        pos = Point(
            north=pos.north + SPEED_M_S * math.cos(psi) * DT_S,
            east=pos.east + SPEED_M_S * math.sin(psi) * DT_S,
        )
    return pos, psi


def test_ssa_range():
    for a in (-10.0, -math.pi, 0.0, math.pi, 3 * math.pi + 0.1, 7.0):
        w = ssa(a)
        assert -math.pi <= w < math.pi
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)


def test_on_path_heading_is_path_angle():
    east_leg = (Point(north=0.0, east=0.0), Point(north=0.0, east=50.0))
    res = los_heading(*east_leg, Point(north=0.0, east=10.0), lookahead_m=LOOKAHEAD_M)
    assert res.heading == pytest.approx(math.pi / 2, abs=ANGLE_TOL_RAD)
    assert res.cross_track == pytest.approx(0.0)
    assert res.along_track == pytest.approx(10.0)


def test_cross_track_sign_starboard_positive_and_steers_to_port():
    # heading north, east of the path = starboard side
    res = los_heading(*NORTH, Point(north=20.0, east=LOOKAHEAD_M), lookahead_m=LOOKAHEAD_M)
    assert res.cross_track == pytest.approx(LOOKAHEAD_M)
    assert res.heading == pytest.approx(-math.pi / 4, abs=ANGLE_TOL_RAD), "want 45 deg to port"
    port = los_heading(*NORTH, Point(north=20.0, east=-3.0), lookahead_m=LOOKAHEAD_M)
    assert port.cross_track < 0.0
    assert port.heading > 0.0


def test_far_off_path_heads_nearly_perpendicular():
    res = los_heading(*NORTH, Point(north=0.0, east=1000.0), lookahead_m=LOOKAHEAD_M)
    assert res.heading == pytest.approx(-math.pi / 2, abs=math.radians(1.0))


@pytest.mark.parametrize("offset_m", [-20.0, 8.0, 30.0])
def test_los_converges_to_the_path(offset_m):
    def heading_of(p):
        return los_heading(*NORTH, p, lookahead_m=LOOKAHEAD_M).heading

    pos, psi = fly(heading_of, start=Point(north=0.0, east=offset_m), psi=0.0, t_end_s=60.0)
    e = los_heading(*NORTH, pos, lookahead_m=LOOKAHEAD_M).cross_track
    assert abs(e) < CONVERGED_M, f"want |e| < {CONVERGED_M} m got {e:.3f} m at t=60 s"
    assert abs(ssa(psi)) < math.radians(1.0)


def test_circle_tangent_on_circle_and_points_at_centre_from_far():
    c = Point(north=0.0, east=0.0)
    on = circle_heading(c, Point(north=15.0, east=0.0), radius_m=15.0, clockwise=True,
                        lookahead_m=LOOKAHEAD_M)  # fmt: skip
    assert on.heading == pytest.approx(math.pi / 2)
    assert on.radial_error == pytest.approx(0.0)
    ccw = circle_heading(c, Point(north=15.0, east=0.0), radius_m=15.0, clockwise=False,
                         lookahead_m=LOOKAHEAD_M)  # fmt: skip
    assert ccw.heading == pytest.approx(-math.pi / 2)
    far = circle_heading(c, Point(north=2000.0, east=0.0), radius_m=15.0, clockwise=True,
                         lookahead_m=LOOKAHEAD_M)  # fmt: skip
    assert abs(ssa(far.heading - math.pi)) < math.radians(1.0), "want pointing at the centre"


@pytest.mark.parametrize("clockwise", [True, False])
def test_circle_converges_to_radius(clockwise):
    c, radius = Point(north=50.0, east=50.0), 20.0

    def heading_of(p):
        return circle_heading(c, p, radius_m=radius, clockwise=clockwise,
                              lookahead_m=LOOKAHEAD_M).heading  # fmt: skip

    pos, _ = fly(heading_of, start=Point(north=0.0, east=0.0), psi=0.0, t_end_s=150.0)
    res = circle_heading(c, pos, radius_m=radius, clockwise=clockwise, lookahead_m=LOOKAHEAD_M)
    # a steady turn of radius R at speed U needs r = U/R = 4.3 deg/s < R_MAX: it must converge
    assert abs(res.radial_error) < 0.5, f"want radius {radius} +- 0.5 m got {res.radial_error}"


def test_waypoint_rule_captured_passed_or_not_yet():
    end = NORTH[1]
    near = los_heading(*NORTH, Point(north=97.0, east=2.0), lookahead_m=LOOKAHEAD_M)
    assert waypoint_arrival(near, distance_m=math.hypot(3.0, 2.0), acceptance_m=5.0) is (
        Arrival.CAPTURED
    )
    beyond = Point(north=100.5, east=12.0)
    past = los_heading(*NORTH, beyond, lookahead_m=LOOKAHEAD_M)
    dist = math.hypot(beyond.north - end.north, beyond.east - end.east)
    assert waypoint_arrival(past, distance_m=dist, acceptance_m=5.0) is Arrival.PASSED
    short = los_heading(*NORTH, Point(north=90.0, east=12.0), lookahead_m=LOOKAHEAD_M)
    assert waypoint_arrival(short, distance_m=15.6, acceptance_m=5.0) is None


def test_bad_lookahead_is_an_error():
    with pytest.raises(ValueError, match="lookahead"):
        los_heading(*NORTH, NORTH[0], lookahead_m=0.0)
