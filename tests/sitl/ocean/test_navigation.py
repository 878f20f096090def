"""The navigation filter: Kalman algebra, dead reckoning by source, fixes, current estimate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_N, I_U, I_X, I_Y
from sitl.ocean import Health, OceanRun
from sitl.ocean.layout import (
    E_CURRENT,
    E_POS_SD,
    N_WORLD,
    Q_DT,
    Q_NAV_Q_C,
    W_NAV_DIST,
    W_NAV_P,
    W_NAV_X,
)
from sitl.ocean.model import rpm_speed_gain
from sitl.ocean.navigation import nav_predict, nav_update
from sitl.plant import load_params
from tests.sitl.ocean.harness import DVL, GPS, environment, glide, ocean, sensors_toml, state

ALGEBRA_TOL = 1e-12
FLOOR = "[seafloor]\ndepth_m = 25.0\n"


def filter_world(rng):
    a = rng.standard_normal((4, 4))
    world = np.zeros(N_WORLD)
    world[W_NAV_X : W_NAV_X + 4] = rng.standard_normal(4)
    world[W_NAV_P : W_NAV_P + 16] = (a @ a.T + np.eye(4)).ravel()
    return world


@pytest.mark.parametrize("i0", [0, 2])
def test_update_is_the_kalman_update(i0):
    rng = np.random.default_rng(i0)
    world = filter_world(rng)
    x, p = world[W_NAV_X : W_NAV_X + 4].copy(), world[W_NAV_P : W_NAV_P + 16].reshape(4, 4).copy()
    y, r = rng.standard_normal(2), 0.7
    h = np.zeros((2, 4))
    h[0, i0], h[1, i0 + 1] = 1.0, 1.0
    k = p @ h.T @ np.linalg.inv(h @ p @ h.T + r * np.eye(2))
    nav_update(world, i0, y[0], y[1], r)
    np.testing.assert_allclose(world[W_NAV_X : W_NAV_X + 4], x + k @ y, atol=ALGEBRA_TOL)
    np.testing.assert_allclose(world[W_NAV_P : W_NAV_P + 16].reshape(4, 4), (np.eye(4) - k @ h) @ p,
                               atol=ALGEBRA_TOL)  # fmt: skip


@pytest.mark.parametrize("uses_current", [False, True])
def test_predict_is_f_p_ft_plus_q(uses_current):
    rng = np.random.default_rng(5)
    world, dt, q = filter_world(rng), 0.1, 0.03
    ps = np.zeros(64)
    ps[Q_DT], ps[Q_NAV_Q_C] = dt, 0.002
    x, p = world[W_NAV_X : W_NAV_X + 4].copy(), world[W_NAV_P : W_NAV_P + 16].reshape(4, 4).copy()
    f = np.eye(4)
    if uses_current:
        f[0, 2] = f[1, 3] = dt
    v = np.array([1.2, -0.4])
    nav_predict(ps, world, v, q, uses_current)
    want_x = f @ x + np.r_[v * dt, 0.0, 0.0]
    want_p = f @ p @ f.T + np.diag([q * dt, q * dt, 0.002 * dt, 0.002 * dt])
    np.testing.assert_allclose(world[W_NAV_X : W_NAV_X + 4], want_x, atol=ALGEBRA_TOL)
    np.testing.assert_allclose(
        world[W_NAV_P : W_NAV_P + 16].reshape(4, 4), want_p, atol=ALGEBRA_TOL
    )
    assert world[W_NAV_DIST] == pytest.approx(math.hypot(*(want_x[:2] - x[:2])))


def test_noise_free_bottom_track_dead_reckoning_is_exact(tmp_path):
    env = environment(tmp_path, FLOOR + sensors_toml(dvl=DVL))
    s = state(heading=0.7)
    run = OceanRun(ocean(env), s, seed=0)
    truth, est = glide(run, s, 60_000)  # 600 s, 900 m
    err = np.hypot(est[:, I_X] - truth[:, I_X], est[:, I_Y] - truth[:, I_Y]).max()
    assert err < 1e-6, f"want exact dead reckoning with perfect sensors got {err:.2e} m"


def test_water_track_uses_the_current_learned_in_bottom_lock(tmp_path):
    """Over the shelf the filter learns the current; beyond it (water track) it uses it."""
    np.savetxt(tmp_path / "shelf.csv", [[25.0, 25.0], [25.0, 25.0], [80.0, 80.0], [80.0, 80.0]],
               delimiter=",")  # fmt: skip
    # 25 m deep up to 100 m north, 80 m from 300 m north: bottom lock is lost at 155 m.
    floor = (
        '[seafloor]\ngrid = "shelf.csv"\norigin_north_m = -100.0\norigin_east_m = -1000.0\n'
        "spacing_m = 200.0\n"
    )
    current = "[current]\nspeed_m_s = 0.3\ntoward_deg = 90.0\n"
    dvl = {**DVL, "bottom_sd_m_s": 0.005, "water_sd_m_s": 0.01}
    env = environment(tmp_path, floor + current + sensors_toml(dvl=dvl))
    s = state(heading=0.0)
    run = OceanRun(ocean(env), s, seed=1)
    truth, est = glide(run, s, 30_000)  # 300 s: the altitude passes 30 m at 155 m north
    assert Health.DVL_BOTTOM not in run.health
    assert Health.DVL_WATER in run.health
    c = est[-1, E_CURRENT : E_CURRENT + 2]
    assert c == pytest.approx([0.0, 0.3], abs=0.02), f"want the current estimated got {c}"
    # The truth here moves at u over ground; in water track the filter adds its current to
    # the through-water velocity, which the DVL measures as u - current: the sum is u.
    err = math.hypot(est[-1, I_X] - truth[-1, I_X], est[-1, I_Y] - truth[-1, I_Y])
    assert err < 2.0, (
        f"want < 2 m after 160 s of water track got {err:.2f} m (0.3 m/s x 160 s = 48 m)"
    )


def test_without_a_dvl_it_dead_reckons_on_propeller_rpm(tmp_path):
    env = environment(tmp_path, sensors_toml())
    s = state(u=1.5)
    s[I_N] = 1500.0
    run = OceanRun(ocean(env), s, seed=2)
    assert run.measurement[I_U] == pytest.approx(rpm_speed_gain(load_params()) * 1500.0)
    assert rpm_speed_gain(load_params()) * 1500.0 == pytest.approx(1.544, rel=1e-3)


def test_gps_at_the_surface_pulls_the_estimate_back_and_shrinks_the_uncertainty(tmp_path):
    compass = {"noise_sd_deg": 0.0, "deviation_deg": 3.0, "deviation_phase_deg": 90.0}
    gps = {**GPS, "horizontal_sd_m": 1.0}
    env = environment(tmp_path, FLOOR + sensors_toml(compass=compass, dvl=DVL, gps=gps))
    s = state(depth=10.0)
    run = OceanRun(ocean(env), s, seed=3)
    truth, est = glide(run, s, 40_000)  # 600 m heading north with a 3 deg heading error
    dived = math.hypot(est[-1, I_X] - truth[-1, I_X], est[-1, I_Y] - truth[-1, I_Y])
    sd_dived = est[-1, E_POS_SD]
    assert dived > 5.0, f"want a heading-bias drift to correct, got {dived:.2f} m"
    up = truth[-1].copy()
    up[8], up[I_U] = 0.085, 0.0  # floating, stopped
    truth2, est2 = glide(run, up, round((GPS["time_to_fix_s"] + 20.0) / 0.01))
    surfaced = math.hypot(est2[-1, I_X] - truth2[-1, I_X], est2[-1, I_Y] - truth2[-1, I_Y])
    assert surfaced < 3.0, f"want GPS-level error after the fixes got {surfaced:.2f} m"
    assert est2[-1, E_POS_SD] < sd_dived / 3.0, "want the uncertainty to shrink at the fix"
    assert Health.GPS in run.health


def test_usbl_fixes_bound_the_error_across_the_shelf_edge():
    """shelf_edge: bottom lock is lost over the slope; the late USBL fixes keep the estimate."""
    from sitl.ocean import Events, load_environment

    env = load_environment("shelf_edge")
    s = state(north=-300.0, depth=10.0, heading=0.0)
    run = OceanRun(ocean(env, dt=0.05), s, seed=5)
    truth, est = glide(run, s, round(800.0 / 0.05))  # 1200 m north, to 60 m water
    assert Health.DVL_BOTTOM not in run.health, "want bottom lock lost beyond the edge"
    fixes = int(np.sum(est[:, -1].astype(int) & int(Events.USBL_FIX) != 0))
    assert fixes > 100, f"want about 140 USBL fixes in 800 s got {fixes}"
    err = np.hypot(est[:, I_X] - truth[:, I_X], est[:, I_Y] - truth[:, I_Y])
    sd_far = math.hypot(0.5, 0.005 * 900.0)  # per axis at the far end
    assert err[-2000:].max() < 4.0 * sd_far, f"want the error bounded got {err[-2000:].max():.2f} m"
