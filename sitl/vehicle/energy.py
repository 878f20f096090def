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

from sitl.vehicle.battery import BatteryParams, BatteryState, discharge, full, propulsion_power
from sitl.vehicle.events import Event, Notice, Severity
from sitl.vehicle.failsafe import (
    BattAction,
    BatteryFailsafe,
    BatteryWatch,
    BattLevel,
    battery_check,
)

#: The battery monitor's period (s of simulated time).
BATTERY_PERIOD_S = 0.1


class Energy:
    """One vehicle's pack (or none), its discharge and its failsafe memory."""

    def __init__(self, params: BatteryParams | None, *, emit: Callable[[Event], None]) -> None:
        self.params = params
        self._emit = emit
        self.state = full(params) if params is not None else BatteryState()
        self.watch = BatteryWatch()
        self.is_empty = False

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
