"""The ocean in the core (sitl/core/engine.py): currents, the seafloor, sensors, navigation.

The vehicle steers by what it knows (its navigation estimate, velocities through the water),
the plant moves in the current, the hull stops at the seafloor and the vehicle aborts to the
surface, and a seed makes the noise repeatable.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.angles import ssa
from autopilot.state import I_N, I_PSI, I_X, I_Y, I_Z
from sitl.core import BottomContact, Mode, Notice, simulation
from sitl.ocean import Environment, load_environment
from sitl.ocean.current import CurrentSpec
from sitl.ocean.seafloor import SeafloorSpec

DT_S = 0.01
DEPTH_TOL_M = 0.25
FLOOR_M = 12.0
#: The hull's radius (m): its CB can come no nearer the floor than this, level.
HULL_RADIUS_M = 0.095
FRESH_KG_M3 = 1000.0


def _dive(sim, depth_m: float, heading_deg: float = 0.0) -> None:
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500.0)
    sim.set_depth(depth_m)
    sim.set_heading(math.radians(heading_deg))


def test_the_default_environment_runs_no_ocean():
    sim = simulation(environment=load_environment())
    assert sim.ocean_run is None, "want the default ocean skipped entirely"
    assert np.array_equal(sim.measurement, sim.s)
    assert np.array_equal(sim.current_ned, np.zeros(3))


def test_a_cross_current_carries_the_vehicle_and_depth_still_holds():
    """The autopilot measures velocity through the water, so it holds depth in a current."""
    current = CurrentSpec(speed=0.3, toward=math.radians(90.0))  # flowing east
    sim = simulation(environment=Environment(current=current))
    _dive(sim, 6.0, heading_deg=0.0)
    sim.step(round(120.0 / DT_S))
    s = sim.state
    assert abs(s[I_Z] - 6.0) <= DEPTH_TOL_M, f"want 6 (± {DEPTH_TOL_M}) m got {s[I_Z]:.3f} at t=120"
    heading = math.degrees(ssa(float(s[I_PSI])))
    assert abs(heading) <= 1.0, f"want heading 0 (± 1) deg got {heading:.2f} at t=120"
    assert s[I_Y] > 0.8 * 0.3 * 100.0, f"want carried east ~30 m got {s[I_Y]:.1f} m at t=120"
    assert np.allclose(sim.current_ned[:2], [0.0, 0.3], atol=1e-12)


def test_bottom_contact_stops_the_hull_records_and_aborts_to_the_surface():
    env = Environment(seafloor=SeafloorSpec(depth=FLOOR_M))
    sim = simulation(environment=env)
    _dive(sim, 20.0)  # below the seafloor
    contacts, texts, notices, deepest = [], [], [], 0.0
    for _ in range(round(150.0 / DT_S) // 50):
        for ev in sim.step(50):
            if isinstance(ev, BottomContact):
                contacts.append(ev)
            elif isinstance(ev, Notice):
                texts.append(ev.text)
                notices.append(ev)
        deepest = max(deepest, float(sim.state[I_Z]))
        assert np.isfinite(sim.state).all(), f"want a finite state at t={sim.t:.1f}"
    assert contacts, "want a BottomContact event"
    assert deepest <= FLOOR_M - HULL_RADIUS_M + 0.01, (
        f"want the CB above the floor (<= {FLOOR_M - HULL_RADIUS_M:.3f} m) got {deepest:.3f} m"
    )
    assert any(t.startswith("Bottom contact") for t in texts), texts
    assert sim.mode is Mode.SURFACE, f"want the abort to SURFACE got {sim.mode.name}"
    assert abs(sim.state[I_N]) < 10.0, f"want the propeller stopped got {sim.state[I_N]:.0f} rpm"
    onset = contacts[0].t
    assert sim.state[I_Z] < 2.0, (
        f"want risen to the surface after the abort at t={onset:.1f} got {sim.state[I_Z]:.2f} m "
        f"at t={sim.t:.1f}"
    )
    assert sum("Bottom contact at" in t for t in texts) <= len(contacts), "want no repeats"
    told = [n.t for n in notices if n.text.startswith("Bottom contact")]
    assert told[:2] == [onset, onset], (
        f"want the contact's notices at its time {onset:.2f} s got {told[:2]}"
    )


def test_sensors_make_an_estimate_that_is_not_the_truth_and_a_seed_repeats_it():
    runs = {}
    for seed in (1, 1, 2):
        sim = simulation(environment="coastal_survey", seed=seed)
        _dive(sim, 8.0, heading_deg=45.0)
        sim.step(round(180.0 / DT_S))
        nav = sim.estimate()
        runs.setdefault(seed, []).append((sim.state, nav))
    (s1, n1), (s1b, n1b) = runs[1]
    (_, n2) = runs[2][0]
    assert np.array_equal(s1, s1b), "want the same seed bit-identical"
    assert (n1.north, n1.east) == (n1b.north, n1b.east)
    assert (n1.north, n1.east) != (n2.north, n2.east), "want another seed other noise"
    err = math.hypot(n1.north - s1[I_X], n1.east - s1[I_Y])
    assert 0.0 < err < 25.0, f"want a small non-zero navigation error got {err:.2f} m at t=180"
    assert n1.pos_sd_m > 0.0


def test_fresh_water_changes_the_plant_not_the_autopilots_model():
    from sitl.ocean.water import WaterSpec

    sim = simulation(environment=Environment(water=WaterSpec(density=FRESH_KG_M3)))
    assert sim.model.params.B < sim.inversion_model.params.B, "want less buoyancy in fresh water"
