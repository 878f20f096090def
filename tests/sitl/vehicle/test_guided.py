"""sitl/vehicle/guided.py (through the core): a goto flies to the point, then loiters there."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance import Point
from autopilot.state import I_X, I_Y, I_Z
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
