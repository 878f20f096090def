"""sitl/vehicle/guided.py (through the core): a goto flies to the point, then loiters there."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance import Point
from autopilot.state import I_PSI, I_X, I_Y, I_Z
from sitl.core import Notice, simulation
from sitl.vehicle.guided import GotoTarget

TARGET = Point(north=40.0, east=15.0)
DEPTH_M = 8.0
RADIUS_M = 15.0  # the executor's default loiter radius
RADIUS_TOL_M = 4.0
DEPTH_TOL_M = 0.5
REACH_S = 75.0  # 43 m at 1.5 m/s, the dive, then the turn onto the circle


def _distance(sim) -> float:
    s = sim.state
    return math.hypot(s[I_X] - TARGET.north, s[I_Y] - TARGET.east)


def _guided():
    sim = simulation()
    sim.arm()
    sim.set_mode("GUIDED")
    return sim


def test_goto_reaches_the_point_then_circles_it_at_depth():
    sim = _guided()
    assert sim.goto(GotoTarget(position=TARGET, depth=DEPTH_M)).ok
    ref = sim.auto_reference()
    assert ref is not None, "want the target echoed at once"
    assert ref.target == TARGET
    events = sim.step(round(REACH_S / sim.dt))
    texts = [e.text for e in events if isinstance(e, Notice)]
    assert "Guided: reached target, loitering" in texts, f"by t={sim.t} s: {texts}"
    radii = []
    for _ in range(30):  # half a minute on the circle, sampled every second
        sim.step(100)
        radii.append(_distance(sim))
        assert sim.state[I_Z] == pytest.approx(DEPTH_M, abs=DEPTH_TOL_M), f"at t={sim.t} s"
    assert max(abs(r - RADIUS_M) for r in radii) < RADIUS_TOL_M, (
        f"want on the {RADIUS_M} m circle (+-{RADIUS_TOL_M}) got {min(radii):.1f}..{max(radii):.1f}"
    )
    assert sim.guided.is_loitering


def test_a_depth_setpoint_changes_the_goto_and_a_heading_ends_it():
    sim = _guided()
    sim.goto(GotoTarget(position=TARGET, depth=DEPTH_M))
    sim.set_depth(3.0)
    sim.step(100)
    assert sim.guided.target is not None
    assert sim.guided.target.depth == 3.0
    assert sim.targets().depth == 3.0
    sim.set_heading(0.0)
    assert not sim.guided.is_active, "want a heading command to end the goto"
    assert sim.auto_reference() is None


def test_goto_needs_guided_and_a_sane_target():
    sim = simulation()
    assert sim.goto(GotoTarget(position=TARGET, depth=DEPTH_M)).text.startswith(
        "Goto refused in MANUAL"
    )
    sim = _guided()
    assert not sim.goto(GotoTarget(position=Point(north=9e4, east=0.0), depth=1.0)).ok
    assert not sim.goto(GotoTarget(position=TARGET, depth=500.0)).ok
    assert sim.goto(GotoTarget(position=TARGET, depth=1.0)).ok
    sim.set_mode("ALT_HOLD")
    assert not sim.guided.is_active, "want leaving GUIDED to end the goto"


# ----- CIRCLE and POSHOLD: the circle a torpedo holds in ---------------------------------------

HOLD_DEPTH_M = 6.0
SETTLE_S = 40.0  # the first turn onto the circle


def _holding(mode: str, **settings):
    from dataclasses import replace

    sim = simulation()
    sim.set_settings(replace(sim.settings, **settings))
    sim.arm()
    sim.set_mode("ALT_HOLD")
    sim.set_depth(HOLD_DEPTH_M)
    sim.set_speed(1.5)
    sim.step(round(40.0 / sim.dt))  # at depth, heading north at 1.5 m/s
    x = sim.state
    entry = Point(north=float(x[I_X]), east=float(x[I_Y]))
    out = sim.set_mode(mode)
    assert out.ok, out.text
    return sim, entry, float(x[I_PSI])


def _orbit(sim, center: Point, seconds: float) -> tuple[list[float], float]:
    """Radii about ``center`` once a second, and the angle swept (rad, + clockwise)."""
    radii, swept = [], 0.0
    s = sim.state
    last = math.atan2(s[I_Y] - center.east, s[I_X] - center.north)
    for _ in range(round(seconds)):
        sim.step(100)
        s = sim.state
        radii.append(math.hypot(s[I_X] - center.north, s[I_Y] - center.east))
        angle = math.atan2(s[I_Y] - center.east, s[I_X] - center.north)
        swept += math.remainder(angle - last, 2 * math.pi)
        last = angle
        assert s[I_Z] == pytest.approx(HOLD_DEPTH_M, abs=DEPTH_TOL_M), f"depth at t={sim.t} s"
    return radii, swept


def test_poshold_circles_the_point_where_it_began():
    sim, entry, _ = _holding("POSHOLD")
    sim.step(round(SETTLE_S / sim.dt))
    radii, swept = _orbit(sim, entry, 60.0)
    worst = max(abs(r - 10.0) for r in radii)
    assert worst < 2.0, f"want the 10 m circle about the entry (+-2 m) got {min(radii):.1f}.."
    assert swept > 2 * math.pi, f"want clockwise turns got {math.degrees(swept):.0f} deg in 60 s"
    assert sim.auto_reference() is not None, "want the circle reported (NAV_CONTROLLER_OUTPUT)"
    sim.set_mode("ALT_HOLD")
    assert not sim.circle.is_active, "want the circle to end with the mode"


def test_circle_is_abeam_on_the_side_it_turns_to():
    for clockwise in (True, False):
        sim, entry, psi = _holding("CIRCLE", circle_radius_m=20.0, circle_clockwise=clockwise)
        side = 1.0 if clockwise else -1.0  # starboard, or port
        center = Point(north=entry.north - side * 20.0 * math.sin(psi),
                       east=entry.east + side * 20.0 * math.cos(psi))  # fmt: skip
        first, _ = _orbit(sim, center, 10.0)
        assert max(abs(r - 20.0) for r in first) < 2.0, (
            f"want on the 20 m circle at once (clockwise={clockwise}) got {first}"
        )
        radii, swept = _orbit(sim, center, 90.0)
        assert max(abs(r - 20.0) for r in radii) < 2.0
        assert swept * side > 2 * math.pi, f"want a turn {side:+} got {math.degrees(swept):.0f}"


def test_the_vertical_stick_moves_the_holds_depth_and_the_others_are_ignored():
    """As in ALT_HOLD (the same stick, the same depth target), the circle at the new depth."""
    from sitl.vehicle.inputs import ManualInput

    down = ManualInput(forward=0.0, vertical=-1.0, yaw=0.8)
    centred = ManualInput(forward=0.0, vertical=0.0, yaw=0.0)
    targets = []
    for mode in ("POSHOLD", "ALT_HOLD"):
        sim, _, _ = _holding(mode)
        notes = sim.manual(down)
        sim.step(round(4.0 / sim.dt))
        sim.manual(centred)
        targets.append(sim.targets().depth)
        if mode == "POSHOLD":
            assert "Pilot yaw input ignored in POSHOLD (the circle steers)" in notes
            sim.step(round(25.0 / sim.dt))
            assert sim.state[I_Z] == pytest.approx(targets[0], abs=DEPTH_TOL_M), (
                f"want the circle at the stick's depth at t={sim.t} s"
            )
            assert sim.circle.is_active
    assert targets[0] > HOLD_DEPTH_M + 0.5, f"want the target deeper got {targets[0]:.2f} m"
    assert targets[0] == pytest.approx(targets[1], abs=1e-9), "want ALT_HOLD's nudge"
