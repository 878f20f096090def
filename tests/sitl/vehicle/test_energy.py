"""sitl/vehicle/energy.py: the pack drawn in simulated time, its failsafe notices, arming checks."""

from __future__ import annotations

import re

import pytest

from sitl.vehicle.battery import load_battery
from sitl.vehicle.energy import Energy
from sitl.vehicle.events import Notice, Severity
from sitl.vehicle.failsafe import BattAction, BatteryFailsafe, BattLevel

DT = 0.1  # s, the monitor's period
TEXT = re.compile(r"^Battery 1 is (low|critical) (\d+\.\d\d)V used (\d+) mAh$")


def _energy():
    events: list = []
    return Energy(load_battery(), emit=events.append), events


def test_hotel_load_is_drawn_even_disarmed():
    e, _ = _energy()
    for i in range(100):
        e.tick(t=i * DT, dt=DT, thrust_n=0.0, speed_m_s=0.0, armed=False, fs=BatteryFailsafe())
    assert e.state.power_w == pytest.approx(e.params.hotel_w, rel=1e-6)
    assert e.state.used_wh == pytest.approx(e.params.hotel_w * 10.0 / 3600.0, rel=1e-3)


def test_low_then_critical_in_ardupilot_words():
    e, events = _energy()
    fs = BatteryFailsafe(low_volt_v=0.0, crt_volt_v=0.0, low_mah=e.remaining_mah() - 1.0,
                         crt_mah=e.remaining_mah() - 3.0, low_action=BattAction.SURFACE,
                         crt_action=BattAction.DISARM)  # fmt: skip
    actions = [e.tick(t=i * DT, dt=DT, thrust_n=5.0, speed_m_s=1.5, armed=True, fs=fs)
               for i in range(200)]  # fmt: skip
    texts = [ev.text for ev in events if isinstance(ev, Notice)]
    assert [TEXT.match(t).group(1) for t in texts] == ["low", "critical"], texts
    assert all(ev.severity is Severity.WARNING for ev in events)
    assert [a for a in actions if a is not BattAction.NONE] == [
        BattAction.SURFACE,
        BattAction.DISARM,
    ]
    used = int(TEXT.match(texts[-1]).group(3))
    assert used >= 3, f"want the charge used in the text got {texts[-1]}"
    assert e.level is BattLevel.CRITICAL
    assert e.arm_refusal(fs) == "PreArm: Battery 1 critical failsafe"


def test_the_failsafe_runs_only_armed():
    e, events = _energy()
    fs = BatteryFailsafe(low_mah=1e9)  # always "low"
    e.tick(t=0.0, dt=DT, thrust_n=0.0, speed_m_s=0.0, armed=False, fs=fs)
    assert not events
    assert e.level is BattLevel.NONE


def test_empty_disarms_once_and_refuses_arming():
    e, events = _energy()
    e.set_charge(1e-7)
    actions = [e.tick(t=i * DT, dt=DT, thrust_n=10.0, speed_m_s=2.5, armed=True,
                      fs=BatteryFailsafe()) for i in range(3)]  # fmt: skip
    assert actions[0] is BattAction.DISARM
    assert e.is_empty
    assert [ev.text for ev in events if isinstance(ev, Notice)] == ["Battery 1 is empty: disarmed"]
    assert e.arm_refusal(BatteryFailsafe()) == "PreArm: Battery 1 is empty"
    e.set_charge(0.5)
    assert e.arm_refusal(BatteryFailsafe()) is None


def test_arming_thresholds():
    e, _ = _energy()
    assert e.arm_refusal(BatteryFailsafe(arm_volt_v=40.0)) == (
        "PreArm: Battery 1 below minimum arming voltage"
    )
    assert e.arm_refusal(BatteryFailsafe(arm_mah=1e6)) == (
        "PreArm: Battery 1 below minimum arming capacity"
    )
    assert e.arm_refusal(BatteryFailsafe()) is None


def test_no_pack_draws_nothing_and_refuses_nothing():
    events: list = []
    e = Energy(None, emit=events.append)
    assert e.tick(t=0.0, dt=DT, thrust_n=9.0, speed_m_s=2.0, armed=True,
                  fs=BatteryFailsafe(low_mah=1e9)) is BattAction.NONE  # fmt: skip
    assert e.arm_refusal(BatteryFailsafe(arm_volt_v=99.0)) is None
    assert not events
