"""The telemetry snapshot of the current step, each field computed when an encoder first reads it.

A full ``Snapshot`` costs about 90 us on a slow machine (the IMU reading alone 20 us, the frozen
dataclass's 27 fields another 20 us), and most steps with telemetry due send only ATTITUDE,
AHRS2 and VFR_HUD, which read the state and the time. ``LiveSnapshot`` is a ``Snapshot``
whose fields are unset until read; a read computes the field from the vehicle as it is now
and keeps it, so every encoder of one step sees the same values. It is only valid during the
step it was made in (the vehicle's telemetry uses it and drops it at once). ``FIELDS`` holds
one function per ``Snapshot`` field (``tests/sitl/mavlink/test_live_snapshot.py`` checks that
every field has one and that the values equal a full snapshot's).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from autopilot.state import I_X, I_Y
from sitl.geo import lat_lon_e7
from sitl.mavlink.encoders import ned_velocity
from sitl.mavlink.nav_telemetry import ground_velocity, nav_view
from sitl.mavlink.snapshot import MissionStatus, Snapshot


def _time_boot_ms(v: Any) -> int:
    sim = v.sim
    return round(sim.k * sim.dt * 1000.0)


def _state(v: Any) -> Any:
    """What the vehicle knows of its state: the truth, or in an ocean its estimate."""
    sim = v.sim
    return sim.s if sim.ocean_run is None else sim.measurement.copy()


def _lat_lon(v: Any) -> tuple[int, int]:
    s = _state(v)
    return lat_lon_e7(float(s[I_X]), float(s[I_Y]), origin=v.sim.origin)


def _mission(v: Any) -> MissionStatus:
    m = v.sim.mission
    return MissionStatus(seq=m.current_seq, total=len(m.items) - 1, is_active=m.is_active,
                         is_complete=m.is_complete)  # fmt: skip


def _cmd(v: Any) -> tuple[float, float, float]:
    c = v.sim.command
    return (c.delta_s, c.delta_r, c.n)


def _rc(v: Any) -> tuple[int, ...]:
    sim = v.sim
    return sim.pilot.channels(t=sim.t, settings=sim.settings.pilot)


def _params(v: Any) -> Any:
    return v.sim.model.params


#: Snapshot field -> its value from a ``MavlinkVehicle`` now.
FIELDS: dict[str, Callable[[Any], Any]] = {
    "time_boot_ms": _time_boot_ms,
    "unix_usec": lambda v: round(v.boot_unix_s * 1e6) + _time_boot_ms(v) * 1000,
    "state": _state,
    "v_ned": lambda v: ground_velocity(ned_velocity(_state(v)), v.sim),
    "lat_e7": lambda v: _lat_lon(v)[0],
    "lon_e7": lambda v: _lat_lon(v)[1],
    "home": lambda v: v.sim.home,
    "cmd": _cmd,
    "fin_max": lambda v: _params(v).fin_max,
    "rpm_max": lambda v: _params(v).max_rpm,
    "rho_g": lambda v: _params(v).rho * _params(v).g,
    "mode": lambda v: int(v.sim.mode),
    "armed": lambda v: v.sim.armed,
    "failsafe": lambda v: bool(v.sim.failsafes),
    "targets": lambda v: v.sim.targets(),
    "rtf": lambda v: v.rtf,
    "mission": _mission,
    "auto": lambda v: v.auto_target(),
    "home_ned": lambda v: v.sim.home_ned(),
    "sysid": lambda v: v.ids.sysid,
    "battery": lambda v: v.battery_view(),
    "rc": _rc,
    "servo_functions": lambda v: tuple(v.servo_functions),
    "pilot": lambda v: v.pilot_view(),
    "imu": lambda v: v.sim.imu(),
    "surface_depth_m": lambda v: v.sim.settings.surface_depth_m,
    "nav": lambda v: nav_view(v.sim),
}


class _Lazy:
    """A field computed on the first read and kept in the instance (a non-data descriptor)."""

    __slots__ = ("get", "name")

    def __init__(self, name: str, get: Callable[[Any], Any]) -> None:
        self.name, self.get = name, get

    def __get__(self, sn: Any, owner: Any = None) -> Any:
        if sn is None:
            return self
        value = self.get(sn._vehicle)
        sn.__dict__[self.name] = value  # later reads find it before this descriptor
        return value


class _LazyLatLon(_Lazy):
    """Latitude or longitude: one projection gives both."""

    __slots__ = ()

    def __get__(self, sn: Any, owner: Any = None) -> Any:
        if sn is None:
            return self
        lat, lon = _lat_lon(sn._vehicle)
        sn.__dict__.update(lat_e7=lat, lon_e7=lon)
        return lat if self.name == "lat_e7" else lon


class LiveSnapshot(Snapshot):
    """A ``Snapshot`` of a ``MavlinkVehicle``'s current step, its fields computed on first read.

    The fields are descriptors of this class, found before ``Snapshot``'s slots; a computed
    value goes into the instance's ``__dict__`` and shadows its descriptor from then on.
    """

    def __init__(self, vehicle: Any) -> None:  # the dataclass fields stay unset until read
        self.__dict__["_vehicle"] = vehicle

    def filled(self) -> Snapshot:
        """A plain ``Snapshot`` with every field computed now."""
        return Snapshot(**{name: getattr(self, name) for name in FIELDS})


for _name, _get in FIELDS.items():
    _cls = _LazyLatLon if _name in ("lat_e7", "lon_e7") else _Lazy
    setattr(LiveSnapshot, _name, _cls(_name, _get))
