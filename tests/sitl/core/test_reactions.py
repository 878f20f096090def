"""sitl/core/reactions.py: the 10 Hz checks (battery, pilot, motor test), headless."""

from __future__ import annotations

from dataclasses import replace

import pytest

from sitl.core import Mode, Notice, simulation
from sitl.vehicle.failsafe import BattAction, PilotAction
from sitl.vehicle.inputs import ManualInput

RPM_TOL = 50.0  # rpm


def _texts(events):
    return [e.text for e in events if isinstance(e, Notice)]


def test_a_low_battery_surfaces_and_a_critical_one_disarms():
    sim = simulation()
    left = sim.energy.remaining_mah()
    fs = replace(sim.settings.battery_failsafe, low_mah=left - 20.0, crt_mah=left - 40.0,
                 low_action=BattAction.SURFACE, crt_action=BattAction.DISARM)  # fmt: skip
    sim.set_settings(replace(sim.settings, battery_failsafe=fs))
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_speed(2.5)
    sim.set_depth(10.0)
    events = sim.step(3000)
    low = next((e for e in events if isinstance(e, Notice) and " is low " in e.text), None)
    assert low is not None, f"want 'Battery 1 is low' by t={sim.t} s got {_texts(events)}"
    assert sim.mode is Mode.SURFACE or not sim.armed, "want SURFACE after the low battery"
    events = sim.step(6000)
    assert any(" is critical " in t for t in _texts(events)), _texts(events)
    assert not sim.armed, f"want disarmed by the critical battery at t={sim.t} s"
    assert "battery" in sim.failsafes
    assert not sim.arm().ok, "want arming refused in a battery failsafe"


def test_pilot_failsafe_neutral_sticks_after_the_timeout_only_once_heard():
    sim = simulation()
    sim.arm()
    sim.step(500)  # 5 s in MANUAL without a pilot: nothing
    assert "pilot" not in sim.failsafes
    sim.manual(ManualInput(forward=1.0, vertical=0.0, yaw=0.0))
    sim.step(100)
    assert sim.command.n == pytest.approx(0.5 * sim.logic.limits.rpm_max, abs=RPM_TOL)
    events = sim.step(400)  # the joystick went quiet: 3 s later it is lost
    assert "Lost manual control" in _texts(events)
    assert "pilot" in sim.failsafes
    assert sim.command.n == 0.0, "want the propeller stopped"
    assert sim.armed, "FS_PILOT_INPUT 1 only warns"
    sim.manual(ManualInput(forward=0.0, vertical=0.0, yaw=0.0))
    sim.step(10)
    assert "pilot" not in sim.failsafes


@pytest.mark.parametrize("mode", ["POSHOLD", "CIRCLE"])
def test_a_quiet_joystick_does_not_stop_a_circling_hold(mode):
    """POSHOLD and CIRCLE circle on their own: the pilot failsafe leaves them alone."""
    sim = simulation()
    sim.arm()
    sim.manual(ManualInput(forward=0.5, vertical=0.0, yaw=0.0))  # a pilot was heard
    sim.step(100)
    assert sim.set_mode(mode).ok, f"want {mode} accepted"
    events = sim.step(600)  # 6 s without input: twice the timeout
    assert "Lost manual control" not in _texts(events), f"in {mode}: {_texts(events)}"
    assert "pilot" not in sim.failsafes, f"want no pilot failsafe in {mode} at t={sim.t:.1f} s"
    assert sim.command.n > 0.0, f"want the propeller still turning in {mode} got {sim.command.n}"
    assert sim.set_mode("ALT_HOLD").ok
    events = sim.step(100)  # back in a pilot mode, long silent: lost at once
    assert "Lost manual control" in _texts(events), f"want it lost in ALT_HOLD: {_texts(events)}"


def test_pilot_failsafe_disarm():
    sim = simulation()
    pilot = replace(
        sim.settings.pilot, failsafe=replace(sim.settings.pilot.failsafe, action=PilotAction.DISARM)
    )
    sim.set_settings(replace(sim.settings, pilot=pilot))
    sim.arm()
    sim.manual(ManualInput(forward=0.2, vertical=0.0, yaw=0.0))
    sim.step(400)
    assert not sim.armed


def test_motor_test_runs_the_propeller_then_times_out_and_disarms():
    sim = simulation()
    assert not sim.motor_test(1, 1000.0).ok, "want it refused disarmed"
    sim.arm()
    assert not sim.motor_test(2, 1000.0).ok
    assert sim.motor_test(1, 1200.0).ok
    sim.step(40)
    assert sim.command.n == 1200.0
    events = sim.step(200)
    assert "Motor test timed out!" in _texts(events)
    assert not sim.armed


def test_the_fence_reports_a_breach_once_and_surfaces_when_told():
    import math

    from autopilot.state import I_X, I_Y
    from sitl.vehicle.fence import CIRCLE, FenceAction, FenceSettings

    for action in (FenceAction.REPORT, FenceAction.SURFACE):
        sim = simulation()
        fence = FenceSettings(enabled=True, types=CIRCLE, radius_m=30.0, action=action)
        sim.set_settings(replace(sim.settings, fence=fence))
        sim.arm()
        sim.set_mode("GUIDED")
        sim.set_speed(1.5)
        sim.set_depth(3.0)
        events = sim.step(round(35.0 / sim.dt))  # straight out: 30 m after ~25 s, < 50 m by 35
        said = [e for e in events if isinstance(e, Notice) and "fence" in e.text.lower()]
        assert said, f"want a breach by t={sim.t} s"
        first = said[0]
        assert first.text.startswith("Circle fence breached (Circle "), first.text
        at = math.hypot(sim.state[I_X], sim.state[I_Y])
        assert 30.0 < at < 30.0 + 20.0, f"want past the fence, short of the backup: {at:.1f} m"
        assert sim.fence.count == 1, f"want one breach while out got {sim.fence.count}"
        if action is FenceAction.SURFACE:
            assert sim.mode is Mode.SURFACE
            assert "Fence breach: SURFACE" in _texts(events)
        else:
            assert sim.mode is Mode.GUIDED, "want report only"
