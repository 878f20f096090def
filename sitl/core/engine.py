"""The simulation's body: state, clock k * dt, the step, the vehicle's parts, events, reboot.

Three layers: ``sitl.core.readouts`` declares the state and reads it, ``sitl.core.reactions``
adds the events, failsafes and the vehicle's own reactions (the 10 Hz checks, seafloor
contact, plant faults), and ``Engine`` here builds the parts and runs the step.

``Engine.step()`` is one physics step: the GUIDED goto and AUTO's executor run (when due),
the mode logic builds the autopilot's setpoint, the autopilot runs (every
``autopilot_divisor`` steps; a motor test overrides its command), the plant is integrated,
and every ``SLOW_PERIOD_S`` the battery, the pilot's channels and failsafe and the motor
test's timeout are checked (10 Hz, phase-locked to k = 0, like ArduPilot's 10 Hz tasks): at
t = k * dt, once the step to t has ended, on the state at t. Steps that run only the
autopilot, the plant and the ocean with one setpoint (``_steady``) run several at a time in
one compiled call, up to the next of those instants, with the same results as one by one.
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
from dataclasses import replace

import numpy as np

import autopilot as ap
from autopilot import mission_executor as mx
from autopilot.guidance import Point
from autopilot.layout import N_SETPOINT, pack_setpoint, pack_state
from autopilot.state import I_THETA, I_X, I_Y, I_Z, N_STATE
from sitl.core.compiled import (
    FAULT_NONE,
    N_TICKS,
    T_EVERY,
    T_LAST_K,
    T_RAN,
    measured_vehicle_step,
    measured_vehicle_step_row,
    new_work,
    put_row,
    steady_ocean_steps,
    steady_steps,
)
from sitl.core.fleet import plant_in
from sitl.core.reactions import NEUTRAL, SLOW_PERIOD_S, ZERO_CMD, Reactions
from sitl.core.types import Recorder, SimConfig
from sitl.geo import geo_of, ned_of
from sitl.ocean import Environment, Ocean, OceanRun
from sitl.ocean.layout import E_EVENTS, E_POS_SD, V_CONTACT_ONSET
from sitl.plant import PlantFault, VehicleModel
from sitl.plant.model import PITCH_LIMIT_RAD
from sitl.recording.null import NullRecorder
from sitl.recording.plan import seafloor_arrays  # i20: the seafloor drawn in the recording
from sitl.recording.rows import ROW_WIDTH, StepRows
from sitl.vehicle.auto import AutoRunner, MissionState
from sitl.vehicle.battery import BatteryParams
from sitl.vehicle.channels import ModeLogic
from sitl.vehicle.energy import Energy, tick_array
from sitl.vehicle.events import Event, HomeMoved, Severity
from sitl.vehicle.failsafe import LeakWatch
from sitl.vehicle.fence import FenceWatch
from sitl.vehicle.guided import CircleHold, GuidedGoto
from sitl.vehicle.inputs import Outcome
from sitl.vehicle.modes import Mode
from sitl.vehicle.pilot import Pilot
from sitl.vehicle.settings import Settings
from sitl.vehicle.surftrak import SurfaceTracker
from sitl.vehicle.ticks import next_tick

log = logging.getLogger(__name__)

#: Period of the current arrows in the recording (s of simulated time; i20).
CURRENT_DRAW_PERIOD_S = 1.0
#: Largest home or goto distance from the NED origin (m): the flat-earth frame is good to a
#: few mm there (ArduSub's EKF_ORIGIN_MAX_DIST_M is the same 50 km).
MAX_HOME_MOVE_M = 50_000.0


#: Most steps ``Engine.step_kept`` runs in one call (rows a ``KeptSteps`` holds).
KEPT_ROWS = 128


class KeptSteps:
    """The steps of one steady block, kept for a reader outside the core (``step_kept``).

    Attributes:
        data: ``KEPT_ROWS`` rows of the recording's layout (``sitl.recording.rows``: the
            plant state, then the packed controller state) as each step ended; row j is
            step ``k0 + 1 + j``, for j below ``n``.
        k0: The step before the first kept one.
        n: Steps kept.
        armed: Whether the steps ran armed (the commands are the controller state's), or
            disarmed (no command).
        ticks: The 10 Hz ticks the block ran inside its compiled call: the first ``ticks``
            rows of ``q``'s tick log (``sitl.vehicle.energy.log_tick``) say at which step
            each ran and what the pack was after it. 0 when the block ran none.
        q: The tick array those rows are in (the engine's; read it before the next step).
        checked: Whether the last step's 10 Hz checks ran in Python after the call (so
            what they changed, the pack or a notice, is not in the rows or the log).
    """

    __slots__ = ("armed", "checked", "data", "k0", "n", "q", "ticks")

    def __init__(self) -> None:
        self.data = np.zeros((KEPT_ROWS, ROW_WIDTH))
        self.k0, self.n, self.ticks, self.armed, self.checked = 0, 0, 0, False, False
        self.q = np.zeros(0)


def _checked_state(s: np.ndarray) -> np.ndarray:
    """A copy of a 15-entry plant state; ValueError naming what is wrong with it."""
    x = np.array(s, dtype=np.float64)
    if x.shape != (N_STATE,) or not np.all(np.isfinite(x)):
        raise ValueError(f"initial_state: want {N_STATE} finite entries, got {s!r}")
    if not abs(x[I_THETA]) < PITCH_LIMIT_RAD:
        raise ValueError(f"initial_state: pitch {x[I_THETA]:.3f} rad beyond the 80 deg guard")
    return x


class Engine(Reactions):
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
        self.recorder = recorder if recorder is not None else NullRecorder()
        self.s = (model.initial_state(heading_rad=config.home.heading) if initial_state is None
                  else _checked_state(initial_state))  # fmt: skip
        #: The controller state, packed (``autopilot.layout``): the compiled step advances it.
        #: ``s`` and ``_st`` are replaced by new arrays, never written once a step is over: a
        #: recorder given the steps one by one keeps them (``Recorder.record_packed``).
        self._st = pack_state(ap.initial_state(self.s)).copy()
        self._ap_state = None
        self._packed_cmd = None  # the command ``_st`` holds
        #: The command acting now; None: the one ``_st`` holds, decoded when read (``command``).
        self._command = ZERO_CMD
        self._sp_packed = np.zeros(N_SETPOINT)
        self._sp_of: ap.Setpoint | None = None  # the setpoint _sp_packed holds
        self._work = new_work()
        self._x_scratch = np.empty(N_STATE)  # what the vehicle measures at a steady step
        self._vc_scratch = np.empty(3)  # the current at a steady step in an ocean
        self._steady_out = np.zeros(2, dtype=np.int64)  # ``steady_ocean_steps``'s ``out``
        self._ticks = np.zeros(N_TICKS, dtype=np.int64)  # ``steady_steps``'s 10 Hz instants
        self._tick_q = tick_array()  # their battery (``Energy.pack_tick``)
        self._no_rows = np.zeros((1, ROW_WIDTH))  # steady steps without a recorder
        #: The recorder's block the steps write their rows into (``sitl.recording.rows``),
        #: None: it takes ``record_packed``; ``_rows_of``: the recorder it came from.
        self._rows: StepRows | None = None
        self._rows_of: object = None
        self._row_written = False  # the compiled step wrote this step's row
        self._still = np.zeros(3)
        self.mission = MissionState(mx.Home(position=ned_of(self.home.lat_deg, self.home.lon_deg,
                                                            origin=self.origin)))  # fmt: skip
        self.faults = 0
        #: The geofence's zones and breaches (``sitl.vehicle.fence``); checked at 10 Hz.
        self.fence = FenceWatch()
        #: The circle fence about home drawn in the recording: (north, east, radius m) or None.
        self._fence_circle = None
        #: Failsafes in force now ("gcs", "battery", "pilot", "leak"): the vehicle is CRITICAL.
        self.failsafes = set()
        #: Water in the hull where the vehicle's own leak detector is (SIM_LEAK; physical:
        #: through a reboot too).
        self.hull_leak = False
        self._events = []
        self._notice_t = {}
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
        self.auto = AutoRunner(self.mission, self.logic, dt=self.dt, emit=self._emit,
                               set_home=self._mission_home)  # fmt: skip
        self.auto.configure(self.settings)
        self.guided = GuidedGoto(self.logic, dt=self.dt, emit=self._emit)
        #: CIRCLE's and POSHOLD's circle (``sitl.vehicle.guided.CircleHold``).
        self.circle = CircleHold(self.logic, dt=self.dt, emit=self._emit)
        self.pilot = Pilot(self.settings.pilot, say=self.notify)
        #: The pilot axes the modes last read (None: hand them over again, e.g. a new mode).
        self._axes = NEUTRAL
        #: The motor test running: (propeller command rpm, time of its last command s).
        self.motor_testing = None
        #: A velocity setpoint in force: (the time it times out s, its speed m/s).
        self.velocity_hold = None
        #: A leak detector's reports and the leak failsafe (``sitl.vehicle.failsafe``).
        self.leak = LeakWatch()
        #: SURFTRAK's wanted altitude and seafloor filter; the pilot moving its depth target.
        self.surftrak = SurfaceTracker(self.dt)
        self._pilot_moved_depth = False

    def _apply_pilot_rates(self) -> None:
        pilot = self.settings.pilot
        self.logic.climb_rate_m_s = pilot.climb_rate_m_s
        self.logic.descent_rate_m_s = pilot.descent_m_s

    def step(self, n: int = 1) -> list[Event]:
        """Run ``n`` physics steps; returns the events since the last ``take_events``."""
        while n > 0:
            n -= self._advance(n)
        return self.take_events()

    def step_until_event(self, n: int) -> list[Event]:
        """Up to ``n`` steps, ending early after a step that reported an event; returns them.

        A client of the core that reacts to events at the step they happen (the MAVLink
        vehicle sends them, and the state of that step) runs blocks of steps with this.
        Events not yet taken end it after its first step.
        """
        if self._events and n > 0:
            self._step()
            return self.take_events()
        while n > 0 and not self._events:
            n -= self._advance(n)
        return self.take_events()

    def step_kept(self, n: int, keep: KeptSteps) -> list[Event] | None:
        """Up to ``n`` steady steps in one compiled call, each one's row kept in ``keep``.

        The steps ``step_until_event`` would run first, one block of ``_steady`` (at most
        ``KEPT_ROWS``), with the rows of their states written into ``keep`` (and into the
        recording as ever), so that a client of the core can read what each step left
        without ending a block at it (the MAVLink vehicle frames its telemetry from them).
        Returns the events since the last ``take_events`` (they end the block after their
        step), or None when no block could run (the next step is not steady, events are
        waiting, or the vehicle is in an ocean): nothing ran, and ``step_until_event`` is the
        way on.
        """
        if self._events or self.ocean_run is not None:
            return None
        if not self._steady(min(n, KEPT_ROWS), keep):
            return None
        return self.take_events()

    def _advance(self, n: int) -> int:
        """At most ``n`` (> 0) steps: a block of steady steps, else one step; the steps run."""
        ran = self._steady(n)
        if not ran:
            self._step()
            ran = 1
        return ran

    def _steady(self, n: int, keep: KeptSteps | None = None) -> int:
        """Up to ``n`` steady steps in one compiled call (``steady_steps``); the steps run.

        Steady: no motor test, not SURFTRAK, the mode logic's setpoint steady
        (``ModeLogic.is_steady``), and neither the goto nor AUTO's executor nor the
        recording's current arrows due before the last of the steps, which ends at the next
        10 Hz instant at the latest (the checks run after it, as after a single step), or,
        with checks that can change nothing but the battery (``ticks_are_quiet``), at the
        first instant whose battery tick would do more, the others run inside the call
        (``steady_steps``' ``ticks``; recorded in an ocean, the block still ends at the next
        instant, whose navigation this method records, its tick run in the call); the
        recording, if any, takes every step into the
        engine's block (``step_rows``). Then each step is the autopilot and the plant alone
        (disarmed: the plant alone with no command), and in an ocean its step
        (``steady_ocean_steps``, which hands back a step that needs fresh noise or touched the
        seafloor for this method to finish). The call gives the same states, controller
        states, ocean, battery, events and recorded rows, bit for bit, as ``_step`` one by
        one (the rows of one call share its wall clock). 0 when the next step is not steady,
        or only one would be. With ``keep`` (``step_kept``), each step's row is also kept
        there (written there by the call when nothing records).
        """
        logic = self.logic
        if (n < 2 or self.motor_testing is not None or logic.mode is Mode.SURFTRAK
                or not logic.is_steady):  # fmt: skip
            return 0
        k, run = self.k, self.ocean_run
        slow, arrows, ticks = self._slow_divisor, self._current_divisor, self._ticks
        end = min(k + n, self.guided.quiet_until(k), self.circle.quiet_until(k),
                  self.auto.quiet_until(k))  # fmt: skip
        recorder = self.recorder
        quiet = self.ticks_are_quiet(self._tick_q)
        ticks[T_EVERY] = slow if quiet else 0
        if not quiet or (run is not None and type(recorder) is not NullRecorder):
            # in an ocean a recording takes the navigation at each instant, after the block
            end = min(end, next_tick(k + 1, slow))
        if arrows:
            end = min(end, next_tick(k, arrows))
        rows, block, n0 = self._rows, self._no_rows, -1
        if type(recorder) is not NullRecorder:
            if rows is None or recorder is not self._rows_of:
                return 0  # steps handed over one by one, or a recorder not bound yet
            end = min(end, k + rows.cap - rows.n)
            block, n0 = rows.data, rows.n
        elif keep is not None:
            block, n0 = keep.data, 0
        m = end - k
        if m < 2:
            return 0
        sp = self.setpoint = logic.setpoint(self.measurement, self.dt)
        if sp is not self._sp_of:
            pack_setpoint(sp, self._sp_packed)
            self._sp_of = sp
        s, st, out = self.s.copy(), self._st.copy(), self._steady_out
        args = (self._sp_packed, self.gains.vector, st, self.inversion_model.coeffs,
                self.model.coeffs)  # fmt: skip
        div, armed = self.config.autopilot_divisor, logic.armed
        if run is None:
            ran: int = steady_steps(s, self._x_scratch, *args, self._still, self.dt, div, k, m,
                                    self._work, block, n0, int(armed), ticks,
                                    self._tick_q)  # fmt: skip
        else:
            sea = (run.ocean.ps, run.world, run.noise.z, run.estimate, self._x_scratch,
                   self._vc_scratch, run.k)  # fmt: skip
            ran = steady_ocean_steps(s, *args, self.dt, div, k, m, self._work, block, n0, sea,
                                     out, int(armed), ticks, self._tick_q)  # fmt: skip
        last_tick = int(ticks[T_LAST_K]) if quiet else -1  # the last instant run in the block
        if quiet and ticks[T_RAN]:
            self.energy.take_tick(self._tick_q)
        if not ran:
            return 0
        if keep is not None:
            if block is not keep.data:  # recorded: the recording's block has the rows
                keep.data[:ran] = block[n0 : n0 + ran]
            keep.k0, keep.n, keep.armed = k, ran, armed
            keep.ticks, keep.q = (int(ticks[T_RAN]) if quiet else 0), self._tick_q
        # the last step's ocean asks for noise or met the seafloor: finished below
        finish = run is not None and bool(out[1])
        done = ran - 1 if finish else ran
        if armed:
            self.s, self._st, self._ap_state = s, st, None
            self._command = self._packed_cmd = None  # decoded from st when read (``command``)
        else:  # the controller state as it was; no command drives the plant
            self.s, self.command = s, ZERO_CMD
        self.k = k + done
        if run is not None:
            run.k += ran
            run.state = s
        if rows is not None and n0 >= 0 and done:
            dt = self.dt
            rows.put_run([j * dt for j in range(k + 1, k + done + 1)],
                         None if armed else ZERO_CMD, sp if armed else None, logic.mode,
                         armed)  # fmt: skip
            if run is not None and self.k % slow == 0:
                self._record_navigation()
        if finish and run is not None:  # the rest of that step, as ``_step`` does it
            if out[0]:
                run.noise.refill(int(out[0]), run.world)
            if int(run.estimate[E_EVENTS]) & V_CONTACT_ONSET:
                self._bottom_contact()
            self.k += 1
            self._record()
        checked = self.k % slow == 0 and last_tick != self.k  # not run in the block
        if keep is not None:
            keep.checked = checked
        if checked:
            self._slow_checks()
        return ran

    def _step(self) -> None:
        k, logic, s = self.k, self.logic, self.s
        x = self.measurement  # the vehicle steers by what it knows, not by the truth
        self.guided.update(k, x, self.t)
        self.circle.update(k, x, self.t)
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
        self.k = k + 1
        self._record()
        if self.k % self._slow_divisor == 0:
            self._slow_checks()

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
        if self.ocean_run is not None and self.k % self._slow_divisor == 0:
            self._record_navigation()

    def _record_navigation(self) -> None:
        """Issue 15 hook: the estimate beside the truth, 10 Hz (in an ocean)."""
        run = self.ocean_run
        assert run is not None
        e = run.estimate
        self.recorder.navigation(
            self.k * self.dt, truth=(float(self.s[I_X]), float(self.s[I_Y])),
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
        args = (self._sp_packed, self.gains.vector, self._st.copy(), self.inversion_model.coeffs,
                self.model.coeffs)  # fmt: skip
        div = self.config.autopilot_divisor
        steady_steps(s, self._x_scratch, *args, self._still, self.dt, div, 0, 1, self._work,
                     self._no_rows, -1, 1, np.zeros(N_TICKS, dtype=np.int64),
                     tick_array())  # fmt: skip
        run = self.ocean_run
        if run is not None:  # on copies of the ocean's state and estimate
            sea = (run.ocean.ps, run.world.copy(), run.noise.z, run.estimate.copy(),
                   self._x_scratch, self._vc_scratch, run.k)  # fmt: skip
            steady_ocean_steps(s, *args, self.dt, div, 0, 1, self._work, self._no_rows, -1, sea,
                               np.zeros(2, dtype=np.int64), 1, np.zeros(N_TICKS, dtype=np.int64),
                               tick_array())  # fmt: skip

    def set_home(self, lat_deg: float, lon_deg: float) -> Outcome:
        """Move home (DO_SET_HOME) to lat/lon (deg); the surface altitude and the origin stay."""
        if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)
                and abs(lat_deg) <= 90.0 and abs(lon_deg) <= 180.0):  # fmt: skip
            return Outcome(False, f"DO_SET_HOME: bad location {lat_deg}, {lon_deg}")
        p = ned_of(lat_deg, lon_deg, origin=self.origin)
        if math.hypot(p.north, p.east) > MAX_HOME_MOVE_M:
            return Outcome(
                False, f"DO_SET_HOME: more than {MAX_HOME_MOVE_M / 1000:g} km from origin"
            )
        self.home = replace(self.home, lat_deg=lat_deg, lon_deg=lon_deg)
        self.mission.set_home(mx.Home(position=p))
        self._emit(HomeMoved(t=self.t, home=self.home))
        self.notify(f"Home set to {lat_deg:.7f}, {lon_deg:.7f}")
        return Outcome(True, "Home set")

    def _mission_home(self, where: Point) -> None:
        """A mission's DO_SET_HOME: home to ``where`` (NED, m); a refusal is a warning."""
        at = geo_of(where, origin=self.origin)
        out = self.set_home(at.lat_deg, at.lon_deg)
        if not out.ok:
            self.notify(out.text, Severity.WARNING)

    def reboot(self) -> None:
        """Restart the vehicle's computer (see the module docstring for what stays)."""
        self.guided.stop()
        self.circle.stop()
        self.mission.is_active = False
        self.fence = FenceWatch(self.fence.zones)  # the fence is kept, not its breaches
        self._boot()
        self.energy.reset_failsafe()
        self.failsafes.clear()
        self._notice_t.clear()

    def close(self) -> None:
        """Finish the recording (idempotent)."""
        self.recorder.close()
