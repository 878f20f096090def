"""The telemetry view of one step: everything every encoder needs, in SI (built once a step).

Encoders (``sitl.mavlink.encoders``, ``sitl.mavlink.targets``) are pure functions of a
``Snapshot``; the table of them is static, because the snapshot is complete.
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
    sysid: int = 1
    battery: BatteryView | None = None  # None: no battery modelled (BATT_MONITOR 0)
    rc: tuple[int, ...] = ()  # RC channels 1..18 as the vehicle reads them (us)
    servo_functions: tuple[int, ...] = ()  # SERVO1..8_FUNCTION
    pilot: PilotView | None = None
    imu: ImuSample | None = None  # what the inertial sensors read (body FRD, SI)
    #: Shallower than this (m) counts as at the surface: GNSS fix, floating (SURFACE_DEPTH).
    surface_depth_m: float = 0.5
