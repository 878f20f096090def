"""One seeded run of an ocean: the executive that owns its state and noise and steps it.

The core drives it once per plant step::

    run = OceanRun(ocean, s0, seed=seed)          # samples the sensors at t = 0
    for k in range(1, n + 1):
        s = plant.step(s, cmd, dt, run.current_ned)
        s = run.step(s)            # contact, current, sensors, navigation at t = k dt
        measurement = run.estimate[:N_STATE]       # what the autopilot should see

Everything the run does is a function of (ocean, s0, seed) and the sequence of true states:
simulated time only, noise from ``sitl.ocean.noise``, so the same inputs give bit-identical
results at any speed-up or load, and another seed gives other noise.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.state import I_PHI, I_PSI, I_THETA, I_X, I_Y, I_Z, N_STATE
from sitl.ocean.current import initial_variation
from sitl.ocean.kernel import ocean_step
from sitl.ocean.layout import (
    AGES,
    DVL_BOTTOM,
    DVL_NONE,
    DVL_WATER,
    E_ALTITUDE,
    E_CURRENT,
    E_EVENTS,
    E_HEALTH,
    E_POS_SD,
    H_AHRS,
    H_COMPASS,
    H_DEPTH,
    H_DVL_BOTTOM,
    H_DVL_WATER,
    H_GPS,
    H_USBL,
    N_EST,
    N_WORLD,
    R_AHRS,
    R_COMPASS,
    R_CURRENT,
    R_DEPTH,
    R_DVL,
    R_GPS,
    V_CONTACT,
    V_CONTACT_ONSET,
    V_DVL_SAMPLE,
    V_GPS_FIX,
    V_USBL_FIX,
    V_USBL_PING,
    W_ALT,
    W_CURRENT,
    W_FLOOR,
    W_GM,
    W_GPS_AGE,
    W_GPS_POS,
    W_PRESSURE,
)  # fmt: skip
from sitl.ocean.model import Ocean
from sitl.ocean.navigation import nav_reset
from sitl.ocean.noise import BLOCK, NoiseStreams
from sitl.ocean.sensors.ahrs import initial_ahrs
from sitl.ocean.sensors.compass import initial_compass
from sitl.ocean.sensors.depth import initial_depth
from sitl.ocean.sensors.dvl import initial_dvl
from sitl.ocean.sensors.gps import initial_gps

Vec: TypeAlias = npt.NDArray[np.float64]


class Health(enum.IntFlag):
    """Which sensors are valid now (phase 2 maps them to SYS_STATUS / EKF_STATUS_REPORT)."""

    DEPTH = H_DEPTH
    AHRS = H_AHRS
    COMPASS = H_COMPASS
    DVL_BOTTOM = H_DVL_BOTTOM
    DVL_WATER = H_DVL_WATER
    GPS = H_GPS
    USBL = H_USBL


class Events(enum.IntFlag):
    """What happened in the last step."""

    CONTACT = V_CONTACT
    CONTACT_ONSET = V_CONTACT_ONSET
    GPS_FIX = V_GPS_FIX
    USBL_FIX = V_USBL_FIX
    USBL_PING = V_USBL_PING
    DVL_SAMPLE = V_DVL_SAMPLE


class DvlMode(enum.IntEnum):
    """What the DVL tracks."""

    NONE = DVL_NONE
    WATER = DVL_WATER
    BOTTOM = DVL_BOTTOM


@dataclass(frozen=True, slots=True, kw_only=True)
class NavEstimate:
    """The vehicle's navigation estimate (SI, NED, rad) as the telemetry will report it.

    Attributes:
        north, east, depth: Position (m). roll, pitch, heading: Attitude (rad).
        pos_sd_m: Horizontal 1-sigma uncertainty (m, radial).
        current_ned: Estimated water velocity (north, east) (m/s).
        altitude_m: DVL altitude above the seafloor (m), None without bottom lock.
        health: Valid sensors. events: Events of the last step.
    """

    north: float
    east: float
    depth: float
    roll: float
    pitch: float
    heading: float
    pos_sd_m: float
    current_ned: tuple[float, float]
    altitude_m: float | None
    health: Health
    events: Events


class OceanRun:
    """The state of one ocean run (see the module docstring).

    Attributes:
        ocean: The ocean.
        k: Index of the last step (t = k dt).
        world: The ocean's state vector (``layout.W_*``).
        estimate: The last estimate (``layout.N_EST``): the 15-entry state layout, then
            ``E_POS_SD``, ``E_CURRENT`` (2), ``E_ALTITUDE``, ``E_HEALTH``, ``E_EVENTS``.
    """

    def __init__(self, ocean: Ocean, s0: Vec, *, seed: int, block: int = BLOCK) -> None:
        self.ocean = ocean
        self.k = 0
        self.world: Vec = np.zeros(N_WORLD)
        for age in AGES:
            self.world[age] = math.inf
        self.world[W_ALT] = math.nan
        self.noise = NoiseStreams(seed, block=block)
        self._draw_initial(np.asarray(s0, dtype=np.float64))
        nav_reset(ocean.ps, self.world, float(s0[I_X]), float(s0[I_Y]))
        self.estimate: Vec = np.zeros(N_EST)
        self.state: Vec = np.array(s0, dtype=np.float64)
        self._advance(self.state)

    def _draw_initial(self, s0: Vec) -> None:
        env, w, take = self.ocean.environment, self.world, self.noise.take
        if env.current is not None:
            w[W_GM : W_GM + 2] = initial_variation(env.current, take(R_CURRENT, 2, w))
        sensors = env.sensors
        if sensors is None:
            return
        initial_depth(sensors.depth, w, take(R_DEPTH, 1, w))
        initial_ahrs(sensors.ahrs, w, take(R_AHRS, 5, w))
        initial_compass(sensors.compass, w, take(R_COMPASS, 1, w))
        if sensors.dvl is not None:
            initial_dvl(sensors.dvl, w, take(R_DVL, 1, w))
        if sensors.gps is not None:
            initial_gps(sensors.gps, w, take(R_GPS, 2, w), s0)

    def _advance(self, s: Vec) -> None:
        mask = ocean_step(self.ocean.ps, self.world, s, self.k, self.noise.z, self.estimate)
        if mask:
            self.noise.refill(mask, self.world)

    def step(self, s: Vec) -> Vec:
        """Advance to the next step around the true state after the plant step.

        Args:
            s: True 15-entry state at t = (k + 1) dt. Projected onto the seafloor in place
                (pass a copy to keep the plant's array).

        Returns:
            ``s`` (stopped at the floor on contact).
        """
        self.k += 1
        # _advance inlined: this runs every physics step, and a Python frame is a third of
        # the ocean's cost next to its compiled kernel
        mask = ocean_step(self.ocean.ps, self.world, s, self.k, self.noise.z, self.estimate)
        if mask:
            self.noise.refill(mask, self.world)
        self.state = s
        return s

    @property
    def current_ned(self) -> Vec:
        """Water velocity for the next plant step (NED, m/s, 3 floats; a view, do not keep)."""
        return self.world[W_CURRENT : W_CURRENT + 3]

    @property
    def measurement(self) -> Vec:
        """The estimate in the 15-entry state layout, u v w through the water (autopilot input)."""
        return self.estimate[:N_STATE]

    @property
    def floor_depth_m(self) -> float:
        """True seafloor depth under the vehicle (m, inf when bottomless)."""
        return float(self.world[W_FLOOR])

    @property
    def has_sensors(self) -> bool:
        """Whether the environment models sensors (False: the estimate is the truth)."""
        return self.ocean.environment.sensors is not None

    def gps_position(self) -> tuple[float, float] | None:
        """The GPS receiver's latest fix (north, east, m), None before its first fix."""
        w = self.world
        if self.ocean.environment.sensors is None or math.isinf(w[W_GPS_AGE]):
            return None
        return (float(w[W_GPS_POS]), float(w[W_GPS_POS + 1]))

    @property
    def pressure_pa(self) -> float | None:
        """The depth sensor's pressure reading (Pa, absolute), None with perfect sensors."""
        if self.ocean.environment.sensors is None:
            return None
        return float(self.world[W_PRESSURE])

    @property
    def events(self) -> Events:
        """Events of the last step."""
        return Events(int(self.estimate[E_EVENTS]))

    @property
    def health(self) -> Health:
        """Sensors valid now."""
        return Health(int(self.estimate[E_HEALTH]))

    def nav(self) -> NavEstimate:
        """The estimate as a typed value (built on request; the arrays are the fast path)."""
        e = self.estimate
        alt = float(e[E_ALTITUDE])
        return NavEstimate(
            north=float(e[I_X]), east=float(e[I_Y]), depth=float(e[I_Z]), roll=float(e[I_PHI]),
            pitch=float(e[I_THETA]), heading=float(e[I_PSI]), pos_sd_m=float(e[E_POS_SD]),
            current_ned=(float(e[E_CURRENT]), float(e[E_CURRENT + 1])),
            altitude_m=None if math.isnan(alt) else alt, health=self.health, events=self.events,
        )  # fmt: skip


__all__ = ["DvlMode", "Events", "Health", "NavEstimate", "OceanRun"]
