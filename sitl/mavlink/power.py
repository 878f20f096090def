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

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import BatteryView

UINT16_MAX, INT16_MAX = 65535, 32767
#: hJ (the unit of BATTERY_STATUS.energy_consumed) per W*h.
HJ_PER_WH = 36.0
_CHARGE_STATE = (mavlink.MAV_BATTERY_CHARGE_STATE_OK, mavlink.MAV_BATTERY_CHARGE_STATE_LOW,
                 mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL)  # fmt: skip


def remaining_pct(b: BatteryView) -> int:
    """Remaining charge (%, 0..100)."""
    return max(0, min(100, round(b.remaining * 100.0)))


def sys_status_battery(b: BatteryView | None) -> tuple[int, int, int]:
    """SYS_STATUS voltage_battery (mV), current_battery (cA), battery_remaining (%)."""
    if b is None:
        return (UINT16_MAX, -1, -1)
    return (min(round(b.voltage_v * 1000.0), UINT16_MAX - 1), round(b.current_a * 100.0),
            remaining_pct(b))  # fmt: skip


def battery_status(b: BatteryView | None) -> Values | None:
    """BATTERY_STATUS of the pack, or None without a battery model."""
    if b is None:
        return None
    volts = [min(round(b.voltage_v * 1000.0), UINT16_MAX - 1)] + [UINT16_MAX] * 9
    state = mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY if b.is_empty else _CHARGE_STATE[b.level]
    left = 0 if b.time_remaining_s is None else max(1, round(b.time_remaining_s))
    return (
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LION, INT16_MAX, volts,
        round(b.current_a * 100.0), round(b.used_mah), round(b.used_wh * HJ_PER_WH),
        remaining_pct(b), left, state,
    )  # fmt: skip
