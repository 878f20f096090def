"""The vehicle's mode logic: ArduSub mode numbers, arming and composing the autopilot Setpoint.

Three independent channels feed the autopilot: the vertical plane (depth, or pitch, or the
stern plane directly), the horizontal plane (heading, or yaw rate, or the rudder directly) and
propulsion (speed, or rpm). A setpoint message changes only the channels it carries, so depth,
heading, yaw rate, pitch and speed compose. Modes (ArduSub numbers, AUV meanings):

=========  ==  ==========================================================================
MANUAL     19  boot mode; MANUAL_CONTROL drives stern plane, rudder and thruster directly
STABILIZE   0  pitch hold (level) + heading hold; sticks: pitch angle, yaw rate, thruster
ALT_HOLD    2  depth + heading hold; sticks nudge depth and yaw; accepts depth targets
GUIDED      4  external setpoints on every channel
AUTO        3  missions: ``sitl.vehicle.auto`` feeds depth/heading/speed references (refused
               when the caller names a reason, e.g. no mission loaded); during a mission's
               NAV_GUIDED_ENABLE (``nav_guided``) the external setpoints of GUIDED instead
SURFACE     9  controlled ascent: depth 0, heading held, propulsion unchanged
SURFTRAK   21  ALT_HOLD whose depth target follows the seafloor (``sitl.vehicle.surftrak``;
               refused when the caller names a reason, e.g. no bottom lock)
CIRCLE      7  depth hold; ``sitl.vehicle.guided.CircleHold`` feeds heading and speed (a
               circle abeam); the vertical stick moves the depth target
POSHOLD    16  the same, the circle about the point where the mode began
=========  ==  ==========================================================================

Pilot channels (RC channels via RCMAP, ``sitl.vehicle.rc``; MANUAL_CONTROL reaches them through
ArduSub's joystick transform and gain, ``sitl.vehicle.joystick``), each in [-1, 1]: in MANUAL,
``delta_s = -(throttle + pitch) * fin_max`` (stick up = nose up; +delta_s dives), ``delta_r =
-yaw * fin_max`` (stick right = turn to starboard; +delta_r turns to port), ``rpm = forward *
max_rpm``.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.angles import ssa
from autopilot.state import I_PSI, I_Z
from autopilot.types import PitchMode, Setpoint, SpeedMode, YawMode
from sitl.vehicle.inputs import Outcome, PilotAxes, SetpointInput, TurnRequest
from sitl.vehicle.modes import ARDUSUB_MODE_NAMES, Limits, Mode

#: Stick deflection below which an axis counts as centred (normalised).
STICK_DEADBAND = 0.05
#: Depth-target rate at full vertical stick in ALT_HOLD (m/s): PILOT_SPEED_UP/DN's default.
DEPTH_NUDGE_RATE_M_S = 0.5
#: The modes a circle flies (heading and speed from ``sitl.vehicle.guided.CircleHold``).
CIRCLE_MODES = frozenset({Mode.CIRCLE, Mode.POSHOLD})
#: The modes whose vertical stick moves the depth target.
DEPTH_STICK_MODES = frozenset({Mode.ALT_HOLD, Mode.SURFTRAK}) | CIRCLE_MODES
#: Turn rate used for a forced-direction turn when none is given (rad/s).
DEFAULT_TURN_RATE_RAD_S = math.radians(10.0)
#: Remaining turn (rad) below which a managed turn hands over to heading hold.
TURN_HANDOVER_RAD = math.radians(15.0)


class ModeLogic:
    """Mode, arming and the three setpoint channels; builds the autopilot Setpoint.

    State is passed in as the plant's 15-entry vector (layout ``autopilot.state``).
    """

    def __init__(self, limits: Limits) -> None:
        self.limits = limits
        self.mode = Mode.MANUAL
        self.armed = False
        self._pitch_mode, self._yaw_mode, self._speed_mode = (
            PitchMode.MANUAL, YawMode.MANUAL, SpeedMode.RPM,
        )  # fmt: skip
        self._depth = self._pitch = self._heading = self._yaw_rate = 0.0
        self._rpm = self._speed = self._delta_s = self._delta_r = 0.0
        self._turn: TurnRequest | None = None
        self._stick = PilotAxes()
        #: ALT_HOLD's depth-target rate at full throttle stick, up / down (m/s): PILOT_SPEED_UP/DN.
        self.climb_rate_m_s = self.descent_rate_m_s = DEPTH_NUDGE_RATE_M_S
        self._yaw_stick_active = False
        self._setpoint: Setpoint | None = None
        #: AUTO hands the vehicle to an external controller (a mission's NAV_GUIDED_ENABLE,
        #: set by ``sitl.vehicle.auto``): it takes GUIDED's setpoints (``in_guided``).
        self.nav_guided = False
        #: +1 at each change of mode: a mode left and entered again between two steps shows.
        self.changes = 0

    @property
    def in_guided(self) -> bool:
        """GUIDED, or AUTO handed to an external controller: GUIDED's setpoints apply.

        ArduSub's "GUIDED or AUTO in Auto_NavGuided" test for its guided commands.
        """
        return self.mode is Mode.GUIDED or (self.nav_guided and self.mode is Mode.AUTO)

    # ----------------------------------------------------------------- modes and arming
    def set_mode(
        self, number: int, s: np.ndarray, *, auto_refusal: str | None = None,
        surftrak_refusal: str | None = None,
    ) -> Outcome:  # fmt: skip
        """Switch to an ArduSub mode number; unknown or unsupported numbers are refused.

        Args:
            number: ArduSub mode number.
            s: Full plant state (the hold targets are captured from it).
            auto_refusal: Why AUTO cannot start now (e.g. "no mission loaded"), or None.
            surftrak_refusal: Why SURFTRAK cannot start now (e.g. no bottom lock), or None.
        """
        try:
            mode = Mode(number)
        except ValueError:
            name = ARDUSUB_MODE_NAMES.get(number)
            if name is None:
                return Outcome(False, f"Mode {number} unknown (ArduSub mode numbers)")
            return Outcome(False, f"Mode {name} ({number}) not supported by this AUV")
        if mode is Mode.AUTO and auto_refusal is not None:
            return Outcome(False, f"Mode AUTO refused: {auto_refusal}")
        if mode is Mode.SURFTRAK and surftrak_refusal is not None:
            return Outcome(False, f"Mode SURFTRAK refused: {surftrak_refusal}")
        if mode is not self.mode:
            self.changes += 1
        self.mode = mode
        self.nav_guided = False  # a mission hands over again (``sitl.vehicle.auto``)
        self._enter(mode, s)
        return Outcome(True, f"Mode {mode.name}")

    def _enter(self, mode: Mode, s: np.ndarray) -> None:
        self._turn = None
        self._stick = PilotAxes()
        depth_now = min(max(float(s[I_Z]), 0.0), self.limits.depth_max)
        if mode is Mode.MANUAL:
            self._pitch_mode, self._yaw_mode, self._speed_mode = (
                PitchMode.MANUAL, YawMode.MANUAL, SpeedMode.RPM,
            )  # fmt: skip
            self._delta_s = self._delta_r = self._rpm = 0.0
        else:
            self._hold_heading(float(s[I_PSI]))
            if mode is Mode.STABILIZE:
                self._pitch_mode, self._pitch = PitchMode.PITCH, 0.0
            else:
                self._pitch_mode = PitchMode.DEPTH
                self._depth = 0.0 if mode is Mode.SURFACE else depth_now
        self._dirty()

    def arm(self, arm: bool, s: np.ndarray) -> Outcome:
        """Arm or disarm; ArduSub allows arming in every mode."""
        if arm == self.armed:
            return Outcome(True, "Already armed" if arm else "Already disarmed")
        self.armed = arm
        if arm and self.mode is not Mode.MANUAL:
            self._enter(self.mode, s)  # re-capture the hold targets at the arming moment
        return Outcome(True, "Armed" if arm else "Disarmed")

    # ----------------------------------------------------------------- external inputs
    def apply_setpoint(self, sp: SetpointInput, s: np.ndarray) -> list[str]:
        """Apply the channels a setpoint message carries; returns reasons for ignored parts."""
        notes = [f"{sp.source}: {why}" for why in sp.ignored]
        guided = self.in_guided
        if not (guided or self.mode is Mode.ALT_HOLD):
            return [f"{sp.source} ignored in {self.mode.name} (GUIDED or ALT_HOLD only)"]
        if sp.depth is not None:
            depth = sp.depth + (float(s[I_Z]) if sp.depth_is_offset else 0.0)
            if not 0.0 <= depth <= self.limits.depth_max:
                limit = self.limits.depth_max
                notes.append(f"{sp.source}: depth {depth:.1f} m outside 0..{limit:g}")
            else:
                self._pitch_mode, self._depth = PitchMode.DEPTH, depth
        if sp.pitch is not None:
            if not guided:
                notes.append(f"{sp.source}: pitch ignored in ALT_HOLD (depth hold owns pitch)")
            elif abs(sp.pitch) > self.limits.pitch_max:
                notes.append(f"{sp.source}: pitch {math.degrees(sp.pitch):.1f} deg beyond limit")
            else:
                self._pitch_mode, self._pitch = PitchMode.PITCH, sp.pitch
        self._apply_yaw(sp, s, notes)
        if sp.speed is not None:
            if not guided:
                notes.append(f"{sp.source}: speed ignored in ALT_HOLD")
            elif not 0.0 < sp.speed <= self.limits.speed_max:
                limit = self.limits.speed_max
                notes.append(f"{sp.source}: speed {sp.speed:.2f} m/s outside 0..{limit:.2f}")
            else:
                self._speed_mode, self._speed = SpeedMode.SPEED, sp.speed
        self._dirty()
        return notes

    def _apply_yaw(self, sp: SetpointInput, s: np.ndarray, notes: list[str]) -> None:
        rate = sp.yaw_rate
        if rate is not None and abs(rate) > self.limits.yaw_rate_max:
            notes.append(f"{sp.source}: yaw rate {math.degrees(rate):.1f} deg/s beyond limit")
            return
        if sp.heading is not None:
            heading = sp.heading + (float(s[I_PSI]) if sp.heading_is_offset else 0.0)
            self.turn(TurnRequest(heading=heading, rate=abs(rate or 0.0)), s)
        elif rate is not None:
            if not self.in_guided:
                notes.append(f"{sp.source}: yaw rate ignored in ALT_HOLD")
                return
            self._turn = None
            self._yaw_mode, self._yaw_rate = YawMode.YAW_RATE, rate

    def turn(self, req: TurnRequest, s: np.ndarray) -> Outcome:
        """Start a heading change (short way, or in a forced direction / at a given rate)."""
        if self.mode is Mode.MANUAL or (self.mode is Mode.AUTO and not self.nav_guided):
            return Outcome(False, f"Heading change refused in {self.mode.name}")
        if req.rate > self.limits.yaw_rate_max:
            return Outcome(False, f"Turn rate {math.degrees(req.rate):.1f} deg/s beyond limit")
        self._turn = req if (req.rate > 0.0 or req.direction != 0) else None
        self._hold_heading(ssa(req.heading))
        if self._turn is not None:
            self._update_turn(s)
        return Outcome(True, f"Heading {math.degrees(req.heading) % 360.0:.1f} deg")

    def set_speed(self, speed: float) -> Outcome:
        """Surge-speed target (m/s) for every mode but MANUAL."""
        if not 0.0 < speed <= self.limits.speed_max:
            return Outcome(False, f"Speed {speed:.2f} m/s outside 0..{self.limits.speed_max:.2f}")
        self._speed_mode, self._speed = SpeedMode.SPEED, speed
        self._dirty()
        return Outcome(True, f"Speed {speed:.2f} m/s")

    def set_rpm(self, rpm: float) -> Outcome:
        """Direct propeller command (rpm): not in MANUAL, nor in AUTO but while ``nav_guided``."""
        if self.mode is Mode.AUTO and not self.nav_guided:
            return Outcome(False, "Rpm refused in AUTO: the mission sets the speed")
        if not abs(rpm) <= self.limits.rpm_max:
            return Outcome(False, f"Rpm {rpm:.0f} outside +-{self.limits.rpm_max:.0f}")
        self._speed_mode, self._rpm = SpeedMode.RPM, rpm
        self._dirty()
        return Outcome(True, f"Rpm {rpm:.0f}")

    def manual(self, inp: PilotAxes, s: np.ndarray) -> list[str]:
        """The pilot's channels: direct in MANUAL, nudges in STABILIZE / ALT_HOLD, else ignored.

        Throttle and pitch both ask for the vertical plane (a torpedo climbs by pitching): their
        sum, clipped, is the stern-plane demand. Returns reasons for deflected inputs that do
        nothing (roll and lateral have no actuator; every input outside the pilot modes).
        """
        lim = self.limits
        moved = [name for name, v in (("roll", inp.roll), ("lateral", inp.lateral))
                 if abs(v) > STICK_DEADBAND]  # fmt: skip
        dive = max(-1.0, min(1.0, inp.vertical + inp.pitch))
        owned: list[str] = []  # axes the mode's guidance owns (the circles)
        if self.mode is Mode.MANUAL:
            self._delta_s = -dive * lim.fin_max
            self._delta_r = -inp.yaw * lim.fin_max
            self._rpm = inp.forward * lim.rpm_max
        elif self.mode in (Mode.STABILIZE, Mode.ALT_HOLD, Mode.SURFTRAK):
            self._stick = inp
            if self.mode is Mode.STABILIZE:
                self._pitch = dive * lim.pitch_max
            elif abs(inp.pitch) > STICK_DEADBAND:
                moved.append("pitch (depth hold owns pitch)")
            self._pilot_yaw(inp, s)
            if abs(inp.forward) > STICK_DEADBAND:
                self._speed_mode, self._rpm = SpeedMode.RPM, inp.forward * lim.rpm_max
        elif self.mode in CIRCLE_MODES:
            self._stick = PilotAxes(vertical=inp.vertical)
            axes = (("forward", inp.forward), ("yaw", inp.yaw), ("pitch", inp.pitch))
            owned = [name for name, v in axes if abs(v) > STICK_DEADBAND]
        else:
            sticks = (inp.forward, inp.vertical, inp.yaw, inp.pitch, inp.roll, inp.lateral)
            if any(abs(v) > STICK_DEADBAND for v in sticks):
                return [f"Pilot input ignored in {self.mode.name}"]
            return []
        self._dirty()
        return [f"Pilot {name} input ignored (no actuator)" for name in moved] + [
            f"Pilot {name} input ignored in {self.mode.name} (the circle steers)"
            for name in owned]  # fmt: skip

    def set_actuators(self, delta_s: float, delta_r: float, rpm: float) -> Outcome:
        """MANUAL: stern plane and rudder (rad) and propeller (rpm) directly, clamped to limits.

        What a controller outside the vehicle (a learned policy) commands; MANUAL_CONTROL
        reaches the same fields through the pilot's sticks (``manual``).
        """
        if self.mode is not Mode.MANUAL:
            return Outcome(False, f"Actuator commands refused in {self.mode.name}: MANUAL only")
        values = (delta_s, delta_r, rpm)
        if not all(math.isfinite(v) for v in values):
            return Outcome(False, f"Actuator commands must be finite, got {values}")
        lim = self.limits
        self._delta_s = max(-lim.fin_max, min(lim.fin_max, delta_s))
        self._delta_r = max(-lim.fin_max, min(lim.fin_max, delta_r))
        self._rpm = max(-lim.rpm_max, min(lim.rpm_max, rpm))
        self._dirty()
        return Outcome(True, "Actuators set")

    def _pilot_yaw(self, inp: PilotAxes, s: np.ndarray) -> None:
        lim = self.limits
        if abs(inp.yaw) > STICK_DEADBAND:
            self._turn, self._yaw_stick_active = None, True
            self._yaw_mode, self._yaw_rate = YawMode.YAW_RATE, inp.yaw * lim.yaw_rate_max
        elif self._yaw_stick_active:
            self._yaw_stick_active = False
            self._hold_heading(float(s[I_PSI]))

    @property
    def is_steady(self) -> bool:
        """Whether ``setpoint`` gives the same setpoint at every step from now on.

        Until something changes it (a command, the pilot's input, guidance): no turn under
        way, no stick moving the depth target.
        """
        return self._turn is None and not self.pilot_moves_depth

    @property
    def pilot_moves_depth(self) -> bool:
        """Whether the vertical stick is moving the depth target now (ALT_HOLD, SURFTRAK)."""
        return self.mode in DEPTH_STICK_MODES and abs(self._stick.vertical) > STICK_DEADBAND

    @property
    def depth_target(self) -> float:
        """The depth target of the vertical channel (m; meaningful in the depth modes)."""
        return self._depth

    def track_depth(self, depth: float) -> None:
        """SURFTRAK: a new depth target from the seafloor tracker (m, within the limits)."""
        if depth != self._depth or self._pitch_mode is not PitchMode.DEPTH:
            self._pitch_mode, self._depth = PitchMode.DEPTH, depth
            self._dirty()

    def stop_propeller(self) -> None:
        """Propeller to 0 rpm (the pilot failsafe): the stick's last rpm is not kept."""
        if self._speed_mode is not SpeedMode.RPM or self._rpm != 0.0:
            self._speed_mode, self._rpm = SpeedMode.RPM, 0.0
            self._dirty()

    def auto_reference(self, *, heading: float, depth: float, speed: float) -> None:
        """AUTO: the mission executor's references (rad, m, m/s; speed 0 stops the propeller)."""
        depth = min(max(depth, 0.0), self.limits.depth_max)
        speed = min(max(speed, 0.0), self.limits.speed_max)
        self._turn = None
        self._pitch_mode, self._depth = PitchMode.DEPTH, depth
        self._yaw_mode, self._heading = YawMode.HEADING, ssa(heading)
        if speed > 0.0:
            self._speed_mode, self._speed = SpeedMode.SPEED, speed
        else:
            self._speed_mode, self._rpm = SpeedMode.RPM, 0.0
        self._dirty()

    # ----------------------------------------------------------------- per step
    def setpoint(self, s: np.ndarray, dt: float) -> Setpoint:
        """The autopilot Setpoint for this step (rebuilt only when something changed)."""
        if self._turn is not None:
            self._update_turn(s)
        up = self._stick.vertical
        if self.mode in DEPTH_STICK_MODES and abs(up) > STICK_DEADBAND:
            rate = self.climb_rate_m_s if up > 0.0 else self.descent_rate_m_s
            d = self._depth - up * rate * dt
            self._depth = min(max(d, 0.0), self.limits.depth_max)
            self._dirty()
        return self.current_setpoint()

    def current_setpoint(self) -> Setpoint:
        """The setpoint as accepted so far, without advancing turns or stick nudges.

        What a requested target echo reports between steps (e.g. while paused), so a client
        that sends a setpoint and asks for its echo sees it at once.
        """
        if self._setpoint is None:
            self._setpoint = Setpoint(
                pitch_mode=self._pitch_mode, yaw_mode=self._yaw_mode,
                speed_mode=self._speed_mode, depth=self._depth, pitch=self._pitch,
                heading=self._heading, yaw_rate=self._yaw_rate, rpm=self._rpm,
                speed=self._speed, delta_s=self._delta_s, delta_r=self._delta_r,
            )  # fmt: skip
        return self._setpoint

    def _update_turn(self, s: np.ndarray) -> None:
        turn = self._turn
        assert turn is not None
        err = ssa(turn.heading - float(s[I_PSI]))
        if turn.direction != 0 and err * turn.direction < 0.0:
            err += turn.direction * 2.0 * math.pi  # the long way round, as commanded
        rate = turn.rate or DEFAULT_TURN_RATE_RAD_S
        if abs(err) > max(TURN_HANDOVER_RAD, rate * 1.0):
            if self._yaw_mode is not YawMode.YAW_RATE or self._yaw_rate != math.copysign(rate, err):
                self._yaw_mode, self._yaw_rate = YawMode.YAW_RATE, math.copysign(rate, err)
                self._dirty()
        else:
            self._turn = None
            self._hold_heading(turn.heading)

    def _hold_heading(self, heading: float) -> None:
        self._yaw_mode, self._heading = YawMode.HEADING, ssa(heading)
        self._dirty()

    def _dirty(self) -> None:
        self._setpoint = None

    @property
    def pitch_setpoint(self) -> float | None:
        """The accepted pitch setpoint (rad) while the vertical channel holds a pitch, else None.

        GUIDED SET_ATTITUDE_TARGET and STABILIZE's pitch hold; None in depth modes and MANUAL.
        """
        return self._pitch if self._pitch_mode is PitchMode.PITCH else None
