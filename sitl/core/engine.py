"""The simulation's body: state, clock k * dt, the step, the vehicle's parts, events, reboot.

``Engine.step()`` is one physics step: the GUIDED goto and AUTO's executor run (when due),
the mode logic builds the autopilot's setpoint, the autopilot runs (every
``autopilot_divisor`` steps; a motor test overrides its command), the plant is integrated,
and every ``SLOW_PERIOD_S`` the battery, the pilot's channels and failsafe and the motor
test's timeout are checked (10 Hz, phase-locked to k = 0, like ArduPilot's 10 Hz tasks).
``sitl.core.simulation.Simulation`` adds the commands. Nothing here touches a socket or a
clock.

A reboot (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN) restarts the vehicle's computer, not the ocean:
the plant keeps its state (the vehicle stays where it is in the water), the battery its
charge, the mission and home stay stored (ArduPilot keeps them in storage), and the clock
runs on; the modes, arming, targets, autopilot, pilot input, failsafes and motor test start
afresh (disarmed, MANUAL), as after ArduSub's boot.
"""

from __future__ import annotations

import contextlib
import logging
import math

import numpy as np

import autopilot as ap
from autopilot import mission_executor as mx
from autopilot.layout import (
    A_DELTA_R_CMD,
    A_DELTA_S_CMD,
    A_N_CMD,
    A_THETA_D,
    N_SETPOINT,
    command_of,
    pack_setpoint,
    pack_state,
    unpack_state,
)
from autopilot.state import I_N, I_PHI, I_PSI, I_THETA, I_U, I_X, I_Y, I_Z, N_STATE
from autopilot.types import PitchMode, SpeedMode, YawMode
from sitl.core.compiled import (
    FAULT_NONE,
    FAULT_TEXT,
    measured_vehicle_step,
    measured_vehicle_step_row,
    new_work,
    put_row,
)
from sitl.core.fleet import plant_in
from sitl.core.imu import ImuSample, imu_sample, sensed_imu
from sitl.core.types import Recorder, SimConfig, Targets
from sitl.geo import ned_of
from sitl.ocean import ContactAction, Environment, Events, Health, NavEstimate, Ocean, OceanRun
from sitl.ocean.layout import E_EVENTS, E_POS_SD, V_CONTACT_ONSET
from sitl.plant import PlantFault, VehicleModel
from sitl.plant.model import PITCH_LIMIT_RAD
from sitl.recording.null import NullRecorder
from sitl.recording.plan import seafloor_arrays  # i20: the seafloor drawn in the recording
from sitl.recording.rows import ROW_WIDTH, StepRows
from sitl.vehicle.auto import AutoRunner, MissionState
from sitl.vehicle.battery import BatteryParams
from sitl.vehicle.channels import ModeLogic
from sitl.vehicle.energy import BATTERY_PERIOD_S, Energy
from sitl.vehicle.events import BottomContact, Event, Fault, Notice, Severity
from sitl.vehicle.failsafe import BattAction, PilotAction, Transition
from sitl.vehicle.guided import GuidedGoto
from sitl.vehicle.inputs import PilotAxes
from sitl.vehicle.modes import Limits, Mode
from sitl.vehicle.pilot import Pilot
from sitl.vehicle.settings import Settings
from sitl.vehicle.surftrak import SurfaceTracker

log = logging.getLogger(__name__)

#: Keyed notices (an ignored setpoint a client re-sends) at most this often, simulated time.
NOTICE_REPEAT_S = 2.0
#: Period of the battery, pilot-input and motor-test checks (s of simulated time).
SLOW_PERIOD_S = BATTERY_PERIOD_S
#: A motor test ends this long after its last DO_MOTOR_TEST (s): ArduSub's 2 Hz rule.
MOTOR_TEST_TIMEOUT_S = 0.5
#: Period of the current arrows in the recording (s of simulated time; i20).
CURRENT_DRAW_PERIOD_S = 1.0
PILOT_MODES = frozenset({Mode.MANUAL, Mode.STABILIZE, Mode.ALT_HOLD, Mode.SURFTRAK})
ZERO_CMD = ap.ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0)
NEUTRAL = PilotAxes()


def _checked_state(s: np.ndarray) -> np.ndarray:
    """A copy of a 15-entry plant state; ValueError naming what is wrong with it."""
    x = np.array(s, dtype=np.float64)
    if x.shape != (N_STATE,) or not np.all(np.isfinite(x)):
        raise ValueError(f"initial_state: want {N_STATE} finite entries, got {s!r}")
    if not abs(x[I_THETA]) < PITCH_LIMIT_RAD:
        raise ValueError(f"initial_state: pitch {x[I_THETA]:.3f} rad beyond the 80 deg guard")
    return x


class Engine:
    """One vehicle's state, clock, parts and step (``Simulation`` adds the commands)."""

    def __init__(
        self, config: SimConfig, *, model: VehicleModel, gains: ap.Gains,
        recorder: Recorder | None = None, settings: Settings | None = None,
        battery: BatteryParams | None = None, inversion_model: VehicleModel | None = None,
        environment: Environment | None = None, seed: int = 0,
        initial_state: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        self.config, self.dt, self.k = config, config.dt, 0
        #: The water, seafloor and sensors (``sitl.ocean``); the default changes nothing.
        self.environment = environment if environment is not None else Environment()
        self.seed = seed
        self.ocean = Ocean(environment=self.environment, vehicle=model.params, dt=config.dt)
        #: The vehicle as it is (the plant) and as the autopilot believes it is (the model it
        #: inverts): the same unless a study disperses the truth (model error) or the water is
        #: not the vehicle file's (the plant then floats in the real water, the model does not).
        self.inversion_model = inversion_model if inversion_model is not None else model
        self.model = model = plant_in(self.ocean, model)
        self.gains = gains.replace(fin_max=model.params.fin_max)
        self.origin = config.home
        self.home = config.home
        self.settings = settings if settings is not None else Settings()
        self.recorder: Recorder = recorder if recorder is not None else NullRecorder()
        self.s = (model.initial_state(heading_rad=config.home.heading) if initial_state is None
                  else _checked_state(initial_state))  # fmt: skip
        #: The controller state, packed (``autopilot.layout``): the compiled step advances it.
        #: ``s`` and ``_st`` are replaced by new arrays, never written once a step is over: a
        #: recorder given the steps one by one keeps them (``Recorder.record_packed``).
        self._st = pack_state(ap.initial_state(self.s)).copy()
        self._ap_state: ap.AutopilotState | None = None
        self._packed_cmd: ap.ActuatorCommand | None = None  # the command ``_st`` holds
        #: The command acting now; None: the one ``_st`` holds, decoded when read (``command``).
        self._command: ap.ActuatorCommand | None = ZERO_CMD
        self._sp_packed = np.zeros(N_SETPOINT)
        self._sp_of: ap.Setpoint | None = None  # the setpoint _sp_packed holds
        self._work = new_work()
        #: The recorder's block the steps write their rows into (``sitl.recording.rows``),
        #: None: it takes ``record_packed``; ``_rows_of``: the recorder it came from.
        self._rows: StepRows | None = None
        self._rows_of: object = None
        self._row_written = False  # the compiled step wrote this step's row
        self._still = np.zeros(3)
        self.mission = MissionState(mx.Home(position=ned_of(self.home.lat_deg, self.home.lon_deg,
                                                            origin=self.origin)))  # fmt: skip
        self.faults = 0
        #: Failsafes in force now ("gcs", "battery", "pilot"); the vehicle reports CRITICAL.
        self.failsafes: set[str] = set()
        self._events: list[Event] = []
        self._notice_t: dict[str, float] = {}
        #: The pack (None: the vehicle file has no [battery]), discharged at 10 Hz.
        self.energy = Energy(battery, emit=self._emit)
        self._slow_divisor = max(1, round(SLOW_PERIOD_S / config.dt))
        #: The ocean's run (currents, sensors, navigation), None in the default environment:
        #: then the vehicle knows its true state and the water is still.
        self.ocean_run = None if self.ocean.is_identity else OceanRun(self.ocean, self.s,
                                                                       seed=seed)  # fmt: skip
        # The run writes its estimate and current in place: views made once, read every step.
        run = self.ocean_run
        self._x_view = None if run is None else run.measurement
        self._vc_view = self._still if run is None else run.current_ned
        moving = self.environment.current is not None and not self.environment.current.is_still
        self._current_divisor = round(CURRENT_DRAW_PERIOD_S / config.dt) if moving else 0  # i20
        self.recorder.environment(seafloor=seafloor_arrays(self.environment.seafloor))  # i20
        self._boot()
        # The state before the first step (every other row is recorded after its step), so a
        # command at t = 0 (lock-step) is measured from where the vehicle was.
        self._record()

    def _boot(self) -> None:
        """The vehicle's computer starting: modes, autopilot, pilot input, targets afresh."""
        self.ap_state = ap.initial_state(self.measurement)
        self.command = ZERO_CMD
        self.logic = ModeLogic(self.limits())
        self._apply_pilot_rates()
        self.setpoint = self.logic.setpoint(self.measurement, self.dt)
        self.auto = AutoRunner(self.mission, self.logic, dt=self.dt, emit=self._emit)
        self.auto.cruise_speed_m_s = self.settings.cruise_speed_m_s
        self.guided = GuidedGoto(self.logic, dt=self.dt, emit=self._emit)
        self.pilot = Pilot(self.settings.pilot, say=self.notify)
        #: The pilot axes the modes last read (None: hand them over again, e.g. a new mode).
        self._axes: PilotAxes | None = NEUTRAL
        #: The motor test running: (propeller command rpm, time of its last command s).
        self.motor_testing: tuple[float, float] | None = None
        #: SURFTRAK's wanted altitude and seafloor filter; the pilot moving its depth target.
        self.surftrak = SurfaceTracker(self.dt)
        self._pilot_moved_depth = False

    def _apply_pilot_rates(self) -> None:
        pilot = self.settings.pilot
        self.logic.climb_rate_m_s = pilot.climb_rate_m_s
        self.logic.descent_rate_m_s = pilot.descent_m_s

    # ----------------------------------------------------------------- read-outs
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
        """AUTO's (or a GUIDED goto's) guidance now (target, bearings, cross-track; NED)."""
        if self.auto.is_active:
            return self.auto.reference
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

    # ----------------------------------------------------------------- events
    def notify(
        self, text: str, severity: Severity = Severity.INFO, *, key: str | None = None
    ) -> None:
        """Tell the operator something (a keyed notice at most every NOTICE_REPEAT_S)."""
        t = self.t
        if key is not None:
            last = self._notice_t.get(key)
            if last is not None and t - last < NOTICE_REPEAT_S:
                return
            self._notice_t[key] = t
        self._emit(Notice(t=t, text=text, severity=severity, key=key))

    def take_events(self) -> list[Event]:
        """The events since the last call, in order."""
        out, self._events = self._events, []
        return out

    def _emit(self, event: Event) -> None:
        if isinstance(event, Notice):
            warn = event.severity <= Severity.WARNING
            log.log(logging.WARNING if warn else logging.INFO, "%s", event.text)
            self.recorder.event(event.t, event.text, level="WARN" if warn else "INFO")
        self._events.append(event)

    def set_failsafe(self, name: str, *, active: bool) -> None:
        """Mark a failsafe as in force or cleared (the vehicle reports CRITICAL meanwhile)."""
        if active:
            self.failsafes.add(name)
        else:
            self.failsafes.discard(name)

    # ----------------------------------------------------------------- the step
    def step(self, n: int = 1) -> list[Event]:
        """Run ``n`` physics steps; returns the events since the last ``take_events``."""
        for _ in range(n):
            self._step()
        return self.take_events()

    def step_until_event(self, n: int) -> list[Event]:
        """Up to ``n`` steps, ending early after a step that reported an event; returns them.

        A client of the core that reacts to events at the step they happen (the MAVLink
        vehicle sends them, and the state of that step) runs blocks of steps with this.
        """
        for _ in range(n):
            self._step()
            if self._events:
                break
        return self.take_events()

    def _step(self) -> None:
        k, logic, s = self.k, self.logic, self.s
        x = self.measurement  # the vehicle steers by what it knows, not by the truth
        self.guided.update(k, x, self.t)
        self.auto.update(k, x, self.t)
        if logic.mode is Mode.SURFTRAK:
            self._surftrak_step(x)
        sp = self.setpoint = logic.setpoint(x, self.dt)
        if logic.armed and self.motor_testing is None:
            self._armed_step(k, s, x, sp)
        else:  # the plant alone: disarmed (no command) or a motor test (the propeller only)
            n = 0.0 if self.motor_testing is None else self.motor_testing[0]
            self.command = ZERO_CMD if n == 0.0 else ap.ActuatorCommand(delta_s=0.0, delta_r=0.0,
                                                                        n=n)  # fmt: skip
            try:
                self.s = self.model.step(s, (0.0, 0.0, n), self.dt, self.current_ned)
            except PlantFault as exc:
                self._fault(exc)
        run = self.ocean_run
        if run is not None:  # the ocean at t + dt: contact, current, sensors, navigation
            run.step(self.s)  # stops the hull at the seafloor, in place
            if self._current_divisor and k % self._current_divisor == 0:  # i20: the arrows
                self.recorder.environment((k + 1) * self.dt, current=run.current_ned.copy())
            if int(run.estimate[E_EVENTS]) & V_CONTACT_ONSET:  # raw bits: no enum per step
                self._bottom_contact()
        if k % self._slow_divisor == 0:
            self._battery_tick()
            self._pilot_tick()
            self._motor_test_tick()
        self.k = k + 1
        self._record()

    def nav_error_m(self) -> float:
        """The horizontal navigation error |estimate - truth| (m; 0 without an ocean)."""
        x, s = self.measurement, self.s
        return math.hypot(float(x[I_X]) - float(s[I_X]), float(x[I_Y]) - float(s[I_Y]))

    def altitude_m(self) -> float | None:
        """The DVL altitude above the seafloor (m), None without bottom lock or an ocean."""
        return None if self.ocean_run is None else self.ocean_run.nav().altitude_m

    def _surftrak_step(self, x: np.ndarray) -> None:
        """SURFTRAK: the depth target follows the seafloor (``sitl.vehicle.surftrak``)."""
        logic, tracker = self.logic, self.surftrak
        if logic.pilot_moves_depth:  # the pilot has the depth target (as in ALT_HOLD)
            self._pilot_moved_depth = True
            return
        if self._pilot_moved_depth:
            self._pilot_moved_depth = False
            tracker.retarget(logic.depth_target)
        had_lock = tracker.has_lock
        depth = tracker.depth_target(
            depth_m=float(x[I_Z]), altitude_m=self.altitude_m(),
            ceiling_m=self.settings.surftrak_ceiling_m, depth_max_m=logic.limits.depth_max,
        )  # fmt: skip
        if depth is not None:
            logic.track_depth(depth)
        elif had_lock:
            self.notify("SURFTRAK: bottom lock lost, holding depth", Severity.WARNING,
                        key="surftrak-lock")  # fmt: skip

    def _record(self) -> None:
        recorder = self.recorder
        if type(recorder) is NullRecorder:  # nothing to keep: not even the call (issue 17)
            return
        logic, cmd = self.logic, self._command  # None or the decoded one: _st holds it
        rows = self._rows
        if recorder is not self._rows_of:  # a recorder given (or replaced): its block, if any
            step_rows = getattr(recorder, "step_rows", None)
            rows = self._rows = step_rows() if step_rows is not None else None
            self._rows_of, self._row_written = recorder, False
        t, armed = self.k * self.dt, logic.armed
        cmd = None if cmd is self._packed_cmd else cmd
        if rows is None:
            recorder.record_packed(t, self.s, self._st, cmd, self.setpoint, logic.mode, armed)
        else:
            if not self._row_written:  # no compiled step wrote it (disarmed, a fault, an ocean)
                put_row(rows.data, rows.n, self.s, self._st)
            self._row_written = False
            rows.put(t, cmd, self.setpoint if armed else None, logic.mode, armed)
        run = self.ocean_run  # issue 15 hook: the estimate beside the truth, 10 Hz
        if run is not None and self.k % self._slow_divisor == 0:
            e = run.estimate
            recorder.navigation(
                t, truth=(float(self.s[I_X]), float(self.s[I_Y])),
                estimate=(float(e[I_X]), float(e[I_Y])), pos_sd_m=float(e[E_POS_SD]),
            )  # fmt: skip

    def _armed_step(self, k: int, s: np.ndarray, x: np.ndarray, sp: ap.Setpoint) -> None:
        """Autopilot (when due) and plant in one compiled call (``sitl.core.compiled``).

        The same control law and the same plant kernel as ``autopilot.step`` followed by
        ``VehicleModel.step``, without Python between them; the autopilot inverts
        ``inversion_model`` from the measurement ``x``, the plant ``model`` integrates ``s``.
        """
        if sp is not self._sp_of:
            pack_setpoint(sp, self._sp_packed)
            self._sp_of = sp
        div = self.config.autopilot_divisor
        dt_ctl = self.dt * div if k % div == 0 else 0.0
        s_new, st = s.copy(), self._st.copy()
        rows = self._rows
        if rows is not None and self.ocean_run is None and self.recorder is self._rows_of:
            # the recorded row written as the step ends (the ocean may still move the hull)
            code = measured_vehicle_step_row(
                s_new, x, self._sp_packed, self.gains.vector, st, self.inversion_model.coeffs,
                self.model.coeffs, self.current_ned, self.dt, dt_ctl, self._work, rows.data,
                rows.n,
            )  # fmt: skip
            self._row_written = code == FAULT_NONE
        else:
            code = measured_vehicle_step(
                s_new, x, self._sp_packed, self.gains.vector, st, self.inversion_model.coeffs,
                self.model.coeffs, self.current_ned, self.dt, dt_ctl, self._work,
            )  # fmt: skip
        if code != FAULT_NONE:
            self._fault(self._fault_of(s, code))
            return
        self.s, self._st, self._ap_state = s_new, st, None
        self._command = self._packed_cmd = None  # decoded from st when read (``command``)

    def warm_up(self) -> None:
        """Load (or, on the first run after an install, compile) every kernel a step runs.

        Both paths of a step, the plant alone and autopilot and plant in one call, run once
        on copies of the state; nothing of the simulation changes. A MAVLink vehicle does
        this before its first HEARTBEAT, so no command waits on it.
        """
        s = self.s.copy()
        with contextlib.suppress(PlantFault):  # the first real step reports a fault properly
            self.model.step(s, (0.0, 0.0, 0.0), self.dt, self.current_ned)
        measured_vehicle_step(
            s, s.copy(), self._sp_packed, self.gains.vector, self._st.copy(),
            self.inversion_model.coeffs, self.model.coeffs, self.current_ned, self.dt, self.dt,
            self._work,
        )  # fmt: skip
        rows = np.zeros((1, ROW_WIDTH))  # the recorded steps' kernels (``sitl.recording.rows``)
        measured_vehicle_step_row(
            s, s.copy(), self._sp_packed, self.gains.vector, self._st.copy(),
            self.inversion_model.coeffs, self.model.coeffs, self.current_ned, self.dt, self.dt,
            self._work, rows, 0,
        )  # fmt: skip
        put_row(rows, 0, s, self._st)

    def _fault_of(self, s: np.ndarray, code: int) -> PlantFault:
        """The plant's own exception (with its numbers) for a fault the compiled step found.

        The plant step is repeated in Python with the command the compiled step computed
        (its scratch holds the new controller state) to get the exception and its message.
        """
        cmd = command_of(self._work[2])
        try:
            self.model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), self.dt, self.current_ned)
        except PlantFault as exc:
            return exc
        return PlantFault(FAULT_TEXT[code])

    def _bottom_contact(self) -> None:
        """The hull reached the seafloor: an event, and the reaction the settings name."""
        t, depth = (self.k + 1) * self.dt, float(self.s[I_Z])
        self._emit(BottomContact(t=t, depth_m=depth))
        action = self.settings.on_bottom_contact
        if action is ContactAction.DISABLED:
            return
        self.notify(f"Bottom contact at {depth:.1f} m", Severity.WARNING, key="bottom-contact")
        if action is ContactAction.SURFACE and self.logic.mode is not Mode.SURFACE:
            # An AUV's abort: propeller off, rise on its positive buoyancy (a vehicle driving
            # into the seabed cannot pitch up against it), SURFACE holding heading.
            self.logic.set_mode(Mode.SURFACE, self.measurement)
            self.logic.set_rpm(0.0)
            self.notify("Bottom contact: abort, propeller off, surfacing", Severity.CRITICAL)

    def _surge_through_water(self) -> float:
        """The true surge speed through the water (m/s): u minus the current along the hull."""
        s, vc = self.s, self.current_ned
        vn, ve, vd = float(vc[0]), float(vc[1]), float(vc[2])
        th, psi = float(s[I_THETA]), float(s[I_PSI])
        along = math.cos(th) * (math.cos(psi) * vn + math.sin(psi) * ve) - math.sin(th) * vd
        return float(s[I_U]) - along

    def _battery_tick(self) -> None:
        """Draw the period's energy; apply a battery failsafe's action (ArduSub's handler)."""
        s = self.s
        action = self.energy.tick(
            t=self.t, dt=self._slow_divisor * self.dt,
            thrust_n=self.model.propeller_thrust(float(s[I_N])),
            speed_m_s=self._surge_through_water(),
            armed=self.logic.armed, fs=self.settings.battery_failsafe,
        )  # fmt: skip
        if self.energy.level.value or self.energy.is_empty:
            self.set_failsafe("battery", active=True)
        if action is BattAction.SURFACE:
            self.logic.set_mode(Mode.SURFACE, self.measurement)
        elif action is BattAction.DISARM:
            self.logic.arm(False, self.measurement)

    def _pilot_tick(self) -> None:
        """Expired overrides reach the modes; the pilot-input failsafe (FS_PILOT_INPUT)."""
        pilot, settings = self.pilot, self.settings.pilot
        change = pilot.check(t=self.t, settings=settings, in_pilot_mode=self.mode in PILOT_MODES)
        if change is Transition.TRIGGERED:
            self.set_failsafe("pilot", active=True)
            self.notify("Lost manual control", Severity.CRITICAL)
            self.logic.stop_propeller()
            if settings.failsafe.action is PilotAction.DISARM:
                self.logic.arm(False, self.measurement)
        elif change is not None:
            self.set_failsafe("pilot", active=False)
        self.pilot_changed()

    def pilot_changed(self) -> list[str]:
        """Hand the pilot's channels to the modes when they changed; notes for ignored parts."""
        if self._axes == NEUTRAL and self.pilot.rc.is_idle():
            return []  # no pilot: the usual case for an AUV, kept cheap
        axes = self.pilot.axes(t=self.t, settings=self.settings.pilot)
        if axes == self._axes:
            return []
        self._axes = axes
        notes = self.logic.manual(axes, self.measurement)
        for note in notes:
            self.notify(note, Severity.WARNING, key=note)
        return notes

    def _motor_test_tick(self) -> None:
        test = self.motor_testing
        if test is not None and self.t - test[1] > MOTOR_TEST_TIMEOUT_S:
            self.motor_testing = None
            self.notify("Motor test timed out!")
            self.logic.arm(False, self.measurement)

    def _fault(self, exc: PlantFault) -> None:
        """Plant fault: reset floating at the surface where it was, disarmed, SURFACE mode."""
        self.faults += 1
        old = self.s
        psi = float(old[I_PSI]) if math.isfinite(old[I_PSI]) else 0.0
        s = self.model.initial_state(heading_rad=psi)
        for i in (I_X, I_Y):
            s[i] = float(old[i]) if math.isfinite(old[i]) else 0.0
        self.s = s
        self.logic.armed = False
        self.logic.set_mode(Mode.SURFACE, s)
        self.ap_state = ap.initial_state(s)
        self.command = ZERO_CMD
        self.motor_testing = None
        log.error("plant fault at t=%.2f s: %s", self.t, exc)
        self._emit(Fault(t=self.t, text=str(exc)))
        self.notify(f"Plant fault: {exc}", Severity.CRITICAL)
        self.notify("Disarmed, reset floating at the surface", Severity.CRITICAL)

    def reboot(self) -> None:
        """Restart the vehicle's computer (see the module docstring for what stays)."""
        self.guided.stop()
        self.mission.is_active = False
        self._boot()
        self.energy.reset_failsafe()
        self.failsafes.clear()
        self._notice_t.clear()

    def close(self) -> None:
        """Finish the recording (idempotent)."""
        self.recorder.close()
