"""How the simulation's body reacts: notices and failsafes, the 10 Hz checks, contact, faults.

``Reactions`` is the second layer of ``sitl.core.engine.Engine`` (over ``ReadOuts``): the
events the engine reports (``notify``, ``take_events``), the failsafes in force, and what the
vehicle does on its own: every ``SLOW_PERIOD_S`` the battery's draw and failsafe, the pilot's
channels and their failsafe, the motor test's time-out, the geofence, a leak (ArduPilot's 10 Hz
tasks; ArduSub checks its fence at 1 Hz, which 10 Hz only answers sooner); the hull
reaching the seafloor; a plant fault (reset floating at the surface, disarmed).
"""

from __future__ import annotations

import logging
import math

import numpy as np

import autopilot as ap
from autopilot.guidance import Point
from autopilot.layout import command_of
from autopilot.state import I_N, I_PSI, I_X, I_Y, I_Z
from sitl.core.compiled import FAULT_TEXT
from sitl.core.readouts import ReadOuts
from sitl.ocean import ContactAction
from sitl.plant import PlantFault
from sitl.recording.plan import fence_outlines  # no rerun
from sitl.vehicle.energy import BATTERY_PERIOD_S
from sitl.vehicle.events import BottomContact, Event, Fault, Notice, Severity
from sitl.vehicle.failsafe import BattAction, PilotAction, Transition
from sitl.vehicle.fence import CIRCLE, NAMES, FenceAction, Zone, fence_names
from sitl.vehicle.inputs import PilotAxes
from sitl.vehicle.modes import Mode

log = logging.getLogger("sitl.core.engine")

#: Keyed notices (an ignored setpoint a client re-sends) at most this often, simulated time.
NOTICE_REPEAT_S = 2.0
#: A velocity setpoint holds this long (s of simulated time) without a new one: then the
#: propeller stops (ArduSub's GUIDED_POSVEL_TIMEOUT_MS, 3 s).
VELOCITY_TIMEOUT_S = 3.0
#: Period of the battery, pilot-input and motor-test checks (s of simulated time).
SLOW_PERIOD_S = BATTERY_PERIOD_S
#: A motor test ends this long after its last DO_MOTOR_TEST (s): ArduSub's 2 Hz rule.
MOTOR_TEST_TIMEOUT_S = 0.5
PILOT_MODES = frozenset({Mode.MANUAL, Mode.STABILIZE, Mode.ALT_HOLD, Mode.SURFTRAK})
ZERO_CMD = ap.ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0)
NEUTRAL = PilotAxes()


def recorded_level(severity: Severity) -> str:
    """A notice's level in the recording, in rerun's text-log names.

    CRITICAL for EMERGENCY, ALERT and CRITICAL; ERROR; WARN; INFO for NOTICE and below.
    """
    if severity <= Severity.CRITICAL:
        return "CRITICAL"
    if severity == Severity.ERROR:
        return "ERROR"
    return "WARN" if severity == Severity.WARNING else "INFO"


class Reactions(ReadOuts):
    """The engine's events and failsafes, and its reactions (see the module docstring)."""

    def notify(
        self, text: str, severity: Severity = Severity.INFO, *, key: str | None = None,
        t: float | None = None,
    ) -> None:  # fmt: skip
        """Tell the operator something (a keyed notice at most every NOTICE_REPEAT_S).

        ``t``: the simulated time it happened, where that is not the step's start (``t``).
        """
        t = self.t if t is None else t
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
            level = recorded_level(event.severity)
            log.log(logging.WARNING if level != "INFO" else logging.INFO, "%s", event.text)
            self.recorder.event(event.t, event.text, level=level)
        self._events.append(event)

    def set_failsafe(self, name: str, *, active: bool) -> None:
        """Mark a failsafe as in force or cleared (the vehicle reports CRITICAL meanwhile)."""
        if active:
            self.failsafes.add(name)
        else:
            self.failsafes.discard(name)

    def _slow_checks(self) -> None:
        """The 10 Hz checks at t = k * dt, k a multiple of the period: once the step to t ended.

        They read the state at t, after that step's row was recorded; what they change (a
        failsafe's mode, a disarm) takes effect from the next step on.
        """
        self._battery_tick()
        self._pilot_tick()
        self._motor_test_tick()
        self._velocity_tick()
        self._fence_tick()
        self._leak_tick()

    def ticks_are_quiet(self, q: np.ndarray) -> bool:
        """Whether the 10 Hz checks would change nothing but the battery until a command.

        True when no pilot has been heard (nothing to expire or lose), no velocity setpoint
        waits to time out, no leak was ever reported, no motor test runs and, armed, no fence
        is on, breached or drawn; and the battery's tick can run compiled (``q`` is filled:
        ``Energy.pack_tick``). Then a block of steady steps runs through the instants
        (``sitl.core.compiled.steady_steps``, with ``sitl.vehicle.energy.quiet_tick`` the
        battery's tick) and ends at one whose battery tick would do more.
        """
        pilot = self.pilot
        if (self.velocity_hold is not None or self.hull_leak or self.leak.last_report_s is not None
                or self.motor_testing is not None or pilot.last_input_t is not None
                or pilot.failsafe_active or self._axes != NEUTRAL
                or not pilot.rc.is_idle()):  # fmt: skip
            return False
        armed = self.logic.armed
        if armed:
            fence = self.fence
            if fence.breached or self._fence_circle is not None or fence.present(
                    self.settings.fence):  # fmt: skip
                return False
        return self.energy.pack_tick(q, fs=self.settings.battery_failsafe, armed=armed,
                                     dt=self._slow_divisor * self.dt)  # fmt: skip

    def _leak_tick(self) -> None:
        """A leak a detector reported (``report_leak``): ArduSub's leak failsafe."""
        leak = self.leak
        if self.hull_leak:
            leak.report(self.t)
        elif leak.last_report_s is None:
            return  # never wet: the common case
        out = leak.check(t=self.t, action=self.settings.leak_action, armed=self.logic.armed)
        if out.warn:
            self.notify("Leak Detected", Severity.CRITICAL)
        self.set_failsafe("leak", active=out.in_force)
        if out.surface and self.logic.mode is not Mode.SURFACE:
            self.logic.set_mode(Mode.SURFACE, self.measurement)
            self.notify("Leak failsafe: SURFACE", Severity.CRITICAL)

    def _fence_tick(self) -> None:
        """The geofence, armed only (as ArduSub): a notice per new breach and per clearing.

        On a new breach FENCE_ACTION 1 surfaces (SURFACE mode); 0 only reports, which is all
        ArduSub does whatever the parameter says.
        """
        if not self.logic.armed:
            return
        fs, x = self.settings.fence, self.measurement  # what the vehicle knows
        north, east = self.home_ned()
        out = self.fence.check(fs, position=Point(north=float(x[I_X]), east=float(x[I_Y])),
                               depth_m=float(x[I_Z]), home=Point(north=north, east=east),
                               t=self.t)  # fmt: skip
        circle = (north, east, fs.radius_m) if out.on & CIRCLE else None
        if circle != self._fence_circle:  # on, off, moved or resized: drawn again
            self.draw_fence(circle)
        if out.cleared:
            self.notify(f"{fence_names(out.cleared)} breach cleared")
        if not out.new:
            return
        beyond = ", ".join(f"{NAMES[bit]} {m:.1f} m out" for bit, m in out.outside_m)
        self.notify(f"{fence_names(out.new)} breached ({beyond})", Severity.WARNING)
        if fs.action is FenceAction.SURFACE and self.logic.mode is not Mode.SURFACE:
            self.logic.set_mode(Mode.SURFACE, self.measurement)
            self.notify("Fence breach: SURFACE", Severity.WARNING)

    def draw_fence(self, circle: tuple[float, float, float] | None) -> None:
        """Draw the fence in the recording: the uploaded zones and the circle fence about home.

        ``circle`` is (north, east, radius m) of the circle fence while it is on, else None.
        The fences the vehicle checks are drawn from when it checks them (armed, as ArduSub),
        an upload at once; the depth limits are not drawn.
        """
        self._fence_circle = circle
        zones = self.fence.zones
        if circle is not None:
            zones += (Zone(inclusion=True, center=Point(north=circle[0], east=circle[1]),
                           radius_m=circle[2]),)  # fmt: skip
        drawn = fence_outlines(zones)
        self.recorder.fence(self.t, drawn.strips, drawn.inclusion)

    def _velocity_tick(self) -> None:
        """A velocity setpoint not renewed for ``VELOCITY_TIMEOUT_S``: the propeller stops.

        Only while GUIDED still holds that velocity's speed (another command since has
        replaced it, and nothing is stopped).
        """
        hold = self.velocity_hold
        if hold is None or self.t < hold[0]:
            return
        self.velocity_hold = None
        logic = self.logic
        if logic.in_guided and self.targets().speed == hold[1]:
            logic.set_rpm(0.0)
            self.notify(f"Velocity setpoint timed out ({VELOCITY_TIMEOUT_S:g} s): propeller "
                        "stopped", Severity.WARNING)  # fmt: skip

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

    def _bottom_contact(self) -> None:
        """The hull reached the seafloor: an event, and the reaction the settings name."""
        t, depth = (self.k + 1) * self.dt, float(self.s[I_Z])
        self._emit(BottomContact(t=t, depth_m=depth))
        action = self.settings.on_bottom_contact
        if action is ContactAction.DISABLED:
            return
        self.notify(f"Bottom contact at {depth:.1f} m", Severity.WARNING, key="bottom-contact", t=t)
        if action is ContactAction.SURFACE and self.logic.mode is not Mode.SURFACE:
            # An AUV's abort: propeller off, rise on its positive buoyancy (a vehicle driving
            # into the seabed cannot pitch up against it), SURFACE holding heading.
            self.logic.set_mode(Mode.SURFACE, self.measurement)
            self.logic.set_rpm(0.0)
            self.notify("Bottom contact: abort, propeller off, surfacing", Severity.CRITICAL, t=t)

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
