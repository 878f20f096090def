"""DVL: bottom lock only in its altitude window, then water track, then nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_PHI, I_PSI, I_THETA, I_U, I_V, I_W
from sitl.ocean import DvlMode, Health, OceanRun
from sitl.ocean.frames import ned_to_body
from sitl.ocean.layout import W_ALT, W_DVL_MODE, W_DVL_SCALE, W_HAS_WT, W_VBT, W_VWT
from tests.sitl.ocean.harness import DVL, environment, ocean, sensors_toml, state

VEL_TOL_M_S = 1e-12
FLOOR_M = 25.0


def run_at(tmp_path, *, depth, floor=FLOOR_M, current="", **dvl):
    floor_toml = "" if floor is None else f"[seafloor]\ndepth_m = {floor}\n"
    env = environment(tmp_path, floor_toml + current + sensors_toml(dvl={**DVL, **dvl}))
    s = state(depth=depth, heading=0.4)
    s[I_V], s[I_W], s[I_THETA], s[I_PHI] = 0.05, -0.02, math.radians(5.0), math.radians(-3.0)
    return OceanRun(ocean(env), s, seed=4), s


@pytest.mark.parametrize(
    ("depth", "floor", "mode", "has_water"),
    [
        (10.0, FLOOR_M, DvlMode.BOTTOM, True),  # 15 m altitude: both
        (23.0, FLOOR_M, DvlMode.BOTTOM, False),  # 2 m: bottom, no room for the water layer
        (24.7, FLOOR_M, DvlMode.NONE, False),  # 0.3 m: below the minimum altitude
        (10.0, 60.0, DvlMode.WATER, True),  # 50 m: beyond bottom-track range
        (10.0, None, DvlMode.WATER, True),  # bottomless
        (0.2, FLOOR_M, DvlMode.NONE, False),  # at the surface: the beams are in bubbles
    ],
)
def test_mode_follows_altitude_and_depth(tmp_path, depth, floor, mode, has_water):
    run, _ = run_at(tmp_path, depth=depth, floor=floor)
    assert DvlMode(int(run.world[W_DVL_MODE])) is mode, f"at depth {depth} m over {floor} m"
    assert bool(run.world[W_HAS_WT]) is has_water
    assert (Health.DVL_BOTTOM in run.health) is (mode is DvlMode.BOTTOM)
    if mode is DvlMode.BOTTOM:
        assert run.world[W_ALT] == pytest.approx(floor - depth), "want the altitude reading"
    else:
        assert math.isnan(run.world[W_ALT])


def test_bottom_track_is_over_ground_and_water_track_through_the_water(tmp_path):
    current = "[current]\nspeed_m_s = 0.3\ntoward_deg = 120.0\n"
    run, s = run_at(tmp_path, depth=10.0, current=current, scale_sd_frac=0.01)
    k = 1.0 + run.world[W_DVL_SCALE]
    assert run.world[W_DVL_SCALE] != 0.0, "want a scale error drawn"
    vc = run.current_ned
    body_c = np.array(ned_to_body(s, vc[0], vc[1], vc[2]))
    nu = s[I_U : I_W + 1]
    np.testing.assert_allclose(run.world[W_VBT : W_VBT + 3], k * nu, atol=VEL_TOL_M_S)
    np.testing.assert_allclose(run.world[W_VWT : W_VWT + 3], k * (nu - body_c), atol=VEL_TOL_M_S)
    assert s[I_PSI] == 0.4


def test_ping_noise_has_its_sd(tmp_path):
    dvl = {**DVL, "rate_hz": 100.0, "bottom_sd_m_s": 0.01}
    env = environment(tmp_path, f"[seafloor]\ndepth_m = {FLOOR_M}\n" + sensors_toml(dvl=dvl))
    s = state(depth=10.0)
    run = OceanRun(ocean(env), s, seed=9)
    v = np.empty(20_000)
    for k in range(v.size):
        run.step(s.copy())
        v[k] = run.world[W_VBT + 1]
    assert v.std() == pytest.approx(0.01, rel=0.05)
