"""What the simulation's body shows: its state declared once, and every read-out of it.

``ReadOuts`` is the first layer of ``sitl.core.engine.Engine``: it declares the engine's
state (set up by ``Engine.__init__`` and ``Engine._boot``) and reads it: the measurement the
vehicle steers by, the command acting now, the targets, the IMU, the navigation error. Nothing
here changes the simulation, but the two setters (``ap_state``, ``command``) the engine's
boot and fault reset use.
"""

from __future__ import annotations

import math

import numpy as np

import autopilot as ap
from autopilot import mission_executor as mx
from autopilot.layout import (
    A_DELTA_R_CMD,
    A_DELTA_S_CMD,
    A_N_CMD,
    A_THETA_D,
    command_of,
    pack_state,
    unpack_state,
)
from autopilot.state import I_PHI, I_PSI, I_THETA, I_X, I_Y, I_Z
from autopilot.types import PitchMode, SpeedMode, YawMode
from sitl.core.compiled import Work, surge_through_water
from sitl.core.imu import ImuSample, imu_sample, sensed_imu
from sitl.core.types import Recorder, SimConfig, Targets
from sitl.geo import Home, ned_of
from sitl.ocean import Environment, Events, Health, NavEstimate, OceanRun
from sitl.plant import VehicleModel
from sitl.vehicle.auto import AutoRunner, MissionState
from sitl.vehicle.channels import ModeLogic
from sitl.vehicle.energy import Energy
from sitl.vehicle.events import Event
from sitl.vehicle.failsafe import LeakWatch
from sitl.vehicle.fence import FenceWatch
from sitl.vehicle.guided import CircleHold, GuidedGoto
from sitl.vehicle.inputs import PilotAxes
from sitl.vehicle.modes import Limits, Mode
from sitl.vehicle.pilot import Pilot
from sitl.vehicle.settings import Settings


class ReadOuts:
    """The engine's state (declared here, set by ``Engine``) and its read-outs."""

    config: SimConfig
    dt: float
    #: The step count: simulated time is k * dt.
    k: int
    environment: Environment
    seed: int
    #: The plant state (15 entries, ``autopilot.state``): the truth.
    s: np.ndarray
    model: VehicleModel
    inversion_model: VehicleModel
    gains: ap.Gains
    origin: Home
    home: Home
    settings: Settings
    recorder: Recorder
    mission: MissionState
    logic: ModeLogic
    setpoint: ap.Setpoint
    auto: AutoRunner
    guided: GuidedGoto
    circle: CircleHold
    fence: FenceWatch
    _fence_circle: tuple[float, float, float] | None  # the circle fence drawn (north, east, m)
    pilot: Pilot
    energy: Energy
    ocean_run: OceanRun | None
    motor_testing: tuple[float, float] | None
    velocity_hold: tuple[float, float] | None
    faults: int
    failsafes: set[str]
    leak: LeakWatch
    hull_leak: bool
    _st: np.ndarray
    _ap_state: ap.AutopilotState | None
    _command: ap.ActuatorCommand | None
    _packed_cmd: ap.ActuatorCommand | None
    _x_view: np.ndarray | None
    _vc_view: np.ndarray
    _work: Work
    _events: list[Event]
    _notice_t: dict[str, float]
    _slow_divisor: int
    _axes: PilotAxes | None

    @property
    def measurement(self) -> np.ndarray:
        """What the vehicle knows of its state (do not keep it: it changes every step).

        The navigation estimate in the state layout (velocities through the water), or the
        true state in the default ocean (perfect sensors, still water).
        """
        x = self._x_view
        return self.s if x is None else x

    @property
    def current_ned(self) -> np.ndarray:
        """The water velocity over the next step (NED, m/s). Do not keep it."""
        return self._vc_view

    def estimate(self) -> NavEstimate:
        """The navigation estimate as a value (the truth, perfect, in the default ocean)."""
        run = self.ocean_run
        if run is not None:
            return run.nav()
        s = self.s
        return NavEstimate(
            north=float(s[I_X]), east=float(s[I_Y]), depth=float(s[I_Z]),
            roll=float(s[I_PHI]), pitch=float(s[I_THETA]), heading=float(s[I_PSI]),
            pos_sd_m=0.0, current_ned=(0.0, 0.0), altitude_m=None, health=Health(0),
            events=Events(0),
        )  # fmt: skip

    @property
    def ap_state(self) -> ap.AutopilotState:
        """The autopilot's state (references, integrators, last commands)."""
        if self._ap_state is None:
            self._ap_state = unpack_state(self._st)
        return self._ap_state

    @ap_state.setter
    def ap_state(self, state: ap.AutopilotState) -> None:
        self._st, self._ap_state = pack_state(state).copy(), None

    @property
    def command(self) -> ap.ActuatorCommand:
        """The actuator command acting now (fins rad, propeller rpm).

        After an armed step it is the one the compiled step left in the controller state,
        decoded only when something reads it (most steps nothing does).
        """
        cmd = self._command
        if cmd is None:
            cmd = self._command = self._packed_cmd = command_of(self._st)
        return cmd

    @command.setter
    def command(self, cmd: ap.ActuatorCommand) -> None:
        self._command = cmd

    @property
    def rpm_command(self) -> float:
        """The propeller command acting now (rpm): ``command.n``, read without decoding it."""
        return self.command_values[2]

    @property
    def command_values(self) -> tuple[float, float, float]:
        """``command`` as (delta_s rad, delta_r rad, n rpm), read without decoding it."""
        cmd = self._command
        if cmd is None:
            st = self._st
            return (float(st[A_DELTA_S_CMD]), float(st[A_DELTA_R_CMD]), float(st[A_N_CMD]))
        return (cmd.delta_s, cmd.delta_r, cmd.n)

    @property
    def t(self) -> float:
        """Simulated time (s) = k * dt."""
        return self.k * self.dt

    @property
    def state(self) -> np.ndarray:
        """A copy of the 15-entry plant state (layout ``autopilot.state``)."""
        return self.s.copy()

    @property
    def mode(self) -> Mode:
        """The current mode."""
        return self.logic.mode

    @property
    def armed(self) -> bool:
        """Whether the vehicle is armed."""
        return self.logic.armed

    def limits(self) -> Limits:
        """Target limits from the vehicle and the gains."""
        g, p = self.gains, self.model.params
        return Limits(
            depth_max=min(p.max_depth, g.depth_max), pitch_max=g.pitch_max,
            yaw_rate_max=g.yaw_rate_max, fin_max=p.fin_max, rpm_max=min(p.max_rpm, g.rpm_max),
            speed_max=min(g.speed_max, self.model.speed_for_rpm(p.max_rpm)),
        )  # fmt: skip

    def targets(self) -> Targets:
        """What the vehicle is trying to do now (the setpoints accepted so far, SI).

        Right after a step these are the setpoints the step used; a command between steps
        shows at once (a requested echo while paused confirms it).
        """
        sp = self.logic.current_setpoint()
        manual_pitch = sp.pitch_mode is PitchMode.MANUAL
        theta_d = float(self._st[A_THETA_D])
        return Targets(
            depth=sp.depth if sp.pitch_mode is PitchMode.DEPTH else None,
            pitch=None if manual_pitch else (theta_d if self.armed else sp.pitch),
            pitch_setpoint=self.logic.pitch_setpoint,
            heading=sp.heading if sp.yaw_mode is YawMode.HEADING else None,
            yaw_rate=sp.yaw_rate if sp.yaw_mode is YawMode.YAW_RATE else None,
            speed=sp.speed if sp.speed_mode is SpeedMode.SPEED else None,
            rpm=self.rpm_command,
        )  # fmt: skip

    def auto_reference(self) -> mx.MissionReference | None:
        """AUTO's (a goto's, a circle's) guidance now (target, bearings, cross-track; NED).

        While AUTO is handed to an external controller, its goto's (if any), as in GUIDED.
        """
        if self.auto.is_active and not self.logic.nav_guided:
            return self.auto.reference
        if self.circle.is_active:
            return self.circle.reference
        return self.guided.reference if self.guided.is_active else None

    def imu(self) -> ImuSample | None:
        """What the inertial sensors read now (body FRD; ``sitl.core.imu``)."""
        ideal = imu_sample(self.model, self.s)
        if ideal is None or self.ocean_run is None:
            return ideal
        return sensed_imu(ideal, self.ocean_run.measurement)

    def home_ned(self) -> tuple[float, float]:
        """Home north/east of the NED origin (m)."""
        h, o = self.home, self.origin
        if (h.lat_deg, h.lon_deg) == (o.lat_deg, o.lon_deg):
            return (0.0, 0.0)
        p = ned_of(h.lat_deg, h.lon_deg, origin=o)
        return (p.north, p.east)

    def nav_error_m(self) -> float:
        """The horizontal navigation error |estimate - truth| (m; 0 without an ocean)."""
        x, s = self.measurement, self.s
        return math.hypot(float(x[I_X]) - float(s[I_X]), float(x[I_Y]) - float(s[I_Y]))

    def altitude_m(self) -> float | None:
        """The DVL altitude above the seafloor (m), None without bottom lock or an ocean."""
        return None if self.ocean_run is None else self.ocean_run.nav().altitude_m

    def _surge_through_water(self) -> float:
        """The true surge speed through the water (m/s): u minus the current along the hull."""
        return surge_through_water(self.s, self.current_ned)
