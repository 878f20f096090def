"""ArduSub's failsafe decisions, pure: the GCS link, the battery, the pilot's input.

* GCS (FS_GCS_ENABLE / FS_GCS_TIMEOUT): armed only after a HEARTBEAT from the ground station
  has been seen; acts only while armed. The caller measures the time since that heartbeat
  (wall time by default, so that a speed-up does not trip it; simulated time when the
  settings say so) and applies the decision. Actions (ArduSub numbering): 1 warn, 2 disarm,
  3 depth hold (ALT_HOLD), 4 surface (SURFACE).
* Battery (BATT_*): AP_BattMonitor's low / critical levels by voltage (held BATT_LOW_TIMER
  seconds) or remaining capacity, each with its action (BATT_FS_LOW_ACT, BATT_FS_CRT_ACT:
  0 none, 1 warn, 2 disarm, 3 surface) ranked as ArduSub ranks them.
* Pilot input (FS_PILOT_INPUT / FS_PILOT_TIMEOUT): 0 disabled, 1 warn, 2 disarm.
* Leak (FS_LEAK_ENABLE): a leak detector's report holds ``LEAK_HOLD_S``; while it does,
  "Leak Detected" (CRITICAL) every ``LEAK_WARN_EVERY_S``, and, armed, the failsafe is in force
  and 2 surfaces once (ArduSub's ``failsafe_leak_check``); 0 ignores it, 1 only warns.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

from autopilot.jit import jitable


class GcsAction(enum.IntEnum):
    """What the vehicle does when the ground station's heartbeat is lost (FS_GCS_ENABLE)."""

    DISABLED = 0
    WARN = 1
    DISARM = 2
    DEPTH_HOLD = 3
    SURFACE = 4


#: How each action reads in the STATUSTEXT (ArduSub's words where it has them).
ACTION_TEXT = {
    GcsAction.DISABLED: "disabled", GcsAction.WARN: "warn only", GcsAction.DISARM: "disarm",
    GcsAction.DEPTH_HOLD: "depth hold", GcsAction.SURFACE: "surface",
}  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class GcsFailsafe:
    """The GCS failsafe's settings (FS_GCS_ENABLE, FS_GCS_TIMEOUT, FS_GCS_SIMTIME).

    Attributes:
        action: What to do on loss.
        timeout_s: Heartbeat silence that counts as lost (s).
        sim_clock: Measure the silence in simulated time instead of wall time.
    """

    action: GcsAction = GcsAction.DISARM
    timeout_s: float = 5.0
    sim_clock: bool = False


class Transition(enum.Enum):
    """A change of the failsafe's state."""

    TRIGGERED = "triggered"  # heartbeat lost while armed: act and say so
    CLEARED = "cleared"  # heartbeat back: say so
    RESET = "reset"  # disabled (or no ground station yet) while in force: clear silently


def gcs_transition(
    settings: GcsFailsafe, *, silence_s: float | None, is_active: bool, is_armed: bool
) -> Transition | None:
    """Whether the GCS failsafe triggers or clears now.

    Args:
        settings: The failsafe's settings.
        silence_s: Time since the ground station's last heartbeat (s, on the clock the
            settings name), or None before the first one.
        is_active: The failsafe is in force now.
        is_armed: The vehicle is armed.

    Returns:
        The change, or None for no change.
    """
    return silence_transition(
        silence_s=silence_s, timeout_s=settings.timeout_s, is_active=is_active,
        is_enabled=settings.action is not GcsAction.DISABLED, may_trigger=is_armed,
    )  # fmt: skip


def silence_transition(
    *, silence_s: float | None, timeout_s: float, is_active: bool, is_enabled: bool,
    may_trigger: bool,
) -> Transition | None:  # fmt: skip
    """A "lost when silent for longer than the timeout" failsafe (the GCS's, the pilot's).

    Args:
        silence_s: Time since the last sign of life (s), or None before the first one.
        timeout_s: Silence that counts as lost (s).
        is_active: The failsafe is in force now.
        is_enabled: The failsafe is switched on.
        may_trigger: It may act now (armed, or in a mode that reads the input).

    Returns:
        The change, or None for no change.
    """
    if silence_s is None or not is_enabled:
        return Transition.RESET if is_active else None
    lost = silence_s > timeout_s
    if lost and not is_active and may_trigger:
        return Transition.TRIGGERED
    if not lost and is_active:
        return Transition.CLEARED
    return None


# ----------------------------------------------------------------------------- battery
class BattAction(enum.IntEnum):
    """What a battery failsafe does (BATT_FS_LOW_ACT, BATT_FS_CRT_ACT), ArduSub's numbers."""

    NONE = 0
    WARN = 1
    DISARM = 2
    SURFACE = 3


#: ArduSub's ``_failsafe_priorities``: a later failsafe acts only if its action ranks as high.
BATT_PRIORITY = (BattAction.DISARM, BattAction.SURFACE, BattAction.WARN, BattAction.NONE)
BATT_ACTION_TEXT = {
    BattAction.NONE: "none", BattAction.WARN: "warn", BattAction.DISARM: "disarm",
    BattAction.SURFACE: "surface",
}  # fmt: skip


class BattLevel(enum.IntEnum):
    """How far the pack is gone (AP_BattMonitor::Failsafe): it only ever rises."""

    NONE = 0
    LOW = 1
    CRITICAL = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryFailsafe:
    """The BATT_* thresholds and actions (0 disables a threshold).

    Attributes:
        low_volt_v: BATT_LOW_VOLT (V). crt_volt_v: BATT_CRT_VOLT (V).
        low_mah: BATT_LOW_MAH, remaining capacity (mA*h). crt_mah: BATT_CRT_MAH (mA*h).
        low_action: BATT_FS_LOW_ACT. crt_action: BATT_FS_CRT_ACT.
        low_timer_s: BATT_LOW_TIMER: a voltage below a threshold this long triggers (s).
        rest_voltage: BATT_FS_VOLTSRC = 1: judge the sag-compensated (resting) voltage.
        arm_volt_v: BATT_ARM_VOLT, arming refused below (V). arm_mah: BATT_ARM_MAH (mA*h).
    """

    low_volt_v: float = 28.0
    crt_volt_v: float = 26.4
    low_mah: float = 0.0
    crt_mah: float = 0.0
    low_action: BattAction = BattAction.SURFACE
    crt_action: BattAction = BattAction.DISARM
    low_timer_s: float = 10.0
    rest_voltage: bool = False
    arm_volt_v: float = 0.0
    arm_mah: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryWatch:
    """The monitor's memory: since when a voltage is below its threshold, the level reached.

    Attributes:
        low_since_s, crt_since_s: Simulated time the voltage fell below the threshold, or None.
        level: The highest level reached (it never falls until a reboot).
        priority: Rank (index into BATT_PRIORITY) of the strongest action taken so far.
    """

    low_since_s: float | None = None
    crt_since_s: float | None = None
    level: BattLevel = BattLevel.NONE
    priority: int = len(BATT_PRIORITY)


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryVerdict:
    """One check: the new memory, a level newly reached (or None) and the action to take."""

    watch: BatteryWatch
    reached: BattLevel | None = None
    action: BattAction = BattAction.NONE


@jitable
def battery_crossings(
    volts: float, remaining_mah: float, low_volt_v: float, crt_volt_v: float, low_mah: float,
    crt_mah: float,
) -> tuple[bool, bool, bool, bool]:  # fmt: skip
    """Which BATT_* thresholds the pack is past: (critical V, low V, critical mAh, low mAh).

    A threshold of 0 is off. ``battery_check`` and the compiled tick
    (``sitl.vehicle.energy.quiet_tick``) judge by it.
    """
    return (crt_volt_v > 0.0 and volts < crt_volt_v, low_volt_v > 0.0 and volts < low_volt_v,
            crt_mah > 0.0 and remaining_mah < crt_mah,
            low_mah > 0.0 and remaining_mah < low_mah)  # fmt: skip


def battery_check(
    fs: BatteryFailsafe, watch: BatteryWatch, *, volts: float, remaining_mah: float, t: float
) -> BatteryVerdict:
    """AP_BattMonitor's failsafe logic, for an armed vehicle (ArduPilot checks only then).

    Args:
        fs: Thresholds and actions.
        watch: The memory from the previous check.
        volts: The voltage judged (V): terminal, or resting with BATT_FS_VOLTSRC = 1.
        remaining_mah: Capacity left (mA*h).
        t: Simulated time (s).

    Returns:
        The new memory, the level newly reached and its action: a new level acts only when its
        action ranks at least as high as every action taken before (ArduSub's priorities).
    """
    crt_low_v, low_low_v, crt_mah, low_mah = battery_crossings(
        volts, remaining_mah, fs.low_volt_v, fs.crt_volt_v, fs.low_mah, fs.crt_mah
    )
    if not (crt_low_v or low_low_v or crt_mah or low_mah or watch.low_since_s is not None
            or watch.crt_since_s is not None):  # fmt: skip
        return BatteryVerdict(watch=watch)  # the common case: nothing is low, nothing changes
    crt_since = (watch.crt_since_s if watch.crt_since_s is not None else t) if crt_low_v else None
    low_since = (watch.low_since_s if watch.low_since_s is not None else t) if low_low_v else None
    level = BattLevel.NONE
    if (crt_since is not None and t - crt_since >= fs.low_timer_s) or crt_mah:
        level = BattLevel.CRITICAL
    elif (low_since is not None and t - low_since >= fs.low_timer_s) or low_mah:
        level = BattLevel.LOW
    watch = replace(watch, low_since_s=low_since, crt_since_s=crt_since)
    if level <= watch.level:
        return BatteryVerdict(watch=watch)
    action = fs.crt_action if level is BattLevel.CRITICAL else fs.low_action
    rank = BATT_PRIORITY.index(action)
    acts = rank <= watch.priority
    watch = replace(watch, level=level, priority=min(rank, watch.priority))
    return BatteryVerdict(watch=watch, reached=level, action=action if acts else BattAction.NONE)


# ----------------------------------------------------------------------------- pilot input
class PilotAction(enum.IntEnum):
    """FS_PILOT_INPUT (ArduSub's numbers): what losing the pilot's input does."""

    DISABLED = 0
    WARN = 1  # "Lost manual control", sticks to neutral (and, here, the propeller stopped)
    DISARM = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class PilotFailsafe:
    """FS_PILOT_INPUT / FS_PILOT_TIMEOUT.

    ArduSub defaults to 2 (disarm) and acts in every mode, from boot. This AUV defaults to
    1 (warn, neutral sticks, propeller stopped) and acts only in the pilot modes (MANUAL,
    STABILIZE, ALT_HOLD, SURFTRAK) once a pilot has been heard: a vehicle on a mission has no
    pilot, and a silent joystick must not disarm it. POSHOLD and CIRCLE are not pilot modes
    here: they circle on their own (a ground station's hold, NAV_LOITER_UNLIM), and stopping
    the propeller would end the circle.

    Attributes:
        action: What to do.
        timeout_s: Silence that counts as lost (s of simulated time; ArduSub's range 0.1-3).
    """

    action: PilotAction = PilotAction.WARN
    timeout_s: float = 3.0


def pilot_transition(
    fs: PilotFailsafe, *, silence_s: float | None, is_active: bool, in_pilot_mode: bool
) -> Transition | None:
    """Whether the pilot-input failsafe triggers or clears now.

    Args:
        fs: Its settings.
        silence_s: Time since the last MANUAL_CONTROL / RC_CHANNELS_OVERRIDE (s), or None
            before the first one.
        is_active: The failsafe is in force now.
        in_pilot_mode: The mode reads the pilot's sticks.
    """
    return silence_transition(
        silence_s=silence_s, timeout_s=fs.timeout_s, is_active=is_active,
        is_enabled=fs.action is not PilotAction.DISABLED, may_trigger=in_pilot_mode,
    )  # fmt: skip


# ----------------------------------------------------------------------------- leak
class LeakAction(enum.IntEnum):
    """FS_LEAK_ENABLE (ArduSub's numbers and default): what a detected leak does."""

    DISABLED = 0
    WARN = 1  # "Leak Detected", the vehicle CRITICAL while armed
    SURFACE = 2  # and SURFACE mode, once per leak, armed


#: A leak report holds this long after the last one (s): AP_LeakDetector's 3 s cool-down.
LEAK_HOLD_S = 3.0
#: "Leak Detected" is said at most this often while a leak is reported (s), as ArduSub.
LEAK_WARN_EVERY_S = 20.0


@dataclass(frozen=True, slots=True)
class LeakVerdict:
    """One leak check: say "Leak Detected" now, the failsafe in force after it, surface now."""

    warn: bool = False
    in_force: bool = False
    surface: bool = False


class LeakWatch:
    """A leak detector's reports and the leak failsafe's state.

    Attributes:
        last_report_s: When a detector last reported a leak (simulated s), None: never.
        in_force: The failsafe is in force (a leak while armed).
    """

    def __init__(self) -> None:
        self.last_report_s: float | None = None
        self.in_force = False
        self._warned_s: float | None = None

    def report(self, t: float) -> None:
        """A detector says it is wet now (simulated time ``t``)."""
        self.last_report_s = t

    def is_wet(self, t: float) -> bool:
        """Whether a leak is reported at ``t`` (the last report less than LEAK_HOLD_S ago)."""
        last = self.last_report_s
        return last is not None and t < last + LEAK_HOLD_S

    def check(self, *, t: float, action: LeakAction, armed: bool) -> LeakVerdict:
        """ArduSub's ``failsafe_leak_check`` at ``t`` (its first warning comes at once)."""
        if not self.is_wet(t) or action is LeakAction.DISABLED:
            self.in_force = False
            return LeakVerdict()
        warn = self._warned_s is None or t - self._warned_s >= LEAK_WARN_EVERY_S
        if warn:
            self._warned_s = t
        if self.in_force or not armed:
            return LeakVerdict(warn=warn, in_force=self.in_force)
        self.in_force = True
        return LeakVerdict(warn=warn, in_force=True, surface=action is LeakAction.SURFACE)
