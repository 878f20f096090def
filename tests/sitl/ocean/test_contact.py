"""Bottom contact: the hull stops on the floor, the velocity into it goes, nothing blows up."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_THETA, I_U, I_W, I_Z
from sitl.ocean import AbortSettings, ContactAction, Hull, bottom_contact
from sitl.ocean.contact import lowest_hull_depth, response
from sitl.ocean.frames import body_to_ned
from sitl.plant import load_params, load_vehicle
from tests.sitl.ocean.harness import state

HULL = Hull.of(load_params())
FLOOR_M = 20.0
POS_TOL_M = 1e-12
VEL_TOL_M_S = 1e-12


def test_hull_is_the_vehicles_cylinder():
    assert (HULL.radius_m, HULL.half_length_m) == pytest.approx((0.0955, 0.665))
    s = state(depth=10.0)
    s[I_THETA] = math.radians(-30.0)
    want = 10.0 + 0.0955 * math.cos(s[I_THETA]) + 0.665 * 0.5
    assert lowest_hull_depth(s, HULL.radius_m, HULL.half_length_m) == pytest.approx(want)


def test_above_the_floor_nothing_changes_and_the_input_is_not_modified():
    s = state(depth=FLOOR_M - 1.0)
    before = s.copy()
    c = bottom_contact(s, floor_depth_m=FLOOR_M, hull=HULL)
    assert not c.is_contact
    assert c.penetration_m == 0.0
    assert np.array_equal(c.state, before)
    assert c.state is not s
    assert np.array_equal(s, before)
    assert response(AbortSettings(), c) is None


def test_through_the_floor_the_hull_rests_on_it_and_the_descent_stops():
    s = state(depth=FLOOR_M + 0.3, u=1.0)
    s[I_THETA], s[I_W] = math.radians(-20.0), 0.4  # nose down, sinking
    c = bottom_contact(s, floor_depth_m=FLOOR_M, hull=HULL)
    assert c.is_contact
    assert c.penetration_m > 0.3
    low = lowest_hull_depth(c.state, HULL.radius_m, HULL.half_length_m)
    assert low == pytest.approx(FLOOR_M, abs=POS_TOL_M), f"want the hull on the floor got {low}"
    vn, ve, vd = body_to_ned(c.state, c.state[I_U], c.state[1], c.state[I_W])
    wn, we, _ = body_to_ned(s, s[I_U], s[1], s[I_W])
    assert vd == pytest.approx(0.0, abs=VEL_TOL_M_S), "want no velocity into the flat floor"
    assert (vn, ve) == pytest.approx((wn, we), abs=VEL_TOL_M_S), "want the sliding kept"
    assert response(AbortSettings(), c) is ContactAction.SURFACE, "REMUS default: abort"
    assert response(AbortSettings(on_bottom_contact=ContactAction.WARN), c) is ContactAction.WARN


@pytest.mark.parametrize("heading_deg", [0.0, 180.0, 250.0])
def test_on_a_slope_only_the_velocity_into_the_floor_goes(heading_deg):
    slope = (0.2, -0.1)  # deeper to the north, shallower to the east
    s = state(depth=FLOOR_M + 0.5, u=1.2, heading=math.radians(heading_deg))
    c = bottom_contact(s, floor_depth_m=FLOOR_M, hull=HULL, slope=slope)
    n = np.array([-slope[0], -slope[1], 1.0]) / math.sqrt(1.0 + slope[0] ** 2 + slope[1] ** 2)
    v = np.array(body_to_ned(c.state, c.state[I_U], c.state[1], c.state[I_W]))
    v0 = np.array(body_to_ned(s, s[I_U], s[1], s[I_W]))
    assert v @ n <= VEL_TOL_M_S, f"want nothing into the floor got {v @ n:.3g} m/s"
    np.testing.assert_allclose(v, v0 - max(0.0, v0 @ n) * n, atol=VEL_TOL_M_S)


#: A fast dive into the floor with the real plant and autopilot: 5000 rpm (about 5 m/s),
#: depth setpoint 10 m below the floor.
DIVE_DT_S = 0.01


def test_a_fast_dive_never_tunnels_and_stays_finite():
    from autopilot import PitchMode, Setpoint, SpeedMode, YawMode, initial_state, load_gains
    from autopilot import step as ap_step

    model, gains = load_vehicle(), load_gains()
    s = model.initial_state(depth_m=FLOOR_M - 6.0, u_m_s=5.0)
    ap = initial_state(s)
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, speed_mode=SpeedMode.RPM,
                  depth=FLOOR_M + 10.0, heading=0.0, rpm=5000.0)  # fmt: skip
    lowest, contacts = -math.inf, 0
    for _ in range(round(20.0 / DIVE_DT_S)):
        cmd, ap = ap_step(ap, measurement=s, setpoint=sp, gains=gains, model=model, dt=DIVE_DT_S)
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DIVE_DT_S)
        c = bottom_contact(s, floor_depth_m=FLOOR_M, hull=HULL)
        s, contacts = c.state, contacts + c.is_contact
        lowest = max(lowest, lowest_hull_depth(s, HULL.radius_m, HULL.half_length_m))
        assert np.all(np.isfinite(s)), "want a finite state on the floor"
    assert contacts > 0, "want the dive to reach the floor"
    assert lowest <= FLOOR_M + POS_TOL_M, f"want no tunnelling, lowest hull point {lowest:.4f} m"
    assert s[I_Z] < FLOOR_M, "want the CB above the floor"
