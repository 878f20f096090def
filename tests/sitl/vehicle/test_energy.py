"""sitl/vehicle/energy.py: the pack drawn in simulated time, its failsafe notices, arming checks."""

from __future__ import annotations

import re

import numpy as np
import pytest

from sitl.vehicle.battery import load_battery
from sitl.vehicle.energy import Energy, quiet_tick, tick_array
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


def test_a_quiet_tick_is_the_tick_where_nothing_but_the_pack_changes():
    """``quiet_tick`` keeps the state ``tick`` draws, and declines where ``tick`` does more."""
    rng = np.random.default_rng(np.random.SeedSequence(17))
    kinds = {"quiet": 0, "declined": 0}
    for _ in range(400):
        e, events = _energy()
        e.set_charge(float(rng.uniform(0.0, 1.0)) ** 3)  # down to a nearly empty pack
        for _ in range(int(rng.integers(0, 5))):  # a filtered current to carry
            e.tick(t=0.0, dt=DT, thrust_n=5.0, speed_m_s=1.5, armed=False, fs=BatteryFailsafe())
        volts, left = e.state.voltage_v, e.remaining_mah()
        fs = BatteryFailsafe(low_volt_v=float(rng.choice([0.0, volts - 0.3, volts + 0.3])),
                             crt_volt_v=float(rng.choice([0.0, volts - 1.0])),
                             low_mah=float(rng.choice([0.0, left - 0.001, left + 1.0])),
                             crt_mah=float(rng.choice([0.0, left - 5.0])),
                             rest_voltage=bool(rng.integers(0, 2)))  # fmt: skip
        armed = bool(rng.integers(0, 2))
        thrust, speed = float(rng.uniform(-30.0, 30.0)), float(rng.uniform(-0.5, 2.5))
        q = tick_array()
        if e.is_empty:  # emptied by the ticks above: its ticks stay ``tick``'s
            assert not e.pack_tick(q, fs=fs, armed=armed, dt=DT), "want an empty pack refused"
            continue
        assert e.pack_tick(q, fs=fs, armed=armed, dt=DT), "want a fresh watch to pack"
        before = q.copy()
        quiet = quiet_tick(q, thrust, speed)
        watch = e.watch
        action = e.tick(t=1.0, dt=DT, thrust_n=thrust, speed_m_s=speed, armed=armed, fs=fs)
        did_more = bool(events) or action is not BattAction.NONE or e.watch != watch
        assert quiet != did_more, f"want quiet={not did_more} got {quiet} ({fs}, armed={armed})"
        if quiet:
            got = Energy(load_battery(), emit=events.append)
            got.take_tick(q)
            assert got.state == e.state, f"want the tick's pack {e.state} got {got.state}"
        else:
            assert q.tobytes() == before.tobytes(), "want a declined tick to leave the array"
        kinds["quiet" if quiet else "declined"] += 1
    assert min(kinds.values()) > 50, f"want both outcomes often got {kinds}"


def test_a_remembering_failsafe_or_an_empty_pack_keeps_its_ticks():
    """A timer running, a level reached or an empty pack: the ticks stay ``tick``'s."""
    e, _ = _energy()
    q = tick_array()
    fs = BatteryFailsafe(low_volt_v=100.0, crt_volt_v=0.0)  # below at once: the timer starts
    e.tick(t=0.0, dt=DT, thrust_n=0.0, speed_m_s=0.0, armed=True, fs=fs)
    assert e.watch.low_since_s is not None
    assert not e.pack_tick(q, fs=fs, armed=True, dt=DT), "want the timer's ticks in Python"
    e.set_charge(0.0)
    assert not e.pack_tick(q, fs=fs, armed=False, dt=DT), "want an empty pack's in Python"
    none = Energy(None, emit=lambda ev: None)
    assert none.pack_tick(q, fs=fs, armed=True, dt=DT), "want no pack packed"
    assert quiet_tick(q, 5.0, 1.0), "want no pack's ticks quiet"
