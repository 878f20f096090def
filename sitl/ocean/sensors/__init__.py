"""The vehicle's sensors: depth, AHRS, compass (required), DVL, GPS, USBL (optional).

Each sensor module holds its spec (a frozen dataclass read from ``[sensors.NAME]``), the
packing of its constants into the ocean's parameter vector, the draw of its per-run biases,
and its compiled sample function. A sample function is the sensor's pure step: it reads its
parameters, its own state, the truth and its noise, and writes only its next state and its
reading into the ocean state (``sitl.ocean.layout``); the per-step kernel calls it on the step
grid at the sensor's rate.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sitl.ocean.fields import EnvironmentFileError, check_keys, subtable
from sitl.ocean.sensors.ahrs import AhrsSpec, parse_ahrs
from sitl.ocean.sensors.compass import CompassSpec, parse_compass
from sitl.ocean.sensors.depth import DepthSpec, parse_depth
from sitl.ocean.sensors.dvl import DvlSpec, parse_dvl
from sitl.ocean.sensors.gps import GpsSpec, parse_gps
from sitl.ocean.sensors.usbl import UsblSpec, parse_usbl

REQUIRED = ("depth", "ahrs", "compass")
OPTIONAL = ("dvl", "gps", "usbl")


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorSuite:
    """The sensors fitted to the vehicle (None: not fitted)."""

    depth: DepthSpec
    ahrs: AhrsSpec
    compass: CompassSpec
    dvl: DvlSpec | None = None
    gps: GpsSpec | None = None
    usbl: UsblSpec | None = None


def parse_sensors(table: Mapping[str, Any], *, path: str = "sensors") -> SensorSuite:
    """Read ``[sensors]``: ``[sensors.depth]``, ``.ahrs``, ``.compass`` and optional others.

    Raises:
        EnvironmentFileError: an unknown or missing sensor, or a bad key inside one.
    """
    check_keys(table, set(REQUIRED + OPTIONAL), path=path)
    for name in REQUIRED:
        if name not in table:
            raise EnvironmentFileError(f"missing table '{path}.{name}' (required with [{path}])")

    def section(name: str) -> Mapping[str, Any]:
        found = subtable(table, name, path=f"{path}.{name}")
        assert found is not None
        return found

    def optional(name: str) -> Mapping[str, Any] | None:
        return subtable(table, name, path=f"{path}.{name}")

    dvl, gps, usbl = optional("dvl"), optional("gps"), optional("usbl")
    return SensorSuite(
        depth=parse_depth(section("depth"), path=f"{path}.depth"),
        ahrs=parse_ahrs(section("ahrs"), path=f"{path}.ahrs"),
        compass=parse_compass(section("compass"), path=f"{path}.compass"),
        dvl=None if dvl is None else parse_dvl(dvl, path=f"{path}.dvl"),
        gps=None if gps is None else parse_gps(gps, path=f"{path}.gps"),
        usbl=None if usbl is None else parse_usbl(usbl, path=f"{path}.usbl"),
    )


__all__ = [
    "AhrsSpec",
    "CompassSpec",
    "DepthSpec",
    "DvlSpec",
    "GpsSpec",
    "SensorSuite",
    "UsblSpec",
    "parse_sensors",
]
