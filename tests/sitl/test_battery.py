"""The battery over UDP: BATTERY_STATUS and SYS_STATUS, the BATT_* failsafe and its actions.

A real process at --speedup 20. The thresholds are set just under the pack's charge so that
the low and critical levels come within seconds of simulated time under way; ArduSub's words
("Battery 1 is low 33.40V used 2 mAh") and actions (BATT_FS_LOW_ACT 3 surface,
BATT_FS_CRT_ACT 2 disarm) are what a ground station sees.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest

from tests.sitl.reliability import param, set_param
from tests.sitl.sitl_client import Vehicle, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]

MODE_GUIDED, MODE_SURFACE = 4, 9
MAV_STATE_CRITICAL = 5
CHARGE_OK, CHARGE_LOW, CHARGE_CRITICAL = 1, 2, 3
FAILED = 4
PACK_V = (24.0, 33.6)  # 8 Li-ion cells, empty .. full (V)
RATE_TOL = 0.35  # fraction, over a 20 s window
LOW = re.compile(r"^Battery 1 is (low|critical) \d+\.\d\dV used \d+ mAh$")


@pytest.fixture(scope="module")
def v() -> Iterator[Vehicle]:
    """One vehicle for the module: the status test first, the failsafe (which ends it) last."""
    with vehicle(speedup="20") as sitl:
        sitl.heartbeat()
        yield sitl


def test_battery_status_and_sys_status_report_the_pack(v: Vehicle):
    got = v.sample("BATTERY_STATUS", 20.0)
    assert len(got) / 20.0 == pytest.approx(3.0, rel=RATE_TOL), "want EXTRA3's 3 Hz"
    b = got[-1]
    volts = b.voltages[0] / 1000.0
    assert PACK_V[0] < volts < PACK_V[1], f"want a pack voltage got {volts} V"
    assert b.battery_remaining == 100
    assert b.current_battery > 0, "want the hotel load drawn at the surface"
    assert b.charge_state == CHARGE_OK
    assert b.time_remaining > 0
    s = v.wait("SYS_STATUS", sim_s=2.0)
    assert abs(s.voltage_battery - b.voltages[0]) < 50, "want the same voltage (mV)"
    assert s.battery_remaining == 100
    assert param(v, "BATT_CAPACITY") == pytest.approx(33784, abs=1)


def test_low_battery_surfaces_critical_disarms_and_arming_is_refused(v: Vehicle):
    left = param(v, "BATT_CAPACITY") - v.wait("BATTERY_STATUS", sim_s=2).current_consumed
    assert set_param(v, "BATT_LOW_MAH", left - 5.0) == pytest.approx(left - 5.0)
    assert set_param(v, "BATT_CRT_MAH", left - 15.0) == pytest.approx(left - 15.0)
    assert v.set_mode(MODE_GUIDED) == 0
    assert v.arm() == 0
    v.command(178, 1, 2.5)  # 2.5 m/s: about 80 W, 2.6 mAh per simulated second
    low = v.statustext_containing(" is low ", sim_s=30.0)
    assert low is not None, "want the low-battery STATUSTEXT"
    assert LOW.match(low), f"want ArduPilot's low text got {low!r}"
    hb = v.wait("HEARTBEAT", lambda m: m.custom_mode == MODE_SURFACE, sim_s=3.0)
    assert hb is not None, "want SURFACE (BATT_FS_LOW_ACT 3)"
    assert hb.system_status == MAV_STATE_CRITICAL
    bs = v.wait("BATTERY_STATUS", lambda m: m.charge_state == CHARGE_LOW, sim_s=2.0)
    assert bs is not None
    crit = v.statustext_containing(" is critical ", sim_s=30.0)
    assert crit is not None, "want the critical-battery STATUSTEXT"
    assert LOW.match(crit), crit
    hb = v.wait("HEARTBEAT", lambda m: not m.base_mode & 128, sim_s=3.0)
    assert hb is not None, "want disarmed (BATT_FS_CRT_ACT 2)"
    assert v.arm() == FAILED
    assert v.statustext_containing("PreArm: Battery 1 critical failsafe") is not None
