"""What each dispersion target sets in a run's setup."""

from __future__ import annotations

import math

import pytest

import autopilot as ap
from autopilot.gains import PARAMS
from ground.campaign.targets import Base, setup, target
from sitl.core import DEFAULT_HOME, load_battery
from sitl.ocean import Environment, load_environment
from sitl.plant import load_params
from sitl.plant.params import ADDED_MASS

REL = 1e-12


@pytest.fixture(scope="module")
def base() -> Base:
    return Base(vehicle=load_params(), battery=load_battery(None), gains=ap.load_gains(),
                environment=Environment(), home=DEFAULT_HOME)  # fmt: skip


def test_hydro_and_mass_scale_the_plant_as_the_model_error_study_does(base: Base) -> None:
    run = setup(base, {"plant.hydro": 1.2, "plant.mass": 0.9}, seed=1)
    want = base.vehicle.scaled(hydro=1.2, mass=0.9)
    assert dict(run.plant.hydro) == pytest.approx(dict(want.hydro), rel=REL)
    assert run.plant.m == pytest.approx(0.9 * base.vehicle.m, rel=REL)
    assert (run.plant.W, run.plant.B) == (base.vehicle.W, base.vehicle.B), "W and B are kept"
    some_added = next(iter(ADDED_MASS))
    assert run.plant.hydro[some_added] == pytest.approx(
        1.2 * 0.9 * base.vehicle.hydro[some_added], rel=REL
    )
    assert run.inversion is base.vehicle


def test_one_coefficient_and_one_number(base: Base) -> None:
    run = setup(base, {"plant.M_q": 1.5, "plant.B": 1.01}, seed=1)
    for key, value in run.plant.hydro.items():
        factor = 1.5 if key == "M_q" else 1.0
        assert value == pytest.approx(factor * base.vehicle.hydro[key], rel=REL), key
    assert pytest.approx(1.01 * base.vehicle.B, rel=REL) == run.plant.B


def test_gains_by_parameter_or_field_name_in_the_wire_unit(base: Base) -> None:
    by_param = setup(base, {"gains.NDI_HDG_K1": 1.5, "gains.NDI_FIN_MAX": 10.0}, seed=1).gains
    by_field = setup(base, {"gains.heading_k1": 1.5, "gains.fin_max": 10.0}, seed=1).gains
    assert by_param == by_field
    assert by_param.heading_k1 == 1.5
    assert by_param.fin_max == pytest.approx(math.radians(10.0)), "degrees on the wire"


def test_the_current_the_floor_the_water_and_the_start(base: Base) -> None:
    run = setup(base, {
        "environment.current_speed_m_s": 0.25, "environment.current_toward_deg": 90.0,
        "environment.seafloor_depth_m": 30.0, "environment.water_density_kg_m3": 1000.0,
        "initial.heading_deg": 45.0, "initial.depth_m": 2.0,
    }, seed=3)  # fmt: skip
    env = run.environment
    assert env.current is not None
    assert env.current.speed == 0.25
    assert env.current.toward == pytest.approx(math.pi / 2)
    assert env.seafloor is not None
    assert env.seafloor.depth == 30.0
    assert env.water is not None
    assert env.water.density == 1000.0
    assert run.home.heading == pytest.approx(math.pi / 4)
    assert (run.home.lat_deg, run.initial_depth_m, run.seed) == (DEFAULT_HOME.lat_deg, 2.0, 3)


def test_a_current_keeps_the_base_files_tide_and_sensors(base: Base) -> None:
    env = load_environment("coastal_survey")
    flat = Environment(current=None, sensors=env.sensors, seafloor=env.seafloor)
    tidal = Base(vehicle=base.vehicle, battery=None, gains=base.gains, environment=flat,
                 home=DEFAULT_HOME)  # fmt: skip
    run = setup(tidal, {"environment.current_speed_m_s": 0.1}, seed=1)
    assert run.environment.sensors is env.sensors
    assert run.environment.seafloor is env.seafloor


def test_targets_know_their_ranges(base: Base) -> None:
    hydro = target("plant.hydro", base=base)
    assert not hydro.admits(0.0)
    assert hydro.admits(0.5)
    assert not hydro.admits(11.0)
    seed = target("sensors.seed", base=base)
    assert seed.admits(3.0)
    assert not seed.admits(3.5)
    k1 = target("gains.depth_k1", base=base)
    assert (k1.low, k1.high) == (0.0, 10.0)
    assert all(target(f"gains.{p}", base=base).name == f"gains.{p}" for p in PARAMS)
    with pytest.raises(ValueError, match=r"GROUP\.KEY"):
        target("hydro", base=base)
