"""What the vehicle knows, on the wire: telemetry in an ocean (``sitl.ocean``, docs/ocean.md).

In the default environment (perfect sensors, still water) none of this runs and every message
reports the truth as it always did. In an ocean the snapshot carries the navigation estimate
and a ``NavView``, and:

* GLOBAL_POSITION_INT, LOCAL_POSITION_NED, VFR_HUD, ATTITUDE, AHRS2 report the estimate
  (VFR_HUD airspeed = the estimated speed through the water, groundspeed over ground);
* GPS_RAW_INT has a 3D fix only while the receiver has one (``Health.GPS``): under water
  NO_FIX (1) with 0 satellites and the last fix's position, NO_GPS (0) without a receiver;
* SYS_STATUS health: AHRS -> gyro, accel, AHRS; compass -> mag; depth -> absolute pressure;
  the position estimate (EKF horizontal position) -> GPS, the position source; the DVL's
  bottom lock -> LASER_POSITION (present with a DVL, as ArduPilot reports a rangefinder);
* EKF_STATUS_REPORT flags: AHRS -> ATTITUDE; depth -> POS_VERT_ABS; DVL bottom or water
  track -> VELOCITY_HORIZ, VELOCITY_VERT, POS_HORIZ_REL, PRED_POS_HORIZ_REL; bottom track also
  POS_VERT_AGL; a GPS or USBL fix -> POS_HORIZ_ABS, PRED_POS_HORIZ_ABS. The variances are
  ArduPilot's normalised test ratios (GCSs warn at 0.5 and flag at 0.8..1): position
  ``pos_sd_m / POS_SD_UNIT_M``, the others 0 while their sensor is valid and 1 when not;
* DISTANCE_SENSOR (EXTRA3, as ArduSub's rangefinder): the DVL altitude, orientation
  PITCH_270 (25, downward), type ULTRASOUND (acoustic), none without bottom lock;
* SCALED_PRESSURE2: the depth sensor's pressure reading;
* NAMED_VALUE_FLOAT ``NavErr``: the horizontal distance estimate - truth (m), the SITL's debug
  value for scripts and scenarios (a real vehicle cannot know it); ``RFTarget`` in SURFTRAK:
  the wanted altitude (m), as ArduSub sends it.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.angles import ssa
from autopilot.state import I_PHI, I_PSI, I_THETA, I_Z
from sitl.core import Simulation
from sitl.geo import lat_lon_e7
from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import NavView, Snapshot
from sitl.mavlink.state_values import WATER_TEMPERATURE_CDEG, with_current
from sitl.ocean import Health
from sitl.ocean.layout import E_CURRENT
from sitl.vehicle.modes import Mode

#: pos_horiz_variance of EKF_STATUS_REPORT is pos_sd_m / POS_SD_UNIT_M: 1.0 (a GCS's "bad")
#: at 10 m 1-sigma, about the error of 1 km of REMUS-grade dead reckoning (docs/ocean.md).
POS_SD_UNIT_M = 10.0
#: DISTANCE_SENSOR range (m) of an environment with a seafloor but no sensor models.
IDEAL_ALTIMETER_RANGE_M = (0.0, 655.0)
#: GPS_RAW_INT eph/epv: HDOP/VDOP x 100 with a fix (1.0), UINT16_MAX (unknown) without.
DOP_FIX, DOP_UNKNOWN = 100, 65535
GPS_SATELLITES = 10

_S = mavlink
_AHRS_SENSORS = _S.MAV_SYS_STATUS_SENSOR_3D_GYRO | _S.MAV_SYS_STATUS_SENSOR_3D_ACCEL | (
    _S.MAV_SYS_STATUS_AHRS)  # fmt: skip
_DVL_SENSOR = _S.MAV_SYS_STATUS_SENSOR_LASER_POSITION
_DVL_HEALTH = Health.DVL_BOTTOM | Health.DVL_WATER
_FIX_HEALTH = Health.GPS | Health.USBL
_EKF_DVL = (_S.EKF_VELOCITY_HORIZ | _S.EKF_VELOCITY_VERT | _S.EKF_POS_HORIZ_REL
            | _S.EKF_PRED_POS_HORIZ_REL)  # fmt: skip
_EKF_FIX = _S.EKF_POS_HORIZ_ABS | _S.EKF_PRED_POS_HORIZ_ABS
_EKF_POSITION = _S.EKF_POS_HORIZ_ABS | _S.EKF_POS_HORIZ_REL


def nav_view(sim: Simulation) -> NavView | None:
    """The navigation part of a snapshot, None in the default environment."""
    run = sim.ocean_run
    if run is None:
        return None
    nav, sensors = run.nav(), sim.environment.sensors
    dvl = None if sensors is None else sensors.dvl
    if dvl is not None:
        window: tuple[float, float] | None = (dvl.bottom_min_altitude, dvl.bottom_max_altitude)
    else:
        window = IDEAL_ALTIMETER_RANGE_M if sensors is None else None
    fix = run.gps_position()
    return NavView(
        health=int(nav.health), has_sensors=sensors is not None, pos_sd_m=nav.pos_sd_m,
        altitude_m=nav.altitude_m, altitude_range_m=window,
        altitude_sd_m=0.0 if dvl is None else dvl.altitude_sd, pressure_pa=run.pressure_pa,
        gps_fitted=sensors is not None and sensors.gps is not None,
        gps_lat_lon_e7=None if fix is None else lat_lon_e7(*fix, origin=sim.origin),
        nav_error_m=sim.nav_error_m(),
        rf_target_m=sim.surftrak.target_m if sim.mode is Mode.SURFTRAK else None,
    )  # fmt: skip


def estimated_current(sim: Simulation) -> tuple[float, float]:
    """The navigation's estimate of the horizontal current (north, east m/s; 0 without an ocean).

    Read in place from the estimate vector (no ``NavEstimate`` per telemetry step).
    """
    run = sim.ocean_run
    if run is None:
        return (0.0, 0.0)
    e = run.estimate
    return (float(e[E_CURRENT]), float(e[E_CURRENT + 1]))


def ground_velocity(v_water: tuple[float, float, float], sim: Simulation) -> tuple[float, ...]:
    """The estimated velocity over ground (NED m/s): through the water plus the current."""
    if sim.ocean_run is None:
        return v_water
    return with_current(v_water, *estimated_current(sim))


def ekf_flags(nav: NavView) -> int:
    """EKF_STATUS_REPORT flags from the valid sensors (module docstring)."""
    h = Health(nav.health)
    flags = 0
    if h & Health.AHRS:
        flags |= _S.EKF_ATTITUDE
    if h & Health.DEPTH:
        flags |= _S.EKF_POS_VERT_ABS
    if h & _DVL_HEALTH:
        flags |= _EKF_DVL
    if h & Health.DVL_BOTTOM:
        flags |= _S.EKF_POS_VERT_AGL
    if h & _FIX_HEALTH:
        flags |= _EKF_FIX
    return flags


def unhealthy_sensors(nav: NavView) -> int:
    """SYS_STATUS sensor bits whose sensor is not valid now (module docstring)."""
    h = Health(nav.health)
    bad = 0
    if not h & Health.AHRS:
        bad |= _AHRS_SENSORS
    if not h & Health.COMPASS:
        bad |= _S.MAV_SYS_STATUS_SENSOR_3D_MAG
    if not h & Health.DEPTH:
        bad |= _S.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    if not ekf_flags(nav) & _EKF_POSITION:
        bad |= _S.MAV_SYS_STATUS_SENSOR_GPS
    if not h & Health.DVL_BOTTOM:
        bad |= _DVL_SENSOR
    return bad


def dvl_present(nav: NavView) -> int:
    """The SYS_STATUS bit of the DVL (LASER_POSITION) when one is fitted, else 0."""
    return _DVL_SENSOR if nav.altitude_range_m is not None else 0


def ekf_status_report(nav: NavView) -> Values:
    """EKF_STATUS_REPORT from the navigation (flags and test ratios)."""
    h = Health(nav.health)

    def ratio(ok: int) -> float:
        return 0.0 if h & ok else 1.0

    return (
        ekf_flags(nav), ratio(_DVL_HEALTH), nav.pos_sd_m / POS_SD_UNIT_M, ratio(Health.DEPTH),
        ratio(Health.COMPASS), ratio(Health.DVL_BOTTOM),
    )  # fmt: skip


def gps_raw_int(sn: Snapshot, nav: NavView) -> Values:
    """GPS_RAW_INT of the receiver: a 3D fix only while it has one."""
    fixed = bool(nav.health & Health.GPS)
    if not nav.gps_fitted:
        fix_type = mavlink.GPS_FIX_TYPE_NO_GPS
    else:
        fix_type = mavlink.GPS_FIX_TYPE_3D_FIX if fixed else mavlink.GPS_FIX_TYPE_NO_FIX
    lat, lon = nav.gps_lat_lon_e7 or (0, 0)
    alt = round(sn.home.alt_m * 1000.0) if fixed else 0  # the antenna is at the surface
    dop = DOP_FIX if fixed else DOP_UNKNOWN
    vel, cog = 65535, 65535  # this receiver model reports position only
    return (
        sn.time_boot_ms * 1000, fix_type, lat, lon, alt, dop, dop, vel, cog,
        GPS_SATELLITES if fixed else 0,
    )  # fmt: skip


def distance_sensor(sn: Snapshot) -> Values | None:
    """DISTANCE_SENSOR: the DVL altitude (downward), or None without bottom lock."""
    nav = sn.nav
    if nav is None or nav.altitude_m is None or nav.altitude_range_m is None:
        return None
    lo, hi = nav.altitude_range_m
    cov = min(254, round((nav.altitude_sd_m * 100.0) ** 2))
    return (
        sn.time_boot_ms, round(lo * 100.0), round(hi * 100.0),
        min(65535, max(0, round(nav.altitude_m * 100.0))), mavlink.MAV_DISTANCE_SENSOR_ULTRASOUND,
        0, mavlink.MAV_SENSOR_ROTATION_PITCH_270, cov,
    )  # fmt: skip


def water_depth(sn: Snapshot) -> Values | None:
    """WATER_DEPTH (11038, on request, as ArduSub): the DVL altitude with where it was taken.

    As ArduPilot's ``send_water_depth``: rangefinder 0 (the DVL, downward), healthy, the
    vehicle's estimated position (degE7) and altitude (m AMSL: the surface datum minus the
    depth), its attitude (rad) and the distance to the seafloor (m); the temperature is the
    water's. None without bottom lock (a rangefinder with no data sends none).
    """
    nav = sn.nav
    if nav is None or nav.altitude_m is None:
        return None
    s = sn.state
    return (
        sn.time_boot_ms, 0, 1, sn.lat_e7, sn.lon_e7, sn.home.alt_m - s[I_Z], s[I_PHI],
        s[I_THETA], ssa(s[I_PSI]), nav.altitude_m, WATER_TEMPERATURE_CDEG / 100.0,
    )  # fmt: skip


def scaled_pressure2(sn: Snapshot, nav: NavView) -> Values | None:
    """SCALED_PRESSURE2 from the depth sensor's reading (hPa), or None with perfect sensors."""
    if nav.pressure_pa is None:
        return None
    return (sn.time_boot_ms, nav.pressure_pa / 100.0, 0.0, WATER_TEMPERATURE_CDEG)


def nav_named_values(sn: Snapshot) -> list[Values]:
    """NAMED_VALUE_FLOAT NavErr (and RFTarget in SURFTRAK, m) in an ocean, else nothing."""
    nav = sn.nav
    if nav is None:
        return []
    values = [(b"NavErr", nav.nav_error_m)]
    if nav.rf_target_m is not None:
        values.append((b"RFTarget", nav.rf_target_m))
    t = sn.time_boot_ms
    return [(t, name, v) for name, v in values]
