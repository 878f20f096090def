"""The per-step kernel: contact events fire once per touchdown, sensors sample on their grid."""

from __future__ import annotations

import numpy as np

from autopilot.state import I_Z
from sitl.ocean import Events, OceanRun
from sitl.ocean.layout import E_EVENTS
from tests.sitl.ocean.harness import DVL, environment, glide, ocean, sensors_toml, state


def test_contact_fires_on_touchdown_and_holds_while_resting(tmp_path):
    env = environment(tmp_path, "[seafloor]\ndepth_m = 20.0\n")
    run = OceanRun(ocean(env), state(depth=19.0, u=0.0), seed=0)
    events = []
    s = state(depth=19.0, u=0.0)
    for _k in range(300):
        s = s.copy()
        s[I_Z] += 0.01  # sinking 1 m/s
        run.step(s)
        events.append(run.events)
        s = run.state
    onsets = [k for k, e in enumerate(events) if Events.CONTACT_ONSET in e]
    assert len(onsets) == 1, f"want one touchdown, got onsets at {onsets}"
    assert all(Events.CONTACT in e for e in events[onsets[0] :]), "want contact while resting"
    assert s[I_Z] < 20.0, "want the hull held on the floor"


def test_sensors_sample_on_the_step_grid_at_their_rates(tmp_path):
    text = "[seafloor]\ndepth_m = 25.0\n" + sensors_toml(dvl={**DVL, "rate_hz": 4.0})
    run = OceanRun(ocean(env := environment(tmp_path, text)), state(), seed=0)
    assert env.sensors is not None
    _, est = glide(run, state(), 1000)
    pings = np.nonzero(est[:, E_EVENTS].astype(int) & int(Events.DVL_SAMPLE))[0] + 1
    assert np.array_equal(pings, np.arange(25, 1001, 25)), "want a ping every 25 steps (4 Hz)"
