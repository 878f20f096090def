"""sitl/vehicle/surftrak.py: SURFTRAK holds an altitude above the seafloor from the DVL."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.state import I_X, I_Z
from sitl.core import simulation
from sitl.vehicle.modes import Mode
from sitl.vehicle.surftrak import SurfaceTracker
from tests.sitl.sim_harness import Harness

DT = 0.01
ALTITUDE_TOL_M = 0.5  # DVL altitude noise, depth-loop lag on a 6 % slope at 1.5 m/s
SLOPE_S = 300.0  # flying north over shelf_edge's slope (20 m -> 60 m)
CEILING_M = 0.5
BOTTOM_LOCK_S = 20.0  # diving from the surface: the DVL is under water and locked by 13 s


def test_depth_target_is_floor_minus_wanted_altitude_and_clamped():
    tr = SurfaceTracker(DT)
    assert tr.depth_target(depth_m=5.0, altitude_m=3.0, ceiling_m=CEILING_M,
                           depth_max_m=100.0) is None, "not engaged: no target"  # fmt: skip
    tr.engage(depth_m=5.0, altitude_m=3.0)
    got = tr.depth_target(depth_m=5.0, altitude_m=3.0, ceiling_m=CEILING_M, depth_max_m=100.0)
    assert got == 5.0, f"want the present depth held got {got}"
    for _ in range(2000):  # 20 s: the floor filter (0.25 Hz) has settled on a 2 m deeper bed
        got = tr.depth_target(depth_m=5.0, altitude_m=5.0, ceiling_m=CEILING_M,
                              depth_max_m=100.0)  # fmt: skip
    assert got is not None
    assert abs(got - 7.0) < 1e-6, f"want 10 - 3 = 7 m got {got}"
    for _ in range(2000):  # the bed rises to 2 m: the target stays under the ceiling
        got = tr.depth_target(depth_m=5.0, altitude_m=-3.0, ceiling_m=CEILING_M,
                              depth_max_m=100.0)  # fmt: skip
    assert got == CEILING_M, f"want the ceiling {CEILING_M} m got {got}"
    held = tr.depth_target(depth_m=5.0, altitude_m=math.nan, ceiling_m=CEILING_M,
                           depth_max_m=100.0)  # fmt: skip
    assert held is None, "want the target held without bottom lock"
    assert not tr.has_lock


def test_pilot_retarget_keeps_the_altitude_the_pilot_left():
    tr = SurfaceTracker(DT)
    tr.engage(depth_m=5.0, altitude_m=3.0)  # floor at 8 m
    tr.retarget(6.0)
    assert tr.target_m == 2.0, f"want 8 - 6 = 2 m got {tr.target_m}"


def test_refused_without_bottom_lock():
    sim = simulation()
    out = sim.set_mode(Mode.SURFTRAK)
    assert not out.ok
    assert "no bottom lock" in out.text, f"want the reason got {out}"
    assert sim.mode is Mode.MANUAL


def test_holds_altitude_over_a_sloping_seafloor():
    sim = simulation(environment="shelf_edge", seed=1)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(8.0)
    sim.set_heading(0.0)
    sim.step(6000)
    want = sim.altitude_m()
    assert want is not None, "want bottom lock at 8 m over the 20 m shelf"
    assert sim.set_mode(Mode.SURFTRAK).ok
    start_depth = float(sim.state[I_Z])
    worst = 0.0
    for _ in range(round(SLOPE_S)):
        sim.step(100)
        true_alt = sim.ocean_run.floor_depth_m - float(sim.state[I_Z])
        worst = max(worst, abs(true_alt - want))
    assert sim.mode is Mode.SURFTRAK
    dz = float(sim.state[I_Z]) - start_depth
    assert dz > 20.0, f"want the vehicle to follow the bed down (> 20 m) got {dz:.1f} m"
    assert worst <= ALTITUDE_TOL_M, (
        f"want altitude {want:.2f} m (+- {ALTITUDE_TOL_M}) got worst error {worst:.2f} m at "
        f"t={sim.t:.0f} s, north {sim.state[I_X]:.0f} m"
    )


def test_mavlink_refusal_names_the_reason_and_rftarget_is_sent():
    h = Harness()
    ack = h.command(176, 1, 21)
    assert ack.result == mavlink.MAV_RESULT_DENIED, f"want DENIED got {ack.result}"
    texts = [m.text for m in h.take("STATUSTEXT")]
    assert any("SURFTRAK refused: no bottom lock" in t for t in texts), f"got {texts}"
    h = Harness(environment="shelf_edge", seed=1)
    assert h.command(400, 1).result == 0
    assert h.command(176, 1, 4).result == 0
    assert h.command(178, 1, -1, 25).result == 0
    h.feed(mavlink.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, 1, 0x0DFB, 0, 0, 8.0, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    h.run(BOTTOM_LOCK_S)
    assert h.command(176, 1, 21).result == mavlink.MAV_RESULT_ACCEPTED
    h.run(1.0)
    named = {m.name: m.value for m in h.take("NAMED_VALUE_FLOAT")}
    want = h.core.surftrak.target_m
    assert want is not None
    assert abs(named.get("RFTarget", math.nan) - want) < 1e-3, (
        f"want RFTarget {want} got {named.get('RFTarget')}"
    )
