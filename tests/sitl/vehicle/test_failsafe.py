"""sitl/vehicle/failsafe.py: the battery's low/critical levels and actions, the pilot failsafe."""

from __future__ import annotations

from sitl.vehicle.failsafe import (
    LEAK_HOLD_S,
    LEAK_WARN_EVERY_S,
    BattAction,
    BatteryFailsafe,
    BatteryWatch,
    BattLevel,
    LeakAction,
    LeakWatch,
    PilotAction,
    PilotFailsafe,
    Transition,
    battery_check,
    pilot_transition,
)

FS = BatteryFailsafe(low_volt_v=28.0, crt_volt_v=26.4, low_mah=0.0, crt_mah=0.0,
                     low_action=BattAction.SURFACE, crt_action=BattAction.DISARM,
                     low_timer_s=10.0)  # fmt: skip
FULL_MAH = 30000.0


def _run(fs, volts, times, mah=FULL_MAH):
    watch, out = BatteryWatch(), []
    for t in times:
        v = battery_check(fs, watch, volts=volts, remaining_mah=mah, t=t)
        watch = v.watch
        out.append((t, v.reached, v.action))
    return watch, out


def test_a_low_voltage_triggers_only_after_the_timer():
    _, out = _run(FS, 27.9, [0.0, 5.0, 9.9, 10.0, 20.0])
    reached = [(t, lvl) for t, lvl, _ in out if lvl is not None]
    assert reached == [(10.0, BattLevel.LOW)], f"want LOW once at t=10 s got {out}"
    assert out[3][2] is BattAction.SURFACE


def test_a_voltage_that_recovers_restarts_the_timer():
    watch = BatteryWatch()
    for t, v in ((0.0, 27.9), (9.0, 28.5), (10.0, 27.9), (19.0, 27.9)):
        verdict = battery_check(FS, watch, volts=v, remaining_mah=FULL_MAH, t=t)
        watch = verdict.watch
        assert verdict.reached is None, f"want no trigger at t={t} s (timer restarted at 10 s)"


def test_capacity_thresholds_act_at_once_and_levels_only_rise():
    fs = BatteryFailsafe(low_volt_v=0.0, crt_volt_v=0.0, low_mah=5000.0, crt_mah=1000.0,
                         low_action=BattAction.WARN, crt_action=BattAction.DISARM)  # fmt: skip
    watch = BatteryWatch()
    got = []
    for t, mah in ((0.0, 6000.0), (1.0, 4000.0), (2.0, 3000.0), (3.0, 900.0), (4.0, 4000.0)):
        v = battery_check(fs, watch, volts=30.0, remaining_mah=mah, t=t)
        watch = v.watch
        got.append((v.reached, v.action))
    want = [(None, BattAction.NONE), (BattLevel.LOW, BattAction.WARN), (None, BattAction.NONE),
            (BattLevel.CRITICAL, BattAction.DISARM), (None, BattAction.NONE)]  # fmt: skip
    assert got == want
    assert watch.level is BattLevel.CRITICAL


def test_a_weaker_action_after_a_stronger_one_does_not_act():
    # ArduSub's priorities: disarm > surface > warn > none
    fs = BatteryFailsafe(low_volt_v=0.0, crt_volt_v=0.0, low_mah=5000.0, crt_mah=1000.0,
                         low_action=BattAction.DISARM, crt_action=BattAction.SURFACE)  # fmt: skip
    first = battery_check(fs, BatteryWatch(), volts=30.0, remaining_mah=4000.0, t=0.0)
    second = battery_check(fs, first.watch, volts=30.0, remaining_mah=500.0, t=1.0)
    assert first.action is BattAction.DISARM
    assert second.reached is BattLevel.CRITICAL, "the level is still reported"
    assert second.action is BattAction.NONE


def test_zero_thresholds_are_off():
    off = BatteryFailsafe(low_volt_v=0.0, crt_volt_v=0.0, low_mah=0.0, crt_mah=0.0)
    watch, out = _run(off, 1.0, [0.0, 100.0], mah=0.0)
    assert watch.level is BattLevel.NONE
    assert all(lvl is None for _, lvl, _ in out)


def test_pilot_failsafe_waits_for_a_pilot_and_a_pilot_mode():
    fs = PilotFailsafe(action=PilotAction.WARN, timeout_s=3.0)
    assert pilot_transition(fs, silence_s=None, is_active=False, in_pilot_mode=True) is None
    assert pilot_transition(fs, silence_s=5.0, is_active=False, in_pilot_mode=False) is None
    assert (pilot_transition(fs, silence_s=3.1, is_active=False, in_pilot_mode=True)
            is Transition.TRIGGERED)  # fmt: skip
    assert pilot_transition(fs, silence_s=2.9, is_active=False, in_pilot_mode=True) is None
    assert (pilot_transition(fs, silence_s=0.1, is_active=True, in_pilot_mode=True)
            is Transition.CLEARED)  # fmt: skip
    off = PilotFailsafe(action=PilotAction.DISABLED)
    assert (
        pilot_transition(off, silence_s=9.0, is_active=True, in_pilot_mode=True) is Transition.RESET
    )


def _leak(action: LeakAction, *, armed: bool, reports: list[float], times: list[float]):
    watch, out = LeakWatch(), []
    for t in times:
        for r in reports:
            if r <= t and (watch.last_report_s is None or r > watch.last_report_s):
                watch.report(r)
        v = watch.check(t=t, action=action, armed=armed)
        out.append((t, v.warn, v.in_force, v.surface))
    return out


def test_a_leak_warns_every_20_s_and_surfaces_once_armed():
    """ArduSub's failsafe_leak_check: reports every second from t = 1 s to 30 s."""
    reports = [float(t) for t in range(1, 31)]
    out = _leak(LeakAction.SURFACE, armed=True, reports=reports,
                times=[0.5, 1.0, 1.1, 21.0, 30.0, 32.9, 33.0])  # fmt: skip
    assert out[0] == (0.5, False, False, False), "want nothing while dry"
    assert out[1] == (1.0, True, True, True), "want the warning and SURFACE at the first report"
    assert out[2] == (1.1, False, True, False), "want SURFACE once, no second warning at once"
    assert out[3][1], f"want the warning again {LEAK_WARN_EVERY_S:g} s later got {out[3]}"
    assert out[4][2], "want it in force while reports hold"
    assert out[5][2], "want it in force until the last report's hold ends"
    assert out[6] == (33.0, False, False, False), f"want it over {LEAK_HOLD_S:g} s after the last"


def test_a_leak_disarmed_or_warn_only_or_disabled_does_not_act():
    times = [1.0, 2.0]
    disarmed = _leak(LeakAction.SURFACE, armed=False, reports=[1.0], times=times)
    assert disarmed[0] == (1.0, True, False, False), "disarmed: the warning alone"
    warn = _leak(LeakAction.WARN, armed=True, reports=[1.0], times=times)
    assert warn[0] == (1.0, True, True, False), "warn only: in force, no SURFACE"
    off = _leak(LeakAction.DISABLED, armed=True, reports=[1.0], times=times)
    assert not any(w or f or s for _, w, f, s in off), f"disabled: nothing, got {off}"
