"""The telemetry view of one step: everything every encoder needs, in SI.

The vehicle hands encoders a ``sitl.mavlink.live_snapshot.LiveSnapshot``: a ``Snapshot`` whose
fields are computed when first read, once per step with telemetry due.

Encoders (``sitl.mavlink.encoders``, ``sitl.mavlink.targets``) are pure functions of a
``Snapshot``; the table of them is static, because the snapshot is complete. In an ocean the
snapshot holds what the vehicle knows (its navigation estimate), not the truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sitl.core import Targets
from sitl.core.imu import ImuSample
from sitl.geo import Home


@dataclass(frozen=True, slots=True, kw_only=True)
class AutoTarget:
    """AUTO guidance for NAV_CONTROLLER_OUTPUT / POSITION_TARGET_GLOBAL_INT (SI, radians).

    ``lat_e7``/``lon_e7`` are the current target's position (None when the item has none, e.g.
    surfacing); ``cross_track`` is + to starboard of the leg.
    """

    lat_e7: int | None
    lon_e7: int | None
    depth: float
    nav_bearing: float
    target_bearing: float
    wp_dist: float
    cross_track: float


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionStatus:
    """For MISSION_CURRENT: current seq, items excluding home, running, completed."""

    seq: int
    total: int
    is_active: bool
    is_complete: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryView:
    """The pack for BATTERY_STATUS / SYS_STATUS (SI).

    Attributes:
        voltage_v: Terminal voltage (V). current_a: Current drawn (A).
        used_mah: Charge drawn since full (mA*h). used_wh: Energy drawn (W*h).
        remaining: State of charge (0..1). time_remaining_s: To empty at the present draw
            (s), or None. level: Failsafe level (0 none, 1 low, 2 critical).
        is_empty: Nothing left.
    """

    voltage_v: float
    current_a: float
    used_mah: float
    used_wh: float
    remaining: float
    time_remaining_s: float | None
    level: int
    is_empty: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class PilotView:
    """ArduSub's pilot values (NAMED_VALUE_FLOAT): gain (0..1), input hold, roll/pitch mode."""

    gain: float
    input_hold: bool
    roll_pitch: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class NavView:
    """The vehicle's navigation in an ocean (``sitl.ocean``), for the nav-aware encoders (SI).

    Attributes:
        health: Valid sensors now (``sitl.ocean.Health`` bits).
        has_sensors: False: the environment models no sensors (the estimate is the truth).
        pos_sd_m: Horizontal 1-sigma position uncertainty (m, radial).
        altitude_m: DVL altitude above the seafloor (m), None without bottom lock.
        altitude_range_m: The DVL's bottom-lock window (min, max m), None without a DVL.
        altitude_sd_m: The DVL's altitude noise (m, 1 sigma).
        pressure_pa: The depth sensor's reading (Pa absolute), None with perfect sensors.
        gps_fitted: The vehicle carries a GPS receiver.
        gps_lat_lon_e7: The receiver's latest fix (degE7), None before the first one.
        nav_error_m: Horizontal distance between the estimate and the truth (m): the SITL's
            debug value NavErr (a real vehicle cannot know it).
        rf_target_m: SURFTRAK's wanted altitude (m) while in SURFTRAK, else None.
    """

    health: int
    has_sensors: bool
    pos_sd_m: float
    altitude_m: float | None
    altitude_range_m: tuple[float, float] | None
    altitude_sd_m: float
    pressure_pa: float | None
    gps_fitted: bool
    gps_lat_lon_e7: tuple[int, int] | None
    nav_error_m: float
    rf_target_m: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceView:
    """The geofence for FENCE_STATUS and SYS_STATUS (``sitl.vehicle.fence``).

    Attributes:
        on: The fences on now (FENCE_TYPE bits; 0: no fence). breached: Those breached.
        count: Breaches so far. breach_ms: When the last began (ms since boot), 0: none.
    """

    on: int
    breached: int
    count: int
    breach_ms: int


@dataclass(frozen=True, slots=True, kw_only=True)
class TruthView:
    """The plant's true state for SIMSTATE (SI), whatever the vehicle's navigation believes.

    Attributes:
        state: The 15-entry true state (``autopilot.state``), as Python floats.
        accel: The accelerometer's true specific force (m/s^2, body FRD).
        lat_e7, lon_e7: The true position (degE7).
    """

    state: Any
    accel: tuple[float, float, float]
    lat_e7: int
    lon_e7: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Snapshot:
    """Everything telemetry needs at one step, in SI (radians, m, m/s)."""

    time_boot_ms: int
    unix_usec: int
    state: Any  # 15-entry plant state (autopilot.state)
    v_ned: tuple[float, float, float]
    lat_e7: int
    lon_e7: int
    home: Home
    cmd: tuple[float, float, float]  # delta_s rad, delta_r rad, n rpm (commanded)
    fin_max: float
    rpm_max: float
    rho_g: float
    mode: int
    armed: bool
    failsafe: bool
    targets: Targets
    rtf: float
    mission: MissionStatus
    auto: AutoTarget | None = None  # set while AUTO runs
    home_ned: tuple[float, float] = (0.0, 0.0)  # home north/east of the NED origin (m)
    origin: Home | None = None  # the NED origin (GPS_GLOBAL_ORIGIN); None: home's
    sysid: int = 1
    battery: BatteryView | None = None  # None: no battery modelled (BATT_MONITOR 0)
    rc: tuple[int, ...] = ()  # RC channels 1..18 as the vehicle reads them (us)
    servo_functions: tuple[int, ...] = ()  # SERVO1..8_FUNCTION
    pilot: PilotView | None = None
    imu: ImuSample | None = None  # what the inertial sensors read (body FRD, SI)
    #: Shallower than this (m) counts as at the surface: GNSS fix, floating (SURFACE_DEPTH).
    surface_depth_m: float = 0.5
    #: The navigation in an ocean; None in the default environment (perfect, still water),
    #: where every message reports the truth as before. With it, ``state``, ``v_ned`` and
    #: ``lat_e7``/``lon_e7`` are the vehicle's estimate (velocity over ground in ``v_ned``,
    #: through the water in ``state``).
    nav: NavView | None = None
    fence: FenceView | None = None  # None: no fence on and none breached
    #: The truth (SIMSTATE); None where the plant cannot give an IMU reading (the pitch guard).
    truth: TruthView | None = None
