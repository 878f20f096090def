"""The telemetry snapshot of the current step, each field computed when an encoder first reads it.

A full ``Snapshot`` costs about 90 us on a slow machine (the IMU reading alone 20 us, the frozen
dataclass's 27 fields another 20 us), and most steps with telemetry due send only ATTITUDE,
AHRS2 and VFR_HUD, which read the state and the time. ``LiveSnapshot`` is a ``Snapshot``
whose fields are unset until read (but for its two clocks, which nearly every message reads
and which it takes when it is made); a read computes the field from the vehicle as it is now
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
from sitl.mavlink.nav_telemetry import ground_velocity, nav_view
from sitl.mavlink.snapshot import (
    AutoTarget,
    BatteryView,
    FenceView,
    MissionStatus,
    PilotView,
    Snapshot,
    TruthView,
)
from sitl.mavlink.state_values import ned_velocity


def clocks(vehicle: Any) -> tuple[int, int]:
    """A vehicle's clocks at its current step: (time_boot_ms, unix_usec) (ms, us).

    Simulated time since boot and the simulated UNIX time; nearly every message carries one,
    so a snapshot takes both when it is made.
    """
    sim = vehicle.sim
    ms: int = round(sim.k * sim.dt * 1000.0)
    return ms, round(vehicle.boot_unix_s * 1e6) + ms * 1000


def _state(sn: Any) -> list[float]:
    """What the vehicle knows of its state: the truth, or in an ocean its estimate.

    As Python floats: the encoders' arithmetic on them is several times cheaper than on
    numpy scalars, and gives the same bits.
    """
    s: list[float] = sn._vehicle.sim.measurement.tolist()  # the truth in the default ocean
    return s


def _lat_lon(sn: Any) -> tuple[int, int]:
    s = sn.state
    return lat_lon_e7(s[I_X], s[I_Y], origin=sn._vehicle.sim.origin)


def _truth(sn: Any) -> TruthView | None:
    imu = sn.imu  # its specific force is the plant's, in an ocean too (``sensed_imu``)
    if imu is None:
        return None
    sim = sn._vehicle.sim
    s = sim.s.tolist()
    lat, lon = lat_lon_e7(s[I_X], s[I_Y], origin=sim.origin)
    return TruthView(state=s, accel=imu.accel, lat_e7=lat, lon_e7=lon)


def _mission(sn: Any) -> MissionStatus:
    m = sn._vehicle.sim.mission
    return MissionStatus(seq=m.current_seq, total=len(m.items) - 1, is_active=m.is_active,
                         is_complete=m.is_complete)  # fmt: skip


def _cmd(sn: Any) -> tuple[float, float, float]:
    c = sn._vehicle.sim.command
    return (c.delta_s, c.delta_r, c.n)


def _rc(sn: Any) -> tuple[int, ...]:
    sim = sn._vehicle.sim
    channels: tuple[int, ...] = sim.pilot.channels(t=sim.t, settings=sim.settings.pilot)
    return channels


def _pilot(sn: Any) -> PilotView:
    """The joystick's gain and holds, for NAMED_VALUE_FLOAT."""
    joy = sn._vehicle.sim.pilot.joystick
    return PilotView(gain=joy.gain, input_hold=joy.input_hold, roll_pitch=joy.roll_pitch)


def _battery(sn: Any) -> BatteryView | None:
    """The pack for BATTERY_STATUS / SYS_STATUS (None: no battery modelled)."""
    energy = sn._vehicle.sim.energy
    p = energy.params
    if p is None:
        return None
    st = energy.state
    return BatteryView(
        voltage_v=st.voltage_v, current_a=st.current_a, used_mah=st.used_ah * 1000.0,
        used_wh=st.used_wh, remaining=st.soc(p), time_remaining_s=st.time_remaining_s(p),
        level=int(energy.level), is_empty=energy.is_empty,
    )  # fmt: skip


def _auto_target(sn: Any) -> AutoTarget | None:
    """AUTO's (or a goto's) guidance as telemetry, None when neither runs."""
    sim = sn._vehicle.sim
    ref = sim.auto_reference()
    if ref is None:
        return None
    lat = lon = None
    if ref.target is not None:
        lat, lon = lat_lon_e7(ref.target.north, ref.target.east, origin=sim.origin)
    return AutoTarget(
        lat_e7=lat, lon_e7=lon, depth=ref.depth, nav_bearing=ref.heading,
        target_bearing=ref.target_bearing, wp_dist=ref.wp_dist, cross_track=ref.cross_track,
    )  # fmt: skip


def _fence(sn: Any) -> FenceView | None:
    """The geofence, None while no fence is on and none breached."""
    sim = sn._vehicle.sim
    watch = sim.fence
    on = watch.present(sim.settings.fence)
    if not on and not watch.breached:
        return None
    t = watch.breach_t
    return FenceView(on=on, breached=watch.breached, count=watch.count,
                     breach_ms=0 if t is None else round(t * 1000.0))  # fmt: skip


def _rho_g(sn: Any) -> float:
    p = sn._vehicle.sim.model.params
    rho_g: float = p.rho * p.g
    return rho_g


#: Snapshot field -> its value from a ``LiveSnapshot``'s vehicle now (and its fields so far).
FIELDS: dict[str, Callable[[Any], Any]] = {
    "time_boot_ms": lambda sn: clocks(sn._vehicle)[0],
    "unix_usec": lambda sn: clocks(sn._vehicle)[1],
    "state": _state,
    "v_ned": lambda sn: ground_velocity(ned_velocity(sn.state), sn._vehicle.sim),
    "lat_e7": lambda sn: _lat_lon(sn)[0],
    "lon_e7": lambda sn: _lat_lon(sn)[1],
    "home": lambda sn: sn._vehicle.sim.home,
    "cmd": _cmd,
    "fin_max": lambda sn: sn._vehicle.sim.model.params.fin_max,
    "rpm_max": lambda sn: sn._vehicle.sim.model.params.max_rpm,
    "rho_g": _rho_g,
    "mode": lambda sn: int(sn._vehicle.sim.mode),
    "armed": lambda sn: sn._vehicle.sim.armed,
    "failsafe": lambda sn: bool(sn._vehicle.sim.failsafes),
    "targets": lambda sn: sn._vehicle.sim.targets(),
    "rtf": lambda sn: sn._vehicle.rtf,
    "mission": _mission,
    "auto": _auto_target,
    "home_ned": lambda sn: sn._vehicle.sim.home_ned(),
    "origin": lambda sn: sn._vehicle.sim.origin,
    "sysid": lambda sn: sn._vehicle.ids.sysid,
    "battery": _battery,
    "rc": _rc,
    "servo_functions": lambda sn: tuple(sn._vehicle.servo_functions),
    "pilot": _pilot,
    "imu": lambda sn: sn._vehicle.sim.imu(),
    "surface_depth_m": lambda sn: sn._vehicle.sim.settings.surface_depth_m,
    "nav": lambda sn: nav_view(sn._vehicle.sim),
    "fence": _fence,
    "truth": _truth,
}


class _Lazy:
    """A field computed on the first read and kept in the instance (a non-data descriptor)."""

    __slots__ = ("get", "name")

    def __init__(self, name: str, get: Callable[[Any], Any]) -> None:
        self.name, self.get = name, get

    def __get__(self, sn: Any, owner: Any = None) -> Any:
        if sn is None:
            return self
        value = sn.__dict__[self.name] = self.get(sn)  # later reads find it first
        return value


class _LazyLatLon(_Lazy):
    """Latitude or longitude: one projection gives both."""

    __slots__ = ()

    def __get__(self, sn: Any, owner: Any = None) -> Any:
        if sn is None:
            return self
        lat, lon = _lat_lon(sn)
        sn.__dict__.update(lat_e7=lat, lon_e7=lon)
        return lat if self.name == "lat_e7" else lon


class LiveSnapshot(Snapshot):
    """A ``Snapshot`` of a ``MavlinkVehicle``'s current step, its fields computed on first read.

    The fields are descriptors of this class, found before ``Snapshot``'s slots; a computed
    value goes into the instance's ``__dict__`` and shadows its descriptor from then on.
    """

    def __init__(self, vehicle: Any) -> None:
        """The snapshot of ``vehicle`` now: its clocks taken, the other fields unset until read."""
        d = self.__dict__
        d["_vehicle"] = vehicle
        d["time_boot_ms"], d["unix_usec"] = clocks(vehicle)

    def filled(self) -> Snapshot:
        """A plain ``Snapshot`` with every field computed now."""
        return Snapshot(**{name: getattr(self, name) for name in FIELDS})


for _name, _get in FIELDS.items():
    _cls = _LazyLatLon if _name in ("lat_e7", "lon_e7") else _Lazy
    setattr(LiveSnapshot, _name, _cls(_name, _get))
