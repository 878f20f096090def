"""Water density: presets, and the vehicle rebuilt for another water."""

from __future__ import annotations

import pytest

from sitl.ocean.water import PRESETS, WaterSpec, vehicle_in_water
from sitl.plant import VehicleModel, load_params
from tests.sitl.ocean.harness import environment

REL_TOL = 1e-12


def test_the_vehicles_own_water_changes_nothing():
    p = load_params()
    assert vehicle_in_water(p, None) is p
    assert vehicle_in_water(p, WaterSpec(density=p.rho)) is p


def test_fresh_water_scales_buoyancy_hydrodynamics_and_thrust_not_mass(tmp_path):
    p = load_params()
    env = environment(tmp_path, '[water]\nkind = "fresh"\n')
    assert env.water is not None
    assert env.water.density == PRESETS["fresh"][0]
    k = env.water.density / p.rho
    q = vehicle_in_water(p, env.water)
    assert q.rho == env.water.density
    assert pytest.approx(p.B * k, rel=REL_TOL) == q.B
    assert (q.W, q.Ixx, q.Iyy, q.Izz, q.m) == (p.W, p.Ixx, p.Iyy, p.Izz, p.m)
    for name in ("X_uu", "X_udot", "Z_wdot", "M_qdot", "N_rr"):
        assert q.hydro[name] == pytest.approx(p.hydro[name] * k, rel=REL_TOL), name
    assert q.thrust_ref == pytest.approx(p.thrust_ref * k, rel=REL_TOL)
    # The REMUS is trimmed for sea water: in fresh water it is heavier than it displaces.
    assert p.B > p.W
    assert q.B < q.W, f"want B {q.B:.1f} N < W {q.W:.1f} N in fresh water"
    # Thrust and drag scale alike: the steady speed at a given rpm is the same.
    assert VehicleModel(q).speed_for_rpm(1500.0) == pytest.approx(
        VehicleModel(p).speed_for_rpm(1500.0), rel=1e-12
    )


def test_explicit_density(tmp_path):
    env = environment(tmp_path, '[water]\ndensity_kg_m3 = { value = 1012.0, unit = "kg/m^3" }\n')
    assert env.water is not None
    assert env.water.density == 1012.0
