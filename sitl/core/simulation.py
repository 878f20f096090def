"""One simulated REMUS on one clock, k * dt: every command the MAVLink surface accepts, in SI.

``Simulation`` is the ``Engine`` (state, clock, step, parts, events: ``sitl.core.engine``) plus
its commands. Commands (``arm``, ``set_mode``, ``set_depth``, ``goto``, ``manual``, ...) take
effect at the next step boundary and return an ``Outcome`` (accepted or not, and why), or
the list of reasons for the parts of a setpoint they could not apply. What happens on the
way (notices for the operator, mission items reached, faults) is collected as events:
``step`` returns them, ``take_events`` drains them. Nothing here touches a socket or a clock;
the MAVLink vehicle (``sitl.mavlink``) and headless users drive the same object.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import autopilot as ap
from autopilot import mission_executor as mx
from autopilot.angles import ssa
from autopilot.guidance import Point
from autopilot.state import I_PSI, I_X, I_Y, I_Z
from sitl.core.engine import MAX_HOME_MOVE_M, Engine
from sitl.core.reactions import VELOCITY_TIMEOUT_S
from sitl.recording.plan import mission_path  # i20 (no rerun)
from sitl.vehicle.channels import CIRCLE_MODES
from sitl.vehicle.events import MissionCurrent, Severity
from sitl.vehicle.fence import ALL_FENCES, Zone, fence_names
from sitl.vehicle.guided import GotoTarget
from sitl.vehicle.inputs import ManualInput, Outcome, SetpointInput, TurnRequest
from sitl.vehicle.joystick import ButtonRequest, Request, boot_gain
from sitl.vehicle.modes import Mode
from sitl.vehicle.settings import Settings

#: The vehicle's one motor (DO_MOTOR_TEST): the propeller.
PROPELLER_MOTOR = 1
#: A velocity setpoint slower than this (m/s) stops the propeller (no course to hold).
STOP_SPEED_M_S = 0.05
#: A velocity setpoint's yaw this close to its course (rad) is the course (MAVSDK sends both).
YAW_AGREES_RAD = math.radians(10.0)


class Simulation(Engine):
    """One vehicle: state, clock and every command the MAVLink surface accepts, in SI."""

    # ----------------------------------------------------------------- arming and modes
    def arm(self, armed: bool = True) -> Outcome:
        """Arm (ArduSub arms in every mode) or disarm; arming restarts the autopilot bumpless.

        Arming is refused (with ArduPilot's pre-arm text) while the battery is empty, in
        failsafe, or below BATT_ARM_VOLT / BATT_ARM_MAH.
        """
        if armed and not self.logic.armed:
            why = self.energy.arm_refusal(self.settings.battery_failsafe)
            if why is not None:
                return Outcome(False, why)
        out = self.logic.arm(armed, self.measurement)
        if out.ok and armed:
            self.ap_state = ap.initial_state(self.measurement)
            self._axes = None  # arming re-enters the mode: it reads the sticks afresh
        if not armed:
            self.motor_testing = None
        return out

    def disarm(self) -> Outcome:
        """Disarm."""
        return self.arm(False)

    def set_mode(self, mode: Mode | int | str) -> Outcome:
        """Switch mode (a ``Mode``, an ArduSub mode number or name); ends a guided goto."""
        if isinstance(mode, str):
            try:
                mode = Mode[mode.strip().upper()]
            except KeyError:
                return Outcome(False, f"Mode {mode!r} unknown")
        altitude = self.altitude_m()
        out = self.logic.set_mode(int(mode), self.measurement, auto_refusal=self.auto.refusal(),
                                  surftrak_refusal=self.surftrak.refusal(altitude))  # fmt: skip
        if out.ok and self.logic.mode is Mode.SURFTRAK and altitude is not None:
            self.surftrak.engage(depth_m=float(self.measurement[I_Z]), altitude_m=altitude)
            self.notify(f"rangefinder target is {altitude:.2f} meters")  # ArduSub's words
        elif out.ok:
            self.surftrak.disengage()
        if out.ok:
            self.guided.stop()
            self.velocity_hold = None
            self._axes = None  # the new mode reads the sticks as they are (ArduSub: every loop)
            self._hold_circle()
        return out

    def _hold_circle(self) -> None:
        """A mode just entered: CIRCLE's or POSHOLD's circle starts, any other ends it.

        POSHOLD circles the point where it began; CIRCLE (whose centre ArduSub puts ahead) a
        centre abeam, on the side it turns to, so the vehicle is on the circle at once. Both
        at CIRCLE_RADIUS in CIRCLE_RATE's direction and at the speed held (else WP_SPD).
        """
        self.circle.stop()
        mode = self.logic.mode
        if mode not in CIRCLE_MODES:
            return
        x, st = self.measurement, self.settings
        r, psi = st.circle_radius_m, float(x[I_PSI])
        center = Point(north=float(x[I_X]), east=float(x[I_Y]))
        if mode is Mode.CIRCLE:
            side = 1.0 if st.circle_clockwise else -1.0
            center = Point(north=center.north - side * r * math.sin(psi),
                           east=center.east + side * r * math.cos(psi))  # fmt: skip
        speed = self.targets().speed or st.cruise_speed_m_s
        self.circle.start(mode, center, x, self.t, radius_m=r, is_clockwise=st.circle_clockwise,
                          speed_m_s=min(speed, self.logic.limits.speed_max))  # fmt: skip

    # ----------------------------------------------------------------- setpoints
    def turn(self, request: TurnRequest) -> Outcome:
        """A heading change (short way, or a forced direction / rate); ends a guided goto."""
        out = self.logic.turn(request, self.measurement)
        if out.ok:
            self._end_goto("heading command")
        return out

    def set_heading(self, heading_rad: float) -> Outcome:
        """Hold a heading (rad, NED), turning the short way."""
        return self.turn(TurnRequest(heading=heading_rad))

    def set_speed(self, speed_m_s: float) -> Outcome:
        """Surge speed through the water (m/s); in AUTO the mission speed, in a goto its speed."""
        self.velocity_hold = None  # a speed of its own: no velocity's timeout stops it
        out = self.logic.set_speed(speed_m_s)
        if out.ok and self.logic.mode is Mode.AUTO and not self.logic.nav_guided:
            self.auto.set_speed(speed_m_s, self.measurement, self.t)
        if out.ok:
            self.guided.set_speed(speed_m_s)
        return out

    def set_rpm(self, rpm: float) -> Outcome:
        """Propeller command (rpm, negative astern); refused during a guided goto."""
        if self.guided.is_active:
            return Outcome(False, "Rpm refused during a guided goto: set a speed instead")
        self.velocity_hold = None
        return self.logic.set_rpm(rpm)

    def apply_setpoint(self, setpoint: SetpointInput) -> list[str]:
        """Apply the channels a setpoint carries; each ignored part is a notice (and returned).

        During a guided goto a depth or speed changes the goto's; a heading or yaw rate ends it.
        A setpoint with a horizontal goal (``SetpointInput.goal``) is a goto there in GUIDED
        (``_goal_setpoint``), as ArduSub's ``guided_set_destination``, and one with a velocity
        a course and speed (``_velocity_setpoint``), as its ``guided_set_velocity``; in another
        mode they are ignored (a notice) and the rest applies.
        """
        guided = self.logic.in_guided
        if guided and setpoint.goal is not None:
            notes = self._goal_setpoint(setpoint)
        elif guided and setpoint.velocity is not None:
            notes = self._velocity_setpoint(setpoint)
        else:
            if setpoint.goal is not None or setpoint.velocity is not None:
                what = "position" if setpoint.goal is not None else "velocity"
                why = f"{what} ignored in {self.logic.mode.name} (GUIDED only)"
                setpoint = replace(setpoint, goal=None, velocity=None,
                                   ignored=(*setpoint.ignored, why))  # fmt: skip
            if setpoint.speed is not None:  # a speed of its own: no velocity's timeout
                self.velocity_hold = None
            notes = self.logic.apply_setpoint(setpoint, self.measurement)
            self._steer_goto(setpoint)
        for note in notes:
            self.notify(note, Severity.WARNING, key=note)
        return notes

    def _steer_goto(self, setpoint: SetpointInput) -> None:
        """A setpoint during a goto: its depth or speed changes the goto's; a heading ends it."""
        if not (self.guided.is_active and self.logic.in_guided):
            return
        if setpoint.heading is not None or setpoint.yaw_rate is not None:
            self._end_goto(setpoint.source)
        sp = self.setpoint_depth(setpoint)
        if sp is not None:
            self.guided.set_depth(sp)
        if setpoint.speed is not None and 0.0 < setpoint.speed <= self.logic.limits.speed_max:
            self.guided.set_speed(setpoint.speed)

    def _goal_setpoint(self, sp: SetpointInput) -> list[str]:
        """A setpoint with a goal, in GUIDED: a goto there; the reasons for what was not used.

        The point is measured from what the vehicle knows of its position (and heading, in
        the body frame); the depth is the setpoint's, else the one held (``held_depth``);
        a body-frame speed or the velocity's speed is the goto's speed. Its yaw is not used
        (the goto steers), silently as in ArduSub: clients send one with every position
        (MAVSDK's ``PositionNedYaw``). The same goal again (a client streaming it) leaves the
        goto as it is.
        """
        assert sp.goal is not None
        notes = [f"{sp.source}: {why}" for why in sp.ignored]
        a, b = sp.goal
        if sp.goal_frame != "ned":
            x = self.measurement
            if sp.goal_frame == "body":  # forward, right -> north, east
                c, s = math.cos(float(x[I_PSI])), math.sin(float(x[I_PSI]))
                a, b = a * c - b * s, a * s + b * c
            a, b = float(x[I_X]) + a, float(x[I_Y]) + b
        if sp.depth is None:
            depth = self.held_depth()
        else:
            depth = sp.depth + (float(self.s[I_Z]) if sp.depth_is_offset else 0.0)
        speed = sp.speed
        if speed is None and sp.velocity is not None and math.hypot(*sp.velocity) > 0.0:
            speed = math.hypot(*sp.velocity)
        target = GotoTarget(position=Point(north=a, east=b), depth=depth, speed_m_s=speed)
        if target != self.guided.target:
            out = self.goto(target)
            if out.ok:
                self.notify(out.text, key="goal setpoint")
            else:
                notes.append(f"{sp.source}: {out.text}")
        return notes

    def _velocity_setpoint(self, sp: SetpointInput) -> list[str]:
        """A velocity over ground, in GUIDED: its course as the heading, its speed as the speed.

        The speed is limited to the vehicle's; below ``STOP_SPEED_M_S`` the propeller stops
        (the heading is kept). It holds for ``VELOCITY_TIMEOUT_S`` of simulated time: a client
        streams it (``_velocity_tick`` stops the propeller when it stops, as ArduSub). The
        velocity steers: a yaw more than ``YAW_AGREES_RAD`` off its course, or a yaw rate, is
        noted as not used (a torpedo cannot crab). Depth applies as in any setpoint.
        """
        assert sp.velocity is not None
        vn, ve = sp.velocity
        speed, course = math.hypot(vn, ve), math.atan2(ve, vn)
        notes: list[str] = []
        off_course = sp.heading is not None and abs(ssa(sp.heading - course)) > YAW_AGREES_RAD
        if off_course or (sp.yaw_rate is not None and sp.yaw_rate != 0.0):
            notes.append(f"{sp.source}: yaw ignored (the velocity steers)")
        limit = self.logic.limits.speed_max
        if speed > limit:
            notes.append(f"{sp.source}: speed {speed:.2f} m/s limited to {limit:.2f}")
            speed = limit
        if speed < STOP_SPEED_M_S:
            rest = replace(sp, velocity=None, heading=None, yaw_rate=None, speed=None)
            notes += self.logic.apply_setpoint(rest, self.measurement)
            self._end_goto(sp.source)
            self.logic.set_rpm(0.0)
            self.velocity_hold = None
            return notes
        course_sp = replace(sp, velocity=None, heading=course, heading_is_offset=False,
                            yaw_rate=None, speed=speed)  # fmt: skip
        notes += self.logic.apply_setpoint(course_sp, self.measurement)
        self._end_goto(sp.source)
        self.velocity_hold = (self.t + VELOCITY_TIMEOUT_S, speed)
        return notes

    def held_depth(self) -> float:
        """The depth (m) a new goto keeps when it is given none: the goto's, else the target's.

        The depth target in force, else the vehicle's depth now.
        """
        goal = self.guided.target
        if goal is not None:
            return goal.depth
        depth = self.targets().depth
        return float(self.s[I_Z]) if depth is None else depth

    def setpoint_depth(self, setpoint: SetpointInput) -> float | None:
        """The depth (m) a setpoint asks for, if it carries an acceptable one."""
        if setpoint.depth is None:
            return None
        depth = setpoint.depth + (float(self.s[I_Z]) if setpoint.depth_is_offset else 0.0)
        return depth if 0.0 <= depth <= self.logic.limits.depth_max else None

    def set_depth(self, depth_m: float) -> list[str]:
        """Depth target (m, positive down), GUIDED or ALT_HOLD."""
        return self.apply_setpoint(SetpointInput(source="depth target", depth=depth_m))

    def set_pitch(self, pitch_rad: float) -> list[str]:
        """Pitch target (rad, nose up +), GUIDED."""
        return self.apply_setpoint(SetpointInput(source="pitch target", pitch=pitch_rad))

    def set_yaw_rate(self, yaw_rate_rad_s: float) -> list[str]:
        """Yaw-rate target (rad/s, body, + to starboard), GUIDED."""
        return self.apply_setpoint(SetpointInput(source="yaw-rate target", yaw_rate=yaw_rate_rad_s))

    def set_actuators(self, delta_s: float, delta_r: float, rpm: float) -> Outcome:
        """MANUAL: stern plane, rudder (rad, Prestero's signs) and propeller (rpm), clamped.

        The command of a controller that replaces the autopilot (a learned policy); it holds
        until the next one or a pilot input. The pilot's channels are handed to the modes
        first, so a pending stick hand-over does not overwrite it at the next 10 Hz check.
        """
        self.pilot_changed()
        return self.logic.set_actuators(delta_s, delta_r, rpm)

    # ----------------------------------------------------------------- the pilot
    def manual(self, stick: ManualInput) -> list[str]:
        """A joystick (MANUAL_CONTROL): gain-scaled channel overrides, then its buttons' requests.

        Returns the reasons for ignored inputs (each also a notice).
        """
        requests = self.pilot.manual(stick, t=self.t, settings=self.settings.pilot,
                                     armed=self.logic.armed)  # fmt: skip
        for req in requests:
            self._button(req)
        return self.pilot_changed()

    def report_leak(self) -> None:
        """A leak detector says it is wet now (FS_LEAK_ENABLE acts at the next 10 Hz check).

        A report holds 3 s; a detector that stays wet reports again, as ArduSub's do (a
        companion's SYS_STATUS with its water sensor enabled and unhealthy).
        """
        self.leak.report(self.t)

    def set_hull_leak(self, wet: bool) -> None:
        """The vehicle's own leak detector wet (a leak injected: SIM_LEAK 1) or dry again.

        Wet, it reports at every 10 Hz check (as ``report_leak``) until dry; the failsafe then
        clears 3 s after its last report. The water stays in through a reboot.
        """
        self.hull_leak = wet

    def rc_override(self, channels: Sequence[int | None]) -> list[str]:
        """RC_CHANNELS_OVERRIDE: per channel (1 first) a PWM (us), 0 to release, None to leave."""
        self.pilot.override(channels, t=self.t)
        return self.pilot_changed()

    def _button(self, req: ButtonRequest) -> None:
        if req.request is Request.MODE:
            out = self.set_mode(req.mode)
        elif req.request is Request.ARM_TOGGLE:
            out = self.arm(not self.logic.armed)
        else:
            out = self.arm(req.request is Request.ARM)
        if not out.ok:
            self.notify(out.text, Severity.WARNING)

    # ----------------------------------------------------------------- guided goto
    def goto(self, target: GotoTarget) -> Outcome:
        """GUIDED: fly to a point at a depth by LOS guidance, then loiter on a circle there."""
        if not self.logic.in_guided:
            return Outcome(False, f"Goto refused in {self.logic.mode.name}: GUIDED only")
        lim = self.logic.limits
        p = target.position
        if (
            not (math.isfinite(p.north) and math.isfinite(p.east))
            or math.hypot(p.north, p.east) > MAX_HOME_MOVE_M
        ):
            return Outcome(False, f"Goto refused: more than {MAX_HOME_MOVE_M / 1000:g} km away")
        if not 0.0 <= target.depth <= lim.depth_max:
            why = f"depth {target.depth:.1f} m outside 0..{lim.depth_max:g}"
            return Outcome(False, f"Goto refused: {why}")
        speed = target.speed_m_s or self.targets().speed or self.settings.cruise_speed_m_s
        if not 0.0 < speed <= lim.speed_max:
            why = f"speed {speed:.2f} m/s outside 0..{lim.speed_max:.2f}"
            return Outcome(False, f"Goto refused: {why}")
        self.velocity_hold = None  # the goto holds its own speed
        self.guided.start(target, self.measurement, self.t, speed_m_s=speed)
        here = f"{target.depth:.1f} m"
        return Outcome(True, f"Going to {p.north:.1f} m N, {p.east:.1f} m E at {here}")

    def _end_goto(self, why: str) -> None:
        if self.guided.is_active:
            self.guided.stop()
            self.notify(f"Guided goto ended: {why}")

    # ----------------------------------------------------------------- other commands
    def surface(self) -> Outcome:
        """Controlled ascent (NAV_LAND): SURFACE mode."""
        return self.set_mode(Mode.SURFACE)

    def terminate(self) -> Outcome:
        """Flight termination: disarm at once."""
        self.arm(False)
        self.notify("Flight termination: disarmed", Severity.CRITICAL)
        return Outcome(True, "Terminated")

    def motor_test(self, motor: int, rpm: float) -> Outcome:
        """DO_MOTOR_TEST: run a motor (1 = the propeller) at rpm; ends 0.5 s after the last one.

        As ArduSub: the vehicle must be armed, the test overrides the autopilot (fins neutral)
        and, when the commands stop, ends with "Motor test timed out!" and a disarm.
        """
        if motor != PROPELLER_MOTOR:
            return Outcome(False, f"Motor test: no motor {motor}; motor 1 is the propeller")
        if not self.logic.armed:
            return Outcome(False, "Arm motors before testing motors.")
        if not abs(rpm) <= self.logic.limits.rpm_max:
            return Outcome(False, f"Motor test: {rpm:.0f} rpm beyond the limit")
        self.motor_testing = (rpm, self.t)
        return Outcome(True, f"Motor test: propeller at {rpm:.0f} rpm")

    def set_battery_charge(self, soc: float) -> Outcome:
        """Put the pack at a state of charge (0..1), at rest; its failsafe restarts."""
        if not (math.isfinite(soc) and 0.0 <= soc <= 1.0):
            return Outcome(False, f"Battery charge {soc} outside 0..1")
        if not self.energy.has_battery:
            return Outcome(False, "No battery: the vehicle file has no [battery] section")
        self.energy.set_charge(soc)
        self.set_failsafe("battery", active=False)
        return Outcome(True, f"Battery at {soc:.0%}")

    def reset_pilot_gain(self) -> float:
        """Put the pilot gain back at its boot value (JS_GAIN_DEFAULT); returns it (0..1)."""
        self.pilot.joystick.gain = boot_gain(self.settings.pilot.gains)
        return self.pilot.joystick.gain

    def set_gains(self, gains: ap.Gains) -> None:
        """Use new gains from the next step on (the fin limit stays the vehicle's)."""
        self.gains = gains.replace(fin_max=self.model.params.fin_max)
        self.logic.limits = self.limits()

    def set_settings(self, settings: Settings) -> None:
        """Use new vehicle settings (cruise speed, failsafes, pilot input) from the next step on."""
        if settings.pilot.gains != self.settings.pilot.gains:
            self.pilot.joystick.gain = boot_gain(settings.pilot.gains)  # at once, not at boot
        self.settings = settings
        self.auto.configure(settings)
        self._apply_pilot_rates()

    # ----------------------------------------------------------------- missions and home
    def set_mission(self, items: Sequence[mx.MissionItem]) -> None:
        """The stored mission (SI items, seq 1..n; home is item 0); an empty one clears it.

        A whole upload or a partial write. As ArduSub: the current item stays where it is; a
        running AUTO flies the item it flies on as it was loaded, then the new mission from
        the next item (``sitl.vehicle.auto``).
        """
        self.mission.replace_items(items)
        self._draw_mission()

    @property
    def mission_running(self) -> bool:
        """AUTO runs the mission and it is not finished (ArduSub's MISSION_RUNNING)."""
        return self.auto.is_active and not self.mission.is_complete

    def _draw_mission(self) -> None:
        """The planned path of the mission now, in the recording (i20)."""
        path = mission_path(self.mission.items)
        self.recorder.mission(self.t, path.points_ned, path.labels)

    def set_fence(self, zones: Sequence[Zone]) -> None:
        """A new uploaded fence (inclusion and exclusion zones, NED); empty clears it."""
        self.fence.zones = tuple(zones)
        self.draw_fence(self._fence_circle)  # the zones in the recording's 3D view

    def enable_fence(self, on: bool, fences: int = ALL_FENCES) -> Outcome:
        """MAV_CMD_DO_FENCE_ENABLE: switch fences (FENCE_TYPE bits) on or off, not persisted."""
        changed = self.fence.enable(self.settings.fence, on, fences)
        if changed:
            self.notify(f"{fence_names(changed)} {'enabled' if on else 'disabled'}")
        return Outcome(True, "Fence enabled" if on else "Fence disabled")

    def start_mission(self) -> Outcome:
        """MISSION_START: needs arming; switches to AUTO (a completed mission restarts)."""
        if not self.logic.armed:
            return Outcome(False, "MISSION_START: arm first")
        if self.logic.mode is Mode.AUTO:
            if self.mission.is_complete:
                self.mission.request_current(1)
            return Outcome(True, "Mission running")
        return self.set_mode(Mode.AUTO)

    def set_mission_current(self, seq: int) -> Outcome:
        """Make ``seq`` the current item (in AUTO the vehicle goes there at once)."""
        out = self.mission.request_current(seq)
        if out.ok:
            self._emit(MissionCurrent(t=self.t, seq=self.mission.current_seq))
        return out
