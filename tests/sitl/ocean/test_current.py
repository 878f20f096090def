"""The current model: uniform, depth profile, tide with shear, Gauss-Markov statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.ocean.current import (
    CurrentSpec,
    Tide,
    Variation,
    current_ned,
    initial_variation,
    pack_current,
    step_variation,
)

DT_S = 0.01
VEL_TOL_M_S = 1e-12


def velocity(spec: CurrentSpec, *, z=5.0, t=0.0, floor=math.inf, gm=(0.0, 0.0)):
    out = np.empty(3)
    current_ned(pack_current(spec, dt=DT_S), np.array(gm, dtype=float), z, t, floor, out)
    return out


def test_still_water_is_exactly_zero():
    """Exactly 0 (possibly -0.0, which the plant's still-water test treats alike)."""
    got = velocity(CurrentSpec(toward=math.radians(250.0)))
    assert np.all(got == 0.0), f"want exactly zero current got {got}"


def test_uniform_flows_toward_its_direction():
    got = velocity(CurrentSpec(speed=0.3, toward=math.radians(90.0)))
    np.testing.assert_allclose(got, [0.0, 0.3, 0.0], atol=VEL_TOL_M_S)


def test_profile_interpolates_speed_and_direction_along_the_short_arc():
    rows = ((0.0, 0.2, math.radians(350.0)), (10.0, 0.4, math.radians(10.0)))
    spec = CurrentSpec(profile=rows)
    mid = velocity(spec, z=5.0)
    assert math.hypot(mid[0], mid[1]) == pytest.approx(0.3, abs=VEL_TOL_M_S)
    assert math.atan2(mid[1], mid[0]) == pytest.approx(0.0, abs=1e-12), "want north, not south"
    np.testing.assert_allclose(velocity(spec, z=-1.0), velocity(spec, z=0.0), atol=0.0)
    np.testing.assert_allclose(velocity(spec, z=50.0)[:2],
                               [0.4 * math.cos(math.radians(10)), 0.4 * math.sin(math.radians(10))],
                               atol=VEL_TOL_M_S)  # fmt: skip


def test_tide_follows_its_period_phase_and_power_law_shear():
    tide = Tide(amplitude=0.5, period=12.42 * 3600.0, phase=0.0, toward=0.0, shear_exponent=1 / 7)
    spec = CurrentSpec(tide=tide)
    assert velocity(spec, z=0.0, floor=20.0)[0] == pytest.approx(0.5)
    quarter = velocity(spec, z=0.0, t=tide.period / 4.0, floor=20.0)[0]
    assert quarter == pytest.approx(0.0, abs=1e-12), "want slack water a quarter period later"
    ebb = velocity(spec, z=0.0, t=tide.period / 2.0, floor=20.0)[0]
    assert ebb == pytest.approx(-0.5), "want the ebb flowing the other way"
    near_bed = velocity(spec, z=19.0, floor=20.0)[0]
    assert near_bed == pytest.approx(0.5 * (1.0 / 20.0) ** (1 / 7)), "want (h - z)/h ^ 1/7"
    assert velocity(spec, z=19.0)[0] == pytest.approx(0.5), "bottomless: no shear"


#: Gauss-Markov statistics over many steps (400 time constants of the slower process, so the
#: sample sd is within about 5 % of the true one): sd within 10 %, autocorrelation within 0.1.
N_STEPS = 200_000
GM_DT_S = 0.1  # the discretisation is exact at any step
SD_REL_TOL = 0.10
ACF_TOL = 0.1


def test_gauss_markov_variation_has_its_sd_and_time_constant():
    var = Variation(speed_sd=0.05, speed_tau=20.0, toward_sd=math.radians(4.0), toward_tau=50.0)
    spec = CurrentSpec(speed=0.3, toward=0.0, variation=var)
    p = pack_current(spec, dt=GM_DT_S)
    rng = np.random.default_rng(7)
    z = rng.standard_normal((N_STEPS, 2))
    gm = initial_variation(spec, rng.standard_normal(2))
    xs = np.empty((N_STEPS, 2))
    for k in range(N_STEPS):
        step_variation(p, gm, z[k, 0], z[k, 1])
        xs[k] = gm
    assert xs[:, 0].std() == pytest.approx(var.speed_sd, rel=SD_REL_TOL)
    assert xs[:, 1].std() == pytest.approx(var.toward_sd, rel=SD_REL_TOL)
    lag = round(var.speed_tau / GM_DT_S)
    acf = np.corrcoef(xs[:-lag, 0], xs[lag:, 0])[0, 1]
    assert acf == pytest.approx(math.exp(-1.0), abs=ACF_TOL), f"want e^-1 at one tau got {acf:.3f}"
    got = velocity(spec, gm=(0.1, math.radians(90.0)))
    np.testing.assert_allclose(got, [0.0, 0.4, 0.0], atol=1e-12)
