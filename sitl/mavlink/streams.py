"""Per-link telemetry scheduling in simulated time, with ArduSub's default stream rates.

Intervals are whole physics steps, so a 10 Hz stream at 100 Hz physics is exactly every 10th
step whatever the speed-up, phase-locked to k = 0 (interval N: the steps k that are multiples
of N), so two runs sample the same simulated instants. REQUEST_DATA_STREAM sets a group's
rate; SET_MESSAGE_INTERVAL sets one message's rate and is *sticky*: later group requests
(MAVProxy re-sends ALL@4 Hz every 15 s) do not override it, only another
SET_MESSAGE_INTERVAL (0 = back to the group rate).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from sitl.vehicle.ticks import next_tick

#: MAV_DATA_STREAM id -> (ArduSub default rate Hz, message ids in the group).
GROUPS: Mapping[int, tuple[float, tuple[int, ...]]] = {
    # RAW_SENSORS: RAW_IMU, SCALED_IMU2, SCALED_PRESSURE, SCALED_PRESSURE2 (depth sensor)
    1: (2.0, (27, 116, 29, 137)),
    # EXTENDED_STATUS: SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT, NAV_CONTROLLER_OUTPUT,
    # POSITION_TARGET_LOCAL_NED, ATTITUDE_TARGET, POSITION_TARGET_GLOBAL_INT, NAMED_VALUE_FLOAT,
    # FENCE_STATUS (while a fence is on, as ArduPilot)
    2: (2.0, (1, 24, 42, 62, 85, 83, 87, 251, 162)),
    3: (2.0, (36, 65)),  # RC_CHANNELS: SERVO_OUTPUT_RAW, RC_CHANNELS
    4: (0.0, ()),  # RAW_CONTROLLER
    6: (3.0, (33, 32)),  # POSITION: GLOBAL_POSITION_INT, LOCAL_POSITION_NED
    10: (10.0, (30, 164, 178)),  # EXTRA1: ATTITUDE, SIMSTATE (the truth, SITL only), AHRS2
    11: (10.0, (74,)),  # EXTRA2: VFR_HUD
    # EXTRA3: SYSTEM_TIME, EKF_STATUS_REPORT, RPM, BATTERY_STATUS, DISTANCE_SENSOR (as
    # ArduSub; DISTANCE_SENSOR only in an ocean with bottom lock)
    12: (3.0, (2, 193, 226, 147, 132)),
}
#: Messages outside the groups with a default rate (Hz): HEARTBEAT.
UNGROUPED_DEFAULTS: Mapping[int, float] = {0: 1.0}
MAV_DATA_STREAM_ALL = 0
OFF = -1  # sticky "disabled"


def _steps(rate_hz: float, dt: float) -> int:
    """Interval in whole steps for a rate (0 = off); at most one message per step."""
    if rate_hz <= 0.0:
        return 0
    return max(1, round(1.0 / (rate_hz * dt)))


class StreamTable:
    """Which message is due at which step, for one link."""

    def __init__(
        self, dt: float, *, available: Iterable[int], rates: Mapping[int, float] | None = None
    ) -> None:
        self.dt = dt
        self.available = frozenset(available)
        self._group_of = {m: g for g, (_, ids) in GROUPS.items() for m in ids}
        self._group_hz = {g: hz for g, (hz, _) in GROUPS.items()}
        self._group_hz.update(rates or {})
        self._override: dict[int, int] = {}  # msgid -> interval steps, or OFF
        self._interval: dict[int, int] = {}
        #: Cohorts: [next due step, interval, message ids] of messages due together (``due``).
        self._cohorts: list[list[Any]] = []
        self._next_any = 0
        self._now = 0
        #: Counts the rebuilds: what is worked out from the cohorts may be kept until it moves.
        self.version = 0
        self._rebuild()

    def _base_interval(self, msgid: int) -> int:
        if msgid in self._override:
            return max(self._override[msgid], 0)
        group = self._group_of.get(msgid)
        if group is not None:
            return _steps(self._group_hz[group], self.dt)
        return _steps(UNGROUPED_DEFAULTS.get(msgid, 0.0), self.dt)

    def _next_steps(self) -> dict[int, int]:
        """Each scheduled message's next due step."""
        return {m: c[0] for c in self._cohorts for m in c[2]}

    def _rebuild(self, old: dict[int, int] | None = None) -> None:
        """Intervals from the rates, and the cohorts of messages due together.

        A message keeps its next due step (``old``); a new one starts at the next multiple of
        its interval. Messages of one interval due at the same step form one cohort, so
        ``due`` looks at a handful of cohorts, not at every message.
        """
        ids = (set(self._group_of) | set(UNGROUPED_DEFAULTS) | set(self._override)) & self.available
        self._interval = {m: i for m in ids if (i := self._base_interval(m)) > 0}
        now = self._now
        old = self._next_steps() if old is None else old
        cohorts: dict[tuple[int, int], list[int]] = {}
        for m, i in self._interval.items():
            cohorts.setdefault((old.get(m, next_tick(now, i)), i), []).append(m)
        self._cohorts = [[when, i, ids] for (when, i), ids in cohorts.items()]
        self._next_any = min((c[0] for c in self._cohorts), default=1 << 62)
        self.version += 1

    def request_data_stream(self, stream_id: int, rate_hz: float, *, start: bool) -> None:
        """REQUEST_DATA_STREAM: set one group's (or all groups') rate; sticky overrides stay."""
        groups = list(GROUPS) if stream_id == MAV_DATA_STREAM_ALL else [stream_id]
        for g in groups:
            if g in self._group_hz:
                self._group_hz[g] = rate_hz if start else 0.0
        self._rebuild()

    def set_interval(self, msgid: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL: -1 off, 0 default (group rate), else microseconds.

        Returns:
            False if this link cannot send that message.
        """
        if msgid not in self.available:
            return False
        if interval_us == 0:
            self._override.pop(msgid, None)
        elif interval_us < 0:
            self._override[msgid] = OFF
        else:
            self._override[msgid] = max(1, round(interval_us * 1e-6 / self.dt))
        old = self._next_steps()
        old.pop(msgid, None)
        self._rebuild(old)
        return True

    def interval_us(self, msgid: int) -> int:
        """GET_MESSAGE_INTERVAL answer: -1 off (or unknown), else the interval (us)."""
        steps = self._interval.get(msgid, 0) if msgid in self.available else 0
        return round(steps * self.dt * 1e6) if steps else -1

    @property
    def next_due(self) -> int:
        """The next step with a message due (a block of steps encodes it there and runs on)."""
        return self._next_any

    def due(self, step: int) -> list[int]:
        """Message ids due at this step (and reschedule them); cheap when none is due."""
        self._now = step
        if step < self._next_any:
            return []
        out: list[int] = []
        for c in self._cohorts:
            if c[0] <= step:
                out += c[2]
                iv = c[1]
                c[0] = (step // iv + 1) * iv  # phase-locked to k = 0: same steps every run
        self._next_any = min(c[0] for c in self._cohorts)
        return out

    @property
    def cohorts(self) -> list[tuple[int, list[int]]]:
        """The messages due together: (interval in steps, ids) each (``due``)."""
        return [(c[1], c[2]) for c in self._cohorts]

    def next_step(self, msgid: int) -> int:
        """The next step a message is due at (a very large number if it is not scheduled)."""
        for c in self._cohorts:
            if msgid in c[2]:
                return int(c[0])
        return 1 << 62

    def locked_after(self, step: int) -> list[tuple[int, list[int]]] | None:
        """The cohorts as (interval, ids) if each is due at its interval's multiples.

        From ``step`` on: each is next due at the first multiple of its interval after
        ``step`` (none overdue, off its phase or waiting out a longer interval's end); else
        None. Then ``due(j)`` for j > ``step`` gives the ids of the cohorts whose interval
        divides j, with no call in between (a block of steps may frame them all at its end).
        """
        cohorts = self._cohorts
        for c in cohorts:
            iv = c[1]
            if c[0] != (step // iv + 1) * iv:
                return None
        return [(c[1], c[2]) for c in cohorts]

    def skip_to(self, step: int) -> None:
        """What ``due(j)`` for every j before ``step`` leaves, their ids taken elsewhere."""
        self._now = step - 1
        if step <= self._next_any:
            return
        for c in self._cohorts:
            if c[0] < step:
                iv = c[1]
                c[0] = ((step - 1) // iv + 1) * iv
        self._next_any = min(c[0] for c in self._cohorts)
