"""GPS: no fix under water, a fix after the time to first fix at the surface, GM error."""

from __future__ import annotations

import numpy as np
import pytest

from sitl.ocean import Events, Health, OceanRun
from sitl.ocean.layout import W_GPS_FIX, W_GPS_POS
from tests.sitl.ocean.harness import GPS, environment, glide, ocean, sensors_toml, state

FLOAT_DEPTH_M = 0.085  # the REMUS floats with its CB this deep (antenna 3.5 cm above water)
TTFF_S = GPS["time_to_fix_s"]


def gps_run(tmp_path, depth, **gps):
    env = environment(tmp_path, sensors_toml(gps={**GPS, **gps}))
    return OceanRun(ocean(env), state(depth=depth, u=0.0), seed=3)


def test_launched_at_the_surface_it_has_a_fix_and_loses_it_when_submerged(tmp_path):
    run = gps_run(tmp_path, FLOAT_DEPTH_M)
    assert Health.GPS in run.health
    assert Events.GPS_FIX in run.events
    glide(run, state(depth=0.5, u=0.0), 101)  # 1 s later: the next epoch sees water
    assert run.world[W_GPS_FIX] == 0.0
    assert Health.GPS not in run.health


def test_after_surfacing_the_first_fix_comes_after_the_time_to_first_fix(tmp_path):
    run = gps_run(tmp_path, 5.0)
    assert run.world[W_GPS_FIX] == 0.0, "want no fix at 5 m"
    _, est = glide(run, state(depth=FLOAT_DEPTH_M, u=0.0), round((TTFF_S + 5.0) / 0.01))
    fixes = np.nonzero(est[:, -1].astype(int) & int(Events.GPS_FIX))[0]
    assert fixes.size, "want a fix after surfacing"
    t_first = (fixes[0] + 1) * 0.01
    assert t_first == pytest.approx(TTFF_S, abs=1.0 + 1e-9), f"want TTFF {TTFF_S} s got {t_first}"


def test_position_error_has_its_sd(tmp_path):
    env = environment(tmp_path, sensors_toml(gps={**GPS, "horizontal_sd_m": 2.0}))
    oc = ocean(env)
    errs = [OceanRun(oc, state(depth=FLOAT_DEPTH_M, north=5.0), seed=seed).world[W_GPS_POS] - 5.0
            for seed in range(400)]  # fmt: skip
    assert np.std(errs) == pytest.approx(2.0, rel=0.15)
