"""USBL: late fixes (latency + 3 R / c), noise growing with slant range, a range limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.ocean import Events, OceanRun
from sitl.ocean.layout import W_USBL_FIX, W_USBL_SD
from tests.sitl.ocean.harness import environment, glide, ocean, sensors_toml, state

USBL = {"rate_hz": 0.2, "noise_sd_m": 0.5, "range_sd_frac": 0.005, "latency_s": 0.4,
        "transceiver_depth_m": 0.0, "max_range_m": 1000.0}  # fmt: skip
DT_S = 0.01


def usbl_run(tmp_path, *, north, seed=0, **usbl):
    env = environment(tmp_path, sensors_toml(usbl={**USBL, **usbl}))
    return OceanRun(ocean(env), state(north=north, depth=20.0, u=0.0), seed=seed)


def test_the_fix_arrives_late_by_latency_and_three_travel_times(tmp_path):
    north = 600.0
    run = usbl_run(tmp_path, north=north)
    assert Events.USBL_FIX not in run.events, "want the first fix in flight at t = 0"
    _, est = glide(run, state(north=north, depth=20.0, u=0.0), 400)
    hits = np.nonzero(est[:, -1].astype(int) & int(Events.USBL_FIX))[0]
    slant = math.hypot(north, 20.0)
    want = USBL["latency_s"] + 3.0 * slant / 1500.0
    assert hits.size == 1, f"want one fix in 4 s got {hits.size}"
    assert (hits[0] + 1) * DT_S == pytest.approx(want, abs=DT_S), "want latency + 3 R / c"
    assert run.world[W_USBL_SD] == pytest.approx(math.hypot(0.5, 0.005 * slant))


def test_noise_grows_with_range_and_stops_beyond_it(tmp_path):
    oc = ocean(environment(tmp_path, sensors_toml(usbl=USBL)))
    near, far = [], []
    for seed in range(300):
        for north, out in ((100.0, near), (900.0, far)):
            run = OceanRun(oc, state(north=north, depth=20.0, u=0.0), seed=seed)
            out.append(run.world[W_USBL_FIX] - north)
    for north, errs in ((100.0, near), (900.0, far)):
        want = math.hypot(0.5, 0.005 * math.hypot(north, 20.0))
        assert np.std(errs) == pytest.approx(want, rel=0.15), f"at {north} m"
    run = usbl_run(tmp_path, north=1500.0)
    _, est = glide(run, state(north=1500.0, depth=20.0, u=0.0), 1000)
    assert not np.any(est[:, -1].astype(int) & int(Events.USBL_FIX)), "want none beyond range"
