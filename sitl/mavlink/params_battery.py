"""BATT_* parameters: ArduPilot's battery monitor names for the pack of the vehicle file.

BATT_MONITOR and BATT_CAPACITY describe the pack (from the vehicle file, read-only); the
thresholds and actions set ``Settings.battery_failsafe`` (``sitl.vehicle.failsafe``).
"""

from __future__ import annotations

from sitl.core import Simulation
from sitl.mavlink.param_hooks import Hook, setting
from sitl.mavlink.parameters import INT8, INT32, REAL32, Param
from sitl.vehicle.failsafe import BATT_ACTION_TEXT, BattAction

#: BATT_MONITOR: 4 = analog voltage and current (ArduPilot's number); 0 = no battery.
MONITOR_VOLTAGE_AND_CURRENT = 4


def battery_params(sim: Simulation) -> list[Param]:
    """The BATT_* parameters of one vehicle."""
    fs, pack = sim.settings.battery_failsafe, sim.energy.params
    actions = ", ".join(f"{int(k)} {v}" for k, v in BATT_ACTION_TEXT.items())
    path = ("battery_failsafe",)

    def hook(field: str) -> Hook:
        return setting(sim, (*path, field), float)

    monitor = MONITOR_VOLTAGE_AND_CURRENT if pack is not None else 0
    capacity = round(pack.capacity_ah * 1000.0) if pack is not None else 0
    return [
        Param(name="BATT_MONITOR", ptype=INT8, default=monitor, lo=0, hi=4, read_only=True,
              doc="4 = the vehicle file's pack (voltage and current); 0 = no [battery]"),
        Param(name="BATT_CAPACITY", ptype=INT32, default=capacity, lo=0, hi=0x7FFFFFFF,
              unit="mAh", read_only=True, doc="pack capacity = energy / nominal voltage"),
        Param(name="BATT_LOW_VOLT", ptype=REAL32, default=fs.low_volt_v, lo=0.0, hi=100.0,
              unit="V", doc="low battery below this for BATT_LOW_TIMER (0 off)",
              apply=hook("low_volt_v")),
        Param(name="BATT_LOW_MAH", ptype=REAL32, default=fs.low_mah, lo=0.0, hi=1e7, unit="mAh",
              doc="low battery below this capacity left (0 off)", apply=hook("low_mah")),
        Param(name="BATT_CRT_VOLT", ptype=REAL32, default=fs.crt_volt_v, lo=0.0, hi=100.0,
              unit="V", doc="critical battery below this for BATT_LOW_TIMER (0 off)",
              apply=hook("crt_volt_v")),
        Param(name="BATT_CRT_MAH", ptype=REAL32, default=fs.crt_mah, lo=0.0, hi=1e7, unit="mAh",
              doc="critical battery below this capacity left (0 off)", apply=hook("crt_mah")),
        Param(name="BATT_FS_LOW_ACT", ptype=INT8, default=int(fs.low_action), lo=0, hi=3,
              doc=f"low battery action: {actions}",
              apply=setting(sim, (*path, "low_action"), lambda v: BattAction(int(v)))),
        Param(name="BATT_FS_CRT_ACT", ptype=INT8, default=int(fs.crt_action), lo=0, hi=3,
              doc=f"critical battery action: {actions}",
              apply=setting(sim, (*path, "crt_action"), lambda v: BattAction(int(v)))),
        Param(name="BATT_LOW_TIMER", ptype=INT32, default=fs.low_timer_s, lo=0, hi=120, unit="s",
              doc="a voltage below a threshold this long triggers (simulated time)",
              apply=hook("low_timer_s")),
        Param(name="BATT_FS_VOLTSRC", ptype=INT8, default=int(fs.rest_voltage), lo=0, hi=1,
              doc="failsafe voltage: 0 raw, 1 sag-compensated (resting)",
              apply=setting(sim, (*path, "rest_voltage"), lambda v: v >= 0.5)),
        Param(name="BATT_ARM_VOLT", ptype=REAL32, default=fs.arm_volt_v, lo=0.0, hi=100.0,
              unit="V", doc="arming refused below this resting voltage (0 off)",
              apply=hook("arm_volt_v")),
        Param(name="BATT_ARM_MAH", ptype=INT32, default=fs.arm_mah, lo=0, hi=0x7FFFFFFF,
              unit="mAh", doc="arming refused below this capacity left (0 off)",
              apply=hook("arm_mah")),
    ]  # fmt: skip
