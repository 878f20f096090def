"""An environment bound to a vehicle and a plant step: the immutable input of an ocean run.

``Ocean(environment=..., vehicle=..., dt=...)`` packs everything the per-step kernel reads
into one read-only parameter vector, once, and gives the vehicle parameters in this water
(``sitl.ocean.water``): build the plant from ``ocean.vehicle_in_water``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from sitl.ocean.contact import AbortSettings
from sitl.ocean.current import CurrentSpec, pack_current
from sitl.ocean.environment import Environment
from sitl.ocean.layout import (
    N_FIXED_PARAMS,
    Q_DT,
    Q_GPS_SD,
    Q_HALF_LENGTH,
    Q_IS_PERFECT,
    Q_NAV_C0,
    Q_NAV_P0,
    Q_NAV_Q_BT,
    Q_NAV_Q_C,
    Q_NAV_Q_HDG,
    Q_NAV_Q_RPM,
    Q_NAV_Q_WT,
    Q_NAV_R_C,
    Q_NAV_SYS2,
    Q_OFF_CURRENT,
    Q_OFF_FLOOR,
    Q_RADIUS,
    Q_RPM_GAIN,
    Q_STALE,
)  # fmt: skip
from sitl.ocean.prediction import error_terms
from sitl.ocean.seafloor import pack_seafloor
from sitl.ocean.sensors import SensorSuite
from sitl.ocean.sensors.ahrs import pack_ahrs
from sitl.ocean.sensors.compass import pack_compass
from sitl.ocean.sensors.depth import pack_depth
from sitl.ocean.sensors.dvl import pack_dvl
from sitl.ocean.sensors.gps import pack_gps
from sitl.ocean.sensors.usbl import pack_usbl
from sitl.ocean.water import vehicle_in_water
from sitl.plant.params import VehicleParams

Vec: TypeAlias = npt.NDArray[np.float64]

#: A reading older than this many of its sensor's periods is no longer valid (one missed
#: sample is tolerated, two are not).
STALE_PERIODS = 2.5


def rpm_speed_gain(params: VehicleParams) -> float:
    """Steady surge speed per rpm (m/s/rpm): thrust k_T n^2 balances drag -X_uu u^2."""
    kt = params.thrust_ref / params.rpm_ref**2
    return math.sqrt(kt / -params.hydro["X_uu"])


@dataclass(frozen=True, eq=False)
class Ocean:
    """An environment for one vehicle at one plant step.

    Attributes:
        environment: The environment.
        vehicle: The vehicle as its file describes it (its ``rho`` is the density it converts
            pressure with).
        dt: Plant step (s).
        abort: The vehicle's reactions (bottom contact).
        vehicle_in_water: The vehicle's parameters in this water (build the plant from them).
        ps: Packed parameters of the per-step kernel (read-only).
    """

    environment: Environment
    vehicle: VehicleParams
    dt: float
    abort: AbortSettings = field(default_factory=AbortSettings)
    vehicle_in_water: VehicleParams = field(init=False)
    ps: Vec = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.dt > 0.0:
            raise ValueError(f"dt must be > 0 s, got {self.dt}")
        wet = vehicle_in_water(self.vehicle, self.environment.water)
        ps = _pack(self.environment, wet, rho_assumed=self.vehicle.rho, dt=self.dt)
        ps.setflags(write=False)
        object.__setattr__(self, "vehicle_in_water", wet)
        object.__setattr__(self, "ps", ps)

    @property
    def is_identity(self) -> bool:
        """True when the ocean changes nothing (the default environment): skip it entirely."""
        return self.environment.is_default


def _pack(env: Environment, wet: VehicleParams, *, rho_assumed: float, dt: float) -> Vec:
    pc = pack_current(env.current or CurrentSpec(), dt=dt)
    pf = pack_seafloor(env.seafloor)
    ps = np.zeros(N_FIXED_PARAMS + pc.size + pf.size)
    ps[Q_DT], ps[Q_STALE] = dt, STALE_PERIODS
    ps[Q_OFF_CURRENT], ps[Q_OFF_FLOOR] = N_FIXED_PARAMS, N_FIXED_PARAMS + pc.size
    ps[N_FIXED_PARAMS : N_FIXED_PARAMS + pc.size] = pc
    ps[N_FIXED_PARAMS + pc.size :] = pf
    ps[Q_RADIUS], ps[Q_HALF_LENGTH] = wet.diameter / 2.0, wet.length / 2.0
    ps[Q_RPM_GAIN] = rpm_speed_gain(wet)
    if env.sensors is None:
        ps[Q_IS_PERFECT] = 1.0
    else:
        _pack_sensors(env, env.sensors, ps, wet=wet, rho_assumed=rho_assumed)
    return ps


def _pack_sensors(
    env: Environment, sensors: SensorSuite, ps: Vec, *, wet: VehicleParams, rho_assumed: float
) -> None:
    dt = float(ps[Q_DT])
    pack_depth(sensors.depth, ps, dt=dt, rho=wet.rho, rho_assumed=rho_assumed, g=wet.g)
    pack_ahrs(sensors.ahrs, ps, dt=dt)
    pack_compass(sensors.compass, ps, dt=dt)
    if sensors.dvl is not None:
        pack_dvl(sensors.dvl, ps, dt=dt)
    if sensors.gps is not None:
        pack_gps(sensors.gps, ps, dt=dt)
    if sensors.usbl is not None:
        pack_usbl(sensors.usbl, ps, dt=dt)
    e = error_terms(sensors, env.navigation, dt=dt)
    ps[Q_NAV_Q_BT], ps[Q_NAV_Q_WT], ps[Q_NAV_Q_RPM] = e.q_bottom, e.q_water, e.q_rpm
    ps[Q_NAV_Q_HDG], ps[Q_NAV_SYS2], ps[Q_NAV_R_C] = e.q_heading, e.sys2, e.r_current
    ps[Q_NAV_P0], ps[Q_NAV_Q_C], ps[Q_NAV_C0] = e.p0, e.q_current, e.c0
    if sensors.gps is None:
        ps[Q_GPS_SD] = 0.0
