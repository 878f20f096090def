"""Home and the one flat-earth projection between lat/lon and the NED tangent plane.

The vehicle's world is NED about a fixed origin (home at boot, at the water surface). Lat/lon
exist only at the boundaries (MAVLink positions, mission items, the command line), and every
conversion goes through the two functions here, with ArduPilot's scaling (``LOCATION_SCALING
_FACTOR`` = 0.011131884502145034 m per 1e-7 deg of latitude, i.e. an Earth radius of
6 378 100 m), so that a waypoint uploaded as lat/lon comes back as the same lat/lon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.guidance import Point
from autopilot.jit import jitable

#: Metres per degree of latitude (ArduPilot's LOCATION_SCALING_FACTOR * 1e7).
M_PER_DEG_LAT = 0.011131884502145034 * 1e7
#: The Earth radius that scaling implies (m): M_PER_DEG_LAT = radius * pi / 180.
EARTH_RADIUS_M = M_PER_DEG_LAT * 180.0 / math.pi


@dataclass(frozen=True, slots=True, kw_only=True)
class GeoPoint:
    """A geodetic position: latitude, longitude (deg) and altitude AMSL (m)."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Home:
    """Home at the water surface: lat/lon (deg), surface altitude AMSL (m), heading (rad, NED).

    At boot home is also the NED origin; DO_SET_HOME moves home, never the origin.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    heading: float = 0.0

    @property
    def position(self) -> GeoPoint:
        """Home as a geodetic point."""
        return GeoPoint(lat_deg=self.lat_deg, lon_deg=self.lon_deg, alt_m=self.alt_m)


def ned_of(lat_deg: float, lon_deg: float, *, origin: Home | GeoPoint) -> Point:
    """NED position (m) of a lat/lon (deg) about ``origin`` (flat earth)."""
    north = (lat_deg - origin.lat_deg) * M_PER_DEG_LAT
    east = (lon_deg - origin.lon_deg) * M_PER_DEG_LAT * math.cos(math.radians(origin.lat_deg))
    return Point(north=north, east=east)


@jitable
def lat_lon_deg(
    north_m: float, east_m: float, lat0_deg: float, lon0_deg: float
) -> tuple[float, float]:
    """The projection of ``geo_of`` on numbers: lat/lon (deg) of a NED point about lat0/lon0.

    Plain Python from Python, compiled inside the telemetry's framer
    (``sitl.mavlink.state_frames``).
    """
    lat = lat0_deg + north_m / M_PER_DEG_LAT
    lon = lon0_deg + east_m / (M_PER_DEG_LAT * math.cos(math.radians(lat0_deg)))
    return (lat, lon)


@jitable
def deg_e7(deg: float) -> int:
    """A latitude or longitude (deg) in MAVLink's degE7 integers."""
    return round(deg * 1e7)


def _lat_lon(north_m: float, east_m: float, origin: Home | GeoPoint) -> tuple[float, float]:
    return lat_lon_deg(north_m, east_m, origin.lat_deg, origin.lon_deg)


def geo_of(point: Point, *, origin: Home | GeoPoint) -> GeoPoint:
    """Inverse of ``ned_of``: the lat/lon (deg) of a NED point; altitude = the origin's."""
    lat, lon = _lat_lon(point.north, point.east, origin)
    return GeoPoint(lat_deg=lat, lon_deg=lon, alt_m=origin.alt_m)


def lat_lon_e7(north_m: float, east_m: float, *, origin: Home | GeoPoint) -> tuple[int, int]:
    """The MAVLink encoding (degE7 integers) of a NED point's lat/lon.

    ``geo_of``'s projection with no point objects: the telemetry projects at 10 Hz.
    """
    lat, lon = _lat_lon(north_m, east_m, origin)
    return (deg_e7(lat), deg_e7(lon))


#: The ArduSub autotest start (Tools/autotest/ardusub.py): lat, lon (deg), 0 m, heading 185 deg.
DEFAULT_HOME = Home(lat_deg=33.810313, lon_deg=-118.393867, alt_m=0.0, heading=math.radians(185.0))
