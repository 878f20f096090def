"""The vehicle's energy: its pack discharged in simulated time, the BATT_* failsafe, arming checks.

``Energy.tick`` runs every ``BATTERY_PERIOD_S`` of simulated time (10 Hz, as ArduPilot's
battery monitor; phase-locked to k = 0, so runs are deterministic). It integrates the pack
(``sitl.vehicle.battery``) at the power the vehicle draws now and, while armed (ArduPilot
checks only then), runs the failsafe (``sitl.vehicle.failsafe.battery_check``). It reports
what happened as notices in ArduPilot's words and returns the action the vehicle must take
(surface, disarm), which the caller applies:

* "Battery 1 is low 27.95V used 29880 mAh" (or "critical"), WARNING, when a level is reached.
* An empty pack delivers nothing: "Battery 1 is empty: disarmed" (CRITICAL), and arming is
  refused until it is recharged (``set_charge``).

Arming checks (ArduPilot's pre-arm texts): a pack in failsafe, below BATT_ARM_VOLT or with
less than BATT_ARM_MAH left refuses arming. A vehicle file without ``[battery]`` has no pack
(ArduPilot's BATT_MONITOR = 0): nothing is integrated and nothing refuses.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from autopilot.jit import jitable
from sitl.vehicle.battery import (
    BatteryParams,
    BatteryState,
    discharge,
    discharge_values,
    full,
    ocv_at,
    propulsion_power,
    soc_of,
)
from sitl.vehicle.events import Event, Notice, Severity
from sitl.vehicle.failsafe import (
    BattAction,
    BatteryFailsafe,
    BatteryWatch,
    BattLevel,
    battery_check,
    battery_crossings,
)

#: The battery monitor's period (s of simulated time).
BATTERY_PERIOD_S = 0.1

#: A tick in compiled code (``quiet_tick``; ``Energy.pack_tick`` fills it, ``take_tick``
#: reads it back): one float64 array. Whether there is a pack, whether the failsafe judges
#: it (armed), BATT_FS_VOLTSRC; the pack's figures and the period; the thresholds; the pack's
#: state; the open-circuit curve (``Q_POINTS`` state-of-charge points, then their voltages).
Q_BATTERY, Q_CHECK, Q_REST = 0, 1, 2
Q_HOTEL, Q_EFFICIENCY, Q_CAPACITY, Q_RESISTANCE, Q_DT = 3, 4, 5, 6, 7
Q_LOW_V, Q_CRT_V, Q_LOW_MAH, Q_CRT_MAH = 8, 9, 10, 11
Q_USED_AH, Q_USED_WH, Q_VOLTS, Q_CURRENT, Q_POWER, Q_FILTERED = 12, 13, 14, 15, 16, 17
Q_POINTS, Q_CURVE = 18, 19
#: Most points of an open-circuit curve a tick array holds.
MAX_POINTS = 64
#: After the curve, the log of the ticks a block of steps ran (``log_tick``), ``LOG_ROWS``
#: rows of ``LOG_WIDTH``: the tick's step, then the pack's state it left (``L_*``).
Q_LOG = Q_CURVE + 2 * MAX_POINTS
L_K, L_USED_AH, L_USED_WH, L_VOLTS, L_CURRENT, L_FILTERED = range(6)
LOG_WIDTH = 6
LOG_ROWS = 64
N_TICK = Q_LOG + LOG_ROWS * LOG_WIDTH


def tick_array() -> np.ndarray:
    """An empty tick array (no pack)."""
    return np.zeros(N_TICK)


@jitable
def quiet_tick(q: Any, thrust_n: float, speed_m_s: float) -> bool:
    """``Energy.tick`` in compiled code where it would change nothing but the pack; True if so.

    The pack of ``q`` (``Q_*``) draws the period's power (as ``Energy.tick``: the same
    arithmetic, ``discharge_values``); the new state is kept only when nothing else follows:
    the pack not empty and, armed, no failsafe threshold crossed (``battery_check``'s
    common case). False leaves ``q`` as it was: the caller runs ``Energy.tick`` itself.
    """
    if q[Q_BATTERY] == 0.0:
        return True  # no pack: nothing is integrated
    power = q[Q_HOTEL] + propulsion_power(thrust_n, speed_m_s, q[Q_EFFICIENCY])
    n = int(q[Q_POINTS])
    xs, ys = q[Q_CURVE : Q_CURVE + n], q[Q_CURVE + n : Q_CURVE + 2 * n]
    capacity = q[Q_CAPACITY]
    used_ah, used_wh, volts, current, power_w, filtered = discharge_values(
        q[Q_USED_AH], q[Q_USED_WH], q[Q_FILTERED], power, q[Q_DT], capacity, q[Q_RESISTANCE],
        xs, ys,
    )  # fmt: skip
    if used_ah >= capacity:
        return False  # empty now: its notice and the disarm
    if q[Q_CHECK] != 0.0:
        judged = ocv_at(soc_of(used_ah, capacity), xs, ys) if q[Q_REST] != 0.0 else volts
        crt_v, low_v, crt_mah, low_mah = battery_crossings(
            judged, (capacity - used_ah) * 1000.0, q[Q_LOW_V], q[Q_CRT_V], q[Q_LOW_MAH],
            q[Q_CRT_MAH],
        )  # fmt: skip
        if crt_v or low_v or crt_mah or low_mah:
            return False  # a threshold crossed: the failsafe's timers or its level
    q[Q_USED_AH], q[Q_USED_WH], q[Q_VOLTS] = used_ah, used_wh, volts
    q[Q_CURRENT], q[Q_POWER], q[Q_FILTERED] = current, power_w, filtered
    return True


@jitable
def log_tick(q: Any, i: int, k: int) -> None:
    """Row i of ``q``'s tick log: the step k of a tick just run, and the pack's state now.

    Rows from ``LOG_ROWS`` on are not kept (a reader of the log checks the count).
    """
    if i >= LOG_ROWS:
        return
    r = Q_LOG + i * LOG_WIDTH
    q[r + L_K], q[r + L_USED_AH], q[r + L_USED_WH] = k, q[Q_USED_AH], q[Q_USED_WH]
    q[r + L_VOLTS], q[r + L_CURRENT], q[r + L_FILTERED] = q[Q_VOLTS], q[Q_CURRENT], q[Q_FILTERED]


class Energy:
    """One vehicle's pack (or none), its discharge and its failsafe memory."""

    def __init__(self, params: BatteryParams | None, *, emit: Callable[[Event], None]) -> None:
        self.params = params
        self._emit = emit
        self._state = full(params) if params is not None else BatteryState()
        #: The tick array holding the state (``pack_tick``, ``take_tick``), or None.
        self._in: np.ndarray | None = None
        #: The tick array holding a state newer than ``_state`` (read on ``state``), or None.
        self._newer: np.ndarray | None = None
        #: What the static part of a tick array was last packed for: (array, pack, failsafe,
        #: armed, period).
        self._packed: tuple[Any, ...] = ()
        self.watch = BatteryWatch()
        self.is_empty = False

    @property
    def state(self) -> BatteryState:
        """The pack now (its last tick's, in Python or in a block of steps)."""
        q = self._newer
        if q is not None:
            self._newer = None
            self._state = BatteryState(
                used_ah=float(q[Q_USED_AH]), used_wh=float(q[Q_USED_WH]),
                voltage_v=float(q[Q_VOLTS]), current_a=float(q[Q_CURRENT]),
                power_w=float(q[Q_POWER]), current_filtered_a=float(q[Q_FILTERED]),
            )  # fmt: skip
        return self._state

    @state.setter
    def state(self, value: BatteryState) -> None:
        self._state, self._in, self._newer = value, None, None

    @property
    def has_battery(self) -> bool:
        """Whether the vehicle models a pack."""
        return self.params is not None

    @property
    def level(self) -> BattLevel:
        """The failsafe level reached (NONE, LOW, CRITICAL)."""
        return self.watch.level

    def soc(self) -> float:
        """State of charge (0..1); 1 without a pack."""
        return self.state.soc(self.params) if self.params is not None else 1.0

    def remaining_mah(self) -> float:
        """Capacity left (mA*h); 0 without a pack."""
        return self.state.remaining_ah(self.params) * 1000.0 if self.params is not None else 0.0

    def tick(
        self, *, t: float, dt: float, thrust_n: float, speed_m_s: float, armed: bool,
        fs: BatteryFailsafe,
    ) -> BattAction:  # fmt: skip
        """Draw this period's power, check the failsafe; returns the action to take.

        Args:
            t: Simulated time (s).
            dt: Period (s).
            thrust_n: Propeller thrust (N, body x).
            speed_m_s: Surge speed through the water (m/s).
            armed: The vehicle is armed (the failsafe runs only then).
            fs: Thresholds and actions.
        """
        p = self.params
        if p is None:
            return BattAction.NONE
        power = p.hotel_w + propulsion_power(thrust_n, speed_m_s, p.efficiency)
        self.state = state = discharge(self.state, power_w=power, params=p, dt=dt)
        if state.used_ah >= p.capacity_ah and not self.is_empty:
            self.is_empty = True
            self._emit(Notice(t=t, text="Battery 1 is empty: disarmed", severity=Severity.CRITICAL))
            return BattAction.DISARM
        if not armed:
            return BattAction.NONE
        volts = p.ocv(state.soc(p)) if fs.rest_voltage else state.voltage_v
        left_mah = (p.capacity_ah - state.used_ah) * 1000.0
        verdict = battery_check(fs, self.watch, volts=volts, remaining_mah=left_mah, t=t)
        self.watch = verdict.watch
        if verdict.reached is not None:
            name = "critical" if verdict.reached is BattLevel.CRITICAL else "low"
            used = self.state.used_ah * 1000.0
            text = f"Battery 1 is {name} {self.state.voltage_v:.2f}V used {used:.0f} mAh"
            self._emit(Notice(t=t, text=text, severity=Severity.WARNING))
        return verdict.action

    def pack_tick(self, q: np.ndarray, *, fs: BatteryFailsafe, armed: bool, dt: float) -> bool:
        """Fill a tick array (``quiet_tick``) for ticks of period dt (s); False if it cannot be.

        It cannot while the failsafe remembers anything (a timer running, a level reached)
        or the pack is empty: those ticks are ``tick``'s, in Python. The array keeps what
        it was filled with: only what changed since is written (the pack's state, after a
        block ran its ticks, is already there: ``take_tick``).
        """
        p = self.params
        if p is None:
            q[Q_BATTERY] = 0.0
            return True
        w = self.watch
        if (self.is_empty or w.level is not BattLevel.NONE or w.low_since_s is not None
                or w.crt_since_s is not None or len(p.soc) > MAX_POINTS):  # fmt: skip
            return False
        packed = self._packed
        if not (packed and packed[0] is q and packed[1] is p and packed[2] is fs
                and packed[3] == armed and packed[4] == dt):  # fmt: skip
            n = len(p.soc)
            q[Q_BATTERY], q[Q_CHECK], q[Q_REST] = 1.0, float(armed), float(fs.rest_voltage)
            q[Q_HOTEL], q[Q_EFFICIENCY], q[Q_CAPACITY] = p.hotel_w, p.efficiency, p.capacity_ah
            q[Q_RESISTANCE], q[Q_DT] = p.resistance_ohm, dt
            q[Q_LOW_V], q[Q_CRT_V], q[Q_LOW_MAH], q[Q_CRT_MAH] = (fs.low_volt_v, fs.crt_volt_v,
                                                                fs.low_mah, fs.crt_mah)  # fmt: skip
            q[Q_POINTS] = n
            q[Q_CURVE : Q_CURVE + n] = p.soc
            q[Q_CURVE + n : Q_CURVE + 2 * n] = p.ocv_v
            self._packed = (q, p, fs, armed, dt)
        if self._in is not q:
            st = self.state
            q[Q_USED_AH], q[Q_USED_WH], q[Q_VOLTS] = st.used_ah, st.used_wh, st.voltage_v
            q[Q_CURRENT], q[Q_POWER] = st.current_a, st.power_w
            q[Q_FILTERED] = st.current_filtered_a
            self._in = q
        return True

    def take_tick(self, q: np.ndarray) -> None:
        """The pack's state is now the one a block's ticks left in ``q`` (``pack_tick``).

        Read from it when ``state`` is next read; until then ``q`` holds it.
        """
        if self.params is not None:
            self._in = self._newer = q

    def arm_refusal(self, fs: BatteryFailsafe) -> str | None:
        """Why the pack refuses arming now (ArduPilot's pre-arm texts), or None."""
        p = self.params
        if p is None:
            return None
        if self.is_empty:
            return "PreArm: Battery 1 is empty"
        if self.watch.level is not BattLevel.NONE:
            return f"PreArm: Battery 1 {self.watch.level.name.lower()} failsafe"
        if fs.arm_volt_v > 0.0 and p.ocv(self.soc()) < fs.arm_volt_v:
            return "PreArm: Battery 1 below minimum arming voltage"
        if fs.arm_mah > 0.0 and self.remaining_mah() < fs.arm_mah:
            return "PreArm: Battery 1 below minimum arming capacity"
        return None

    def set_charge(self, soc: float) -> None:
        """Put the pack at a state of charge (0..1) at rest; the failsafe memory restarts."""
        if self.params is not None:
            self.state = full(self.params, soc=soc)
            self.is_empty = soc <= 0.0
        self.watch = BatteryWatch()

    def reset_failsafe(self) -> None:
        """A reboot: the failsafe memory restarts (the pack itself is unchanged)."""
        self.watch = BatteryWatch()
