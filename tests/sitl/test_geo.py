"""sitl/geo.py: the flat-earth projection and its MAVLink (degE7) encoding."""

from __future__ import annotations

from autopilot.guidance import Point
from sitl.geo import DEFAULT_HOME, GeoPoint, geo_of, lat_lon_e7, ned_of

POINTS = [(0.0, 0.0), (123.456, -78.9), (-5000.0, 2500.25), (1.0e5, -3.0e4)]
ROUND_TRIP_TOL_M = 1e-6


def test_lat_lon_e7_is_the_rounded_projection_of_geo_of():
    for origin in (DEFAULT_HOME, GeoPoint(lat_deg=-45.5, lon_deg=170.25, alt_m=3.0)):
        for north, east in POINTS:
            g = geo_of(Point(north=north, east=east), origin=origin)
            want = (round(g.lat_deg * 1e7), round(g.lon_deg * 1e7))
            got = lat_lon_e7(north, east, origin=origin)
            assert got == want, f"({north}, {east}) m about {origin}: want {want} got {got}"


def test_ned_of_inverts_geo_of():
    for north, east in POINTS:
        g = geo_of(Point(north=north, east=east), origin=DEFAULT_HOME)
        p = ned_of(g.lat_deg, g.lon_deg, origin=DEFAULT_HOME)
        err = max(abs(p.north - north), abs(p.east - east))
        assert err <= ROUND_TRIP_TOL_M, f"want ({north}, {east}) m (± 1 um) got {p}"
