"""Battery telemetry: BATTERY_STATUS and the battery fields of SYS_STATUS (ArduPilot's encoding).

BATTERY_STATUS (147, EXTRA3 at 3 Hz as ArduSub sends it): id 0, type LION, temperature
unknown (INT16_MAX), ``voltages[0]`` = the pack voltage (mV; cell voltages unknown: the rest
UINT16_MAX, as ArduPilot does), current (cA), charge (mA*h) and energy (hJ) drawn, remaining
(%), time remaining at the present draw (s; 0 = unknown) and the charge state: OK, LOW and
CRITICAL as the BATT_* failsafe, EMERGENCY when empty. Without a battery model none is sent and
SYS_STATUS says so (voltage UINT16_MAX, current -1, remaining -1), as ArduPilot with
BATT_MONITOR = 0.
"""

from __future__ import annotations

from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import BatteryView
from sitl.mavlink.status_values import (
    battery_status_values,
    nan_if_none,
    sys_status_battery_values,
)


def sys_status_battery(b: BatteryView | None) -> tuple[int, int, int]:
    """SYS_STATUS voltage_battery (mV), current_battery (cA), battery_remaining (%)."""
    if b is None:
        return sys_status_battery_values(False, 0.0, 0.0, 0.0)
    return sys_status_battery_values(True, b.voltage_v, b.current_a, b.remaining)


def battery_status(b: BatteryView | None) -> Values | None:
    """BATTERY_STATUS of the pack, or None without a battery model."""
    if b is None:
        return None
    return battery_status_values(b.voltage_v, b.current_a, b.used_mah, b.used_wh, b.remaining,
                                 nan_if_none(b.time_remaining_s), b.level,
                                 b.is_empty)  # fmt: skip
