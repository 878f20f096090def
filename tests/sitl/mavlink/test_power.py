"""sitl/mavlink/power.py: BATTERY_STATUS and SYS_STATUS in ArduPilot's units."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.framing import message
from sitl.mavlink.power import battery_status, sys_status_battery
from sitl.mavlink.snapshot import BatteryView

PACK = BatteryView(voltage_v=29.612, current_a=1.5, used_mah=12345.6, used_wh=370.0,
                   remaining=0.634, time_remaining_s=3600.4, level=1, is_empty=False)  # fmt: skip


def test_battery_status_units():
    m = message(147, battery_status(PACK))
    assert m.voltages[0] == 29612
    assert set(m.voltages[1:]) == {65535}
    assert m.current_battery == 150, "cA"
    assert m.current_consumed == 12346, "mAh"
    assert m.energy_consumed == 370 * 36, "hJ"
    assert (m.battery_remaining, m.time_remaining) == (63, 3600)
    assert m.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_LOW
    assert m.type == mavlink.MAV_BATTERY_TYPE_LION
    drained = BatteryView(**{**{f: getattr(PACK, f) for f in PACK.__slots__}, "is_empty": True})
    empty = message(147, battery_status(drained))
    assert empty.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY


def test_no_battery_sends_none_and_says_so_in_sys_status():
    assert battery_status(None) is None
    assert sys_status_battery(None) == (65535, -1, -1)
    assert sys_status_battery(PACK) == (29612, 150, 63)
