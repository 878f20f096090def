"""Typed telemetry: the latest vehicle state decoded from MAVLink, units in the field names.

``TelemetryTracker.update(msg)`` folds one pymavlink message into the state;
``snapshot()`` returns an immutable :class:`Telemetry`. Depth follows the ArduSub convention
(home at the water surface): ``depth_m = -GLOBAL_POSITION_INT.relative_alt / 1000``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Any

_MAV_MODE_FLAG_SAFETY_ARMED = 128
_MAV_SENSOR_ROTATION_PITCH_270 = 25  # a downward rangefinder
_MAV_AUTOPILOT_INVALID = 8
_MAV_TYPE_GCS = 6
#: MISSION_CURRENT.mission_state (MAVLink's MISSION_STATE; 0, UNKNOWN, is "not reported").
MISSION_STATES = {1: "NO_MISSION", 2: "NOT_STARTED", 3: "ACTIVE", 4: "PAUSED", 5: "COMPLETE"}


class SubMode(enum.IntEnum):
    """ArduSub custom mode numbers (ArduSub/mode.h); names are what ``set_mode`` accepts."""

    STABILIZE = 0
    ACRO = 1
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    CIRCLE = 7
    SURFACE = 9
    POSHOLD = 16
    MANUAL = 19
    MOTOR_DETECT = 20
    SURFTRAK = 21


def mode_number(name: str) -> int:
    """The custom mode number of an ArduSub mode name (any case; DEPTH_HOLD is ALT_HOLD).

    Raises:
        ValueError: No such mode (the message lists the known ones).
    """
    key = name.strip().upper().replace("-", "_")
    if key == "DEPTH_HOLD":
        key = "ALT_HOLD"
    try:
        return SubMode[key].value
    except KeyError:
        known = ", ".join(m.name for m in SubMode)
        raise ValueError(f"unknown mode {name!r} (known: {known})") from None


def mode_name(custom_mode: int) -> str:
    """Return the ArduSub name of a custom mode number (``MODE(n)`` if unknown)."""
    try:
        return SubMode(custom_mode).name
    except ValueError:
        return f"MODE({custom_mode})"


def wrap_360(angle_deg: float) -> float:
    """Wrap an angle to [0, 360) degrees."""
    return angle_deg % 360.0


#: Some of ``Telemetry``'s fields by name (the rest at their defaults).
Fields = dict[str, Any]


@dataclass(frozen=True, slots=True, kw_only=True)
class Telemetry:
    """The latest state reported by the vehicle (None: not reported yet).

    Angles in degrees (heading 0-360 clockwise from north, pitch nose up positive), rates in
    deg/s (body axes, FRD), depth positive down, time is the vehicle's simulated boot time.
    ``rpm`` is the propeller speed from an RPM / ESC_TELEMETRY message, else VFR_HUD throttle %
    times the vehicle's max rpm (1 % resolution, unsigned).
    ``speed_m_s`` is the speed through the water (VFR_HUD airspeed, as ArduPilot reports it;
    the 3-D GLOBAL_POSITION_INT velocity if the vehicle sends no VFR_HUD).
    ``nav_pitch_deg`` / ``nav_bearing_deg`` / ``alt_error_m`` are NAV_CONTROLLER_OUTPUT: the
    controller's pitch demand and heading target (ArduSub: the attitude controller's targets)
    and depth - target depth (m; ArduPilot's target altitude - altitude), which is how a
    vehicle that does not echo its setpoints shows that it took one; ``wp_dist_m`` its
    distance to the goto's point or the mission's waypoint (m, whole metres).
    ``target_lat_deg`` / ``target_lon_deg`` are that point as POSITION_TARGET_GLOBAL_INT
    echoes it (x/y valid: a goto or AUTO's waypoint).
    ``altitude_m`` is a downward DISTANCE_SENSOR (orientation 25, ArduSub's rangefinder; on
    remus-sitl the DVL altitude above the seafloor). ``nav_error_m`` is remus-sitl's debug
    NAMED_VALUE_FLOAT ``NavErr``: the horizontal distance between the vehicle's navigation
    estimate and the truth (m), sent in an environment with sensors.
    ``fence_breached`` / ``fence_breaches`` are FENCE_STATUS (sent while a geofence is on):
    whether a fence is breached now, and how many breaches there have been.
    ``mission_seq`` / ``mission_state`` are MISSION_CURRENT: the current item and the
    mission's state (NO_MISSION, NOT_STARTED, ACTIVE, PAUSED, COMPLETE; None from a vehicle
    that does not report it); ``mission_reached_seq`` the last MISSION_ITEM_REACHED, so a
    script waits for ``mission_state == "COMPLETE"`` or for an item reached.
    ``true_lat_deg`` / ``true_lon_deg`` / ``true_heading_deg`` are SIMSTATE, the simulator's
    ground truth (remus-sitl and ArduPilot's SITL send it at 10 Hz): where the vehicle really
    is, beside ``lat_deg`` / ``lon_deg`` / ``heading_deg``, where its navigation believes it is.
    """

    time_boot_s: float = 0.0
    armed: bool = False
    mode: str = "UNKNOWN"
    custom_mode: int = -1
    depth_m: float | None = None
    altitude_rel_m: float | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    roll_deg: float | None = None
    pitch_deg: float | None = None
    heading_deg: float | None = None
    roll_rate_deg_s: float | None = None
    pitch_rate_deg_s: float | None = None
    yaw_rate_deg_s: float | None = None
    speed_m_s: float | None = None
    ground_speed_m_s: float | None = None
    climb_m_s: float | None = None
    rpm: float | None = None
    throttle_pct: float | None = None
    depth_target_m: float | None = None
    heading_target_deg: float | None = None
    yaw_rate_target_deg_s: float | None = None
    pitch_target_deg: float | None = None
    nav_pitch_deg: float | None = None
    nav_bearing_deg: float | None = None
    alt_error_m: float | None = None
    wp_dist_m: float | None = None
    target_lat_deg: float | None = None
    target_lon_deg: float | None = None
    mission_seq: int | None = None
    mission_state: str | None = None
    mission_reached_seq: int | None = None
    last_statustext: str | None = None
    altitude_m: float | None = None
    nav_error_m: float | None = None
    fence_breached: bool | None = None
    fence_breaches: int | None = None
    true_lat_deg: float | None = None
    true_lon_deg: float | None = None
    true_heading_deg: float | None = None

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Return every field name (what wait_until accepts as keywords)."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def summary(self) -> str:
        """One line: time, mode, armed, depth, attitude, speed, rpm."""

        def num(value: float | None, fmt: str) -> str:
            return "-" if value is None else format(value, fmt)

        return (
            f"t={self.time_boot_s:.2f} s {self.mode} {'ARMED' if self.armed else 'disarmed'} "
            f"depth={num(self.depth_m, '.2f')} m heading={num(self.heading_deg, '.1f')} deg "
            f"pitch={num(self.pitch_deg, '.1f')} deg yaw_rate={num(self.yaw_rate_deg_s, '.2f')} "
            f"deg/s speed={num(self.speed_m_s, '.2f')} m/s rpm={num(self.rpm, '.0f')}"
        )


def quaternion_pitch_deg(q: Any) -> float:
    """Return the zyx-Euler pitch (deg) of a quaternion [w, x, y, z]."""
    w, x, y, z = (float(v) for v in q)
    s = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    return math.degrees(math.asin(s))


class TelemetryTracker:
    """Fold MAVLink messages from one vehicle into the latest :class:`Telemetry`."""

    def __init__(
        self, *, target_system: int, target_component: int, max_rpm: float | None = None
    ) -> None:
        self._target = (target_system, target_component)
        #: The state's fields as reported so far (``Telemetry``'s names only: ``snapshot``
        #: passes them as they are, at every message of a lock-step run).
        self._values: dict[str, Any] = {}
        #: What the handlers remember besides the state.
        self._max_rpm = max_rpm
        self._has_vfr_hud = self._has_rpm = False

    def copy(self) -> TelemetryTracker:
        """An independent tracker with the same state (a journal folds on from here)."""
        twin = TelemetryTracker(target_system=self._target[0], target_component=self._target[1])
        twin._values = dict(self._values)
        twin._max_rpm, twin._has_vfr_hud, twin._has_rpm = (
            self._max_rpm, self._has_vfr_hud, self._has_rpm,
        )  # fmt: skip
        return twin

    def folds(self, msg: Any) -> bool:
        """Whether ``update(msg)`` can change the state (it has a time or a handler)."""
        return hasattr(msg, "time_boot_ms") or hasattr(self, "_on_" + msg.get_type())

    def is_from_vehicle(self, msg: Any) -> bool:
        """Return True when ``msg`` came from the vehicle we talk to."""
        return bool((msg.get_srcSystem(), msg.get_srcComponent()) == self._target)

    def update(self, msg: Any) -> None:
        """Fold one message (already known to come from the vehicle) into the state."""
        v = self._values
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None:
            v["time_boot_s"] = boot_ms / 1000.0
        handler = getattr(self, "_on_" + msg.get_type(), None)
        if handler is not None:
            handler(msg, v)

    @property
    def has_time(self) -> bool:
        """Whether any message carrying ``time_boot_ms`` has arrived."""
        return "time_boot_s" in self._values

    @property
    def time_boot_s(self) -> float:
        """The vehicle's time since boot as the latest message carrying it said (s; 0: none)."""
        t: float = self._values.get("time_boot_s", 0.0)
        return t

    def snapshot(self) -> Telemetry:
        """Return the current state."""
        return Telemetry(**self._values)

    def fields(self) -> Fields:
        """The current state as ``Telemetry``'s fields reported so far (a copy).

        ``Telemetry(**fields)`` is ``snapshot()``; a copy costs a tenth of that.
        """
        return dict(self._values)

    @staticmethod
    def _on_HEARTBEAT(msg: Any, v: dict[str, Any]) -> None:
        v["armed"] = bool(msg.base_mode & _MAV_MODE_FLAG_SAFETY_ARMED)
        v["custom_mode"] = int(msg.custom_mode)
        v["mode"] = mode_name(int(msg.custom_mode))

    @staticmethod
    def _on_ATTITUDE(msg: Any, v: dict[str, Any]) -> None:
        v["roll_deg"] = math.degrees(msg.roll)
        v["pitch_deg"] = math.degrees(msg.pitch)
        v["heading_deg"] = wrap_360(math.degrees(msg.yaw))
        v["roll_rate_deg_s"] = math.degrees(msg.rollspeed)
        v["pitch_rate_deg_s"] = math.degrees(msg.pitchspeed)
        v["yaw_rate_deg_s"] = math.degrees(msg.yawspeed)

    def _on_GLOBAL_POSITION_INT(self, msg: Any, v: dict[str, Any]) -> None:
        v["altitude_rel_m"] = msg.relative_alt / 1000.0
        v["depth_m"] = -msg.relative_alt / 1000.0
        v["lat_deg"] = msg.lat * 1e-7
        v["lon_deg"] = msg.lon * 1e-7
        v["ground_speed_m_s"] = math.hypot(msg.vx, msg.vy) / 100.0
        if "speed_m_s" not in v or not self._has_vfr_hud:
            v["speed_m_s"] = math.sqrt(msg.vx**2 + msg.vy**2 + msg.vz**2) / 100.0
        v["climb_m_s"] = -msg.vz / 100.0

    def _on_VFR_HUD(self, msg: Any, v: dict[str, Any]) -> None:
        v["throttle_pct"] = float(msg.throttle)
        if self._max_rpm and not self._has_rpm:
            v["rpm"] = msg.throttle / 100.0 * self._max_rpm
        v["speed_m_s"] = float(msg.airspeed)
        self._has_vfr_hud = True

    def _on_RPM(self, msg: Any, v: dict[str, Any]) -> None:
        v["rpm"], self._has_rpm = float(msg.rpm1), True

    def _on_ESC_TELEMETRY_1_TO_4(self, msg: Any, v: dict[str, Any]) -> None:
        v["rpm"], self._has_rpm = float(msg.rpm[0]), True

    @staticmethod
    def _on_POSITION_TARGET_GLOBAL_INT(msg: Any, v: dict[str, Any]) -> None:
        if not msg.type_mask & 0x4:
            v["depth_target_m"] = -float(msg.alt)
        if not msg.type_mask & 0x3:  # x/y valid: a point to go to
            v["target_lat_deg"], v["target_lon_deg"] = msg.lat_int * 1e-7, msg.lon_int * 1e-7
        else:
            v["target_lat_deg"] = v["target_lon_deg"] = None

    @staticmethod
    def _on_POSITION_TARGET_LOCAL_NED(msg: Any, v: dict[str, Any]) -> None:
        if not msg.type_mask & 0x400:
            v["heading_target_deg"] = wrap_360(math.degrees(msg.yaw))
        if not msg.type_mask & 0x800:
            v["yaw_rate_target_deg_s"] = math.degrees(msg.yaw_rate)

    @staticmethod
    def _on_ATTITUDE_TARGET(msg: Any, v: dict[str, Any]) -> None:
        if not msg.type_mask & 0x80:
            v["pitch_target_deg"] = quaternion_pitch_deg(msg.q)

    @staticmethod
    def _on_NAV_CONTROLLER_OUTPUT(msg: Any, v: dict[str, Any]) -> None:
        v["nav_pitch_deg"] = float(msg.nav_pitch)
        v["nav_bearing_deg"] = wrap_360(float(msg.nav_bearing))
        v["alt_error_m"] = float(msg.alt_error)
        v["wp_dist_m"] = float(msg.wp_dist)

    @staticmethod
    def _on_MISSION_CURRENT(msg: Any, v: dict[str, Any]) -> None:
        v["mission_seq"] = int(msg.seq)
        v["mission_state"] = MISSION_STATES.get(int(getattr(msg, "mission_state", 0)))

    @staticmethod
    def _on_MISSION_ITEM_REACHED(msg: Any, v: dict[str, Any]) -> None:
        v["mission_reached_seq"] = int(msg.seq)

    @staticmethod
    def _on_DISTANCE_SENSOR(msg: Any, v: dict[str, Any]) -> None:
        if msg.orientation == _MAV_SENSOR_ROTATION_PITCH_270:
            v["altitude_m"] = msg.current_distance / 100.0

    @staticmethod
    def _on_FENCE_STATUS(msg: Any, v: dict[str, Any]) -> None:
        v["fence_breached"] = bool(msg.breach_status)
        v["fence_breaches"] = int(msg.breach_count)

    @staticmethod
    def _on_SIMSTATE(msg: Any, v: dict[str, Any]) -> None:
        v["true_lat_deg"], v["true_lon_deg"] = msg.lat * 1e-7, msg.lng * 1e-7
        v["true_heading_deg"] = wrap_360(math.degrees(msg.yaw))

    @staticmethod
    def _on_NAMED_VALUE_FLOAT(msg: Any, v: dict[str, Any]) -> None:
        if msg.name == "NavErr":
            v["nav_error_m"] = float(msg.value)

    @staticmethod
    def _on_STATUSTEXT(msg: Any, v: dict[str, Any]) -> None:
        v["last_statustext"] = str(msg.text)
