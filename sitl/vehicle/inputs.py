"""Typed, SI inputs decoded from the wire: what the vehicle's mode logic consumes.

The MAVLink boundary (``sitl.mavlink.decode``) turns setpoint messages into these values; every unit
and sign conversion happens there, so nothing below this line knows about degrees, mm or
type masks. ``None`` means "this message did not set the field".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: How a setpoint's horizontal goal is measured: north/east from the NED origin, north/east
#: from the vehicle, or forward/right from the vehicle (its heading).
GoalFrame = Literal["ned", "offset", "body"]


@dataclass(frozen=True, slots=True, kw_only=True)
class SetpointInput:
    """One decoded setpoint message (SET_POSITION_TARGET_* / SET_ATTITUDE_TARGET).

    Attributes:
        source: Message name, for notes and STATUSTEXTs.
        depth: Depth target (m, positive down), or an offset to add when depth_is_offset.
        depth_is_offset: Whether depth is relative to the current depth (offset frames).
        heading: Heading target (rad, NED) or offset when heading_is_offset.
        heading_is_offset: Whether heading is relative to the current heading.
        yaw_rate: Body yaw-rate target (rad/s); with a heading it limits the turn rate.
        pitch: Pitch target (rad, nose up positive).
        speed: Surge-speed target (m/s, body).
        goal: A point to go to (m; a guided goto there, GUIDED only), measured as
            ``goal_frame`` says: (north, east) from the NED origin ("ned") or from the vehicle
            ("offset"), or (forward, right) from the vehicle ("body").
        goal_frame: How ``goal`` is measured.
        velocity: A course and speed as a velocity over ground, (north, east) m/s: the
            heading and speed to hold (GUIDED only; it times out, as ArduSub's), or with a
            goal the goto's speed.
        ignored: Human-readable reasons for fields that were present but not used.
    """

    source: str
    depth: float | None = None
    depth_is_offset: bool = False
    heading: float | None = None
    heading_is_offset: bool = False
    yaw_rate: float | None = None
    pitch: float | None = None
    speed: float | None = None
    goal: tuple[float, float] | None = None
    goal_frame: GoalFrame = "ned"
    velocity: tuple[float, float] | None = None
    ignored: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class ManualInput:
    """A joystick (MANUAL_CONTROL): axes normalised to [-1, 1] and the buttons pressed.

    ArduSub scales the axes by the pilot gain into RC channel overrides
    (``sitl.vehicle.joystick``); the modes read those channels as ``PilotAxes``.

    Attributes:
        forward: x axis, + forward (thruster).
        vertical: z axis re-centred, + up (ArduSub throttle 500 = neutral).
        yaw: r axis, + turn to starboard (clockwise seen from above).
        lateral: y axis, + right (a torpedo cannot strafe: ignored by the modes).
        pitch: s axis (MANUAL_CONTROL extension), + nose up; not scaled by the gain.
        roll: t axis (extension), + right wing down; no roll control here.
        buttons: Bit i set = button i pressed (buttons | buttons2 << 16, 32 buttons).
    """

    forward: float
    vertical: float
    yaw: float
    lateral: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0
    buttons: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class PilotAxes:
    """The pilot's channels as the modes read them (RC channels via RCMAP), each in [-1, 1].

    Attributes:
        forward: + ahead (propeller). vertical: throttle, + up. yaw: + to starboard.
        pitch: + nose up. roll: + right. lateral: + right (no actuator on a torpedo).
    """

    forward: float = 0.0
    vertical: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0
    lateral: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class TurnRequest:
    """A heading change (MAV_CMD_CONDITION_YAW or a yaw+yaw_rate setpoint).

    Attributes:
        heading: Target heading (rad, NED, absolute).
        rate: Turn rate (rad/s, > 0), or 0 for the autopilot's own heading reference.
        direction: +1 clockwise, -1 counter-clockwise, 0 the short way.
    """

    heading: float
    rate: float = 0.0
    direction: int = 0


@dataclass(frozen=True, slots=True)
class Outcome:
    """Result of applying an input: accepted or not, and why (for ACK STATUSTEXTs)."""

    ok: bool
    text: str = ""
