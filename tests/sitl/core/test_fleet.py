"""sitl/core/fleet.py: K vehicles in their oceans in one compiled call equal K Simulations."""

from __future__ import annotations

import math

import numpy as np
import pytest

import autopilot as ap
from autopilot.layout import pack_setpoint
from autopilot.state import I_Z
from sitl.core import BottomContact, SimConfig, Simulation, load_battery
from sitl.core.fleet import FLEET_BLOCK, STOP_CONTACT, STOP_NONE, STOP_SHALLOW, Fleet, plant_in
from sitl.geo import DEFAULT_HOME
from sitl.ocean import Ocean, load_environment
from sitl.plant import VehicleModel, load_vehicle

DT_S = 0.01
EQUAL_TOL = 1e-12  # absolute, in each entry's unit (m, rad, m/s, rpm)
STEPS = 700
SMALL_BLOCK = 64  # noise blocks that run out every few steps: refills between the calls


@pytest.fixture(scope="module")
def nominal() -> VehicleModel:
    return load_vehicle()


def _cases(nominal):
    """(plant, environment name, seed, start state, setpoint) per vehicle."""
    p = nominal.params
    sp = ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING,
                     speed_mode=ap.SpeedMode.SPEED, depth=12.0, heading=1.0, speed=1.6)  # fmt: skip
    manual = ap.Setpoint(delta_s=0.05, delta_r=-0.1, rpm=1800.0)
    start = nominal.initial_state(depth_m=8.0, u_m_s=1.5, heading_rad=0.5)
    return [
        (VehicleModel(p.scaled(hydro=1.1, mass=0.95)), "coastal_survey", 11, start, sp),
        (nominal, "shelf_edge", 3, start, manual),
        (VehicleModel(p.scaled(hydro=0.85)), None, 0, start, sp),
        (nominal, "coastal_survey", 12, nominal.initial_state(heading_rad=2.0), sp),
    ]


def _simulation(plant, env, seed, s0, nominal):
    sim = Simulation(SimConfig(home=DEFAULT_HOME, dt=DT_S), model=plant, gains=ap.load_gains(),
                     inversion_model=nominal, battery=load_battery(None),
                     environment=load_environment(env), seed=seed, initial_state=s0)  # fmt: skip
    sim.arm()
    return sim


def _fleet(nominal, cases, *, block=FLEET_BLOCK):
    fleet = Fleet([nominal] * len(cases), gains=ap.load_gains(), dt=DT_S, block=block)
    for i, (plant, env, seed, s0, sp) in enumerate(cases):
        ocean = Ocean(environment=load_environment(env), vehicle=plant.params, dt=DT_S)
        fleet.reset(i, s0, plant=plant_in(ocean, plant), inversion=nominal, ocean=ocean,
                    seed=seed)  # fmt: skip
        fleet.batch.setpoint[i] = pack_setpoint(sp)
    return fleet


def _drive(sim, sp):
    """Put a Simulation on the same setpoint through its own commands."""
    if sp.pitch_mode is ap.PitchMode.MANUAL:
        assert sim.set_actuators(sp.delta_s, sp.delta_r, sp.rpm).ok
        return
    sim.set_mode("GUIDED")
    sim.set_depth(sp.depth)
    sim.set_heading(sp.heading)
    sim.set_speed(sp.speed)


@pytest.mark.parametrize("block", [FLEET_BLOCK, SMALL_BLOCK])
def test_fleet_equals_k_simulations_with_oceans_dispersions_and_seeds(nominal, block):
    cases = _cases(nominal)
    fleet = _fleet(nominal, cases, block=block)
    sims = [_simulation(plant, env, seed, s0, nominal) for plant, env, seed, s0, _ in cases]
    for sim, case in zip(sims, cases, strict=True):
        _drive(sim, case[4])
        assert np.array_equal(fleet.batch.setpoint[sims.index(sim)],
                              pack_setpoint(sim.logic.current_setpoint()))  # fmt: skip
    for chunk in (1, 9, 90, STEPS - 100):
        fleet.step(chunk)
        for sim in sims:
            sim.step(chunk)
        for i, sim in enumerate(sims):
            t = sim.t
            ds = np.max(np.abs(fleet.batch.state[i] - sim.state))
            de = np.max(np.abs(fleet.est[i, : sim.state.size] - sim.measurement))
            assert ds <= EQUAL_TOL, f"vehicle {i}: state off by {ds:.3g} at t={t:.2f} s"
            assert de <= EQUAL_TOL, f"vehicle {i}: estimate off by {de:.3g} at t={t:.2f} s"
            dc = np.max(np.abs(fleet.current_ned()[i] - sim.current_ned))
            assert dc <= EQUAL_TOL, f"vehicle {i}: current off by {dc:.3g} at t={t:.2f} s"
    assert np.all(fleet.stop == STOP_NONE)
    assert np.all(fleet.batch.fault == 0)
    assert fleet.runs[2] is None
    assert fleet.runs[0] is not None
    nav = fleet.runs[0].nav()
    assert nav.depth == fleet.est[0, I_Z], "the run reads the fleet's row"


def test_bottom_contact_and_the_depth_floor_stop_a_vehicle_at_the_simulations_step(nominal):
    dive = ap.Setpoint(delta_s=0.2, rpm=3000.0)  # nose down hard: into the 25 m floor
    rise = ap.Setpoint(delta_s=-0.2, rpm=3000.0)  # nose up: toward the surface
    start = nominal.initial_state(depth_m=20.0, u_m_s=2.0)
    cases = [(nominal, "coastal_survey", 5, start, dive), (nominal, None, 0, start, rise)]
    fleet = _fleet(nominal, cases)
    fleet.z_min[1] = 15.0
    fleet.step(6000)
    assert list(fleet.stop) == [STOP_CONTACT, STOP_SHALLOW], f"got stop codes {fleet.stop}"
    sims = [_simulation(plant, env, seed, s0, nominal) for plant, env, seed, s0, _ in cases]
    contact_k = shallow_k = None
    for k in range(1, 6001):
        for sim, case in zip(sims, cases, strict=True):
            if k == 1:
                _drive(sim, case[4])
        if contact_k is None and any(isinstance(e, BottomContact) for e in sims[0].step(1)):
            contact_k = k
        if shallow_k is None:
            sims[1].step(1)
            if sims[1].state[I_Z] < 15.0:
                shallow_k = k
        if contact_k and shallow_k:
            break
    assert (int(fleet.batch.steps[0]), int(fleet.batch.steps[1])) == (contact_k, shallow_k), (
        f"want the fleet to stop at steps {(contact_k, shallow_k)} got {fleet.batch.steps}"
    )
    before = fleet.batch.state.copy()
    fleet.step(10)
    assert np.array_equal(fleet.batch.state, before), "stopped vehicles do not move"


def test_bad_arguments_are_clear_errors(nominal):
    with pytest.raises(ValueError, match="block"):
        Fleet([nominal], gains=ap.load_gains(), dt=DT_S, block=8)
    fleet = Fleet([nominal], gains=ap.load_gains(), dt=DT_S)
    with pytest.raises(ValueError, match="integer >= 0"):
        fleet.step(-1)
    with pytest.raises(ValueError, match="integer >= 0"):
        fleet.step(math.pi)  # type: ignore[arg-type]


def test_plant_in_changes_the_plant_only_in_other_water(nominal):
    still = Ocean(environment=load_environment(None), vehicle=nominal.params, dt=DT_S)
    assert plant_in(still, nominal) is nominal
    salt = Ocean(environment=load_environment("coastal_survey"), vehicle=nominal.params, dt=DT_S)
    wet = plant_in(salt, nominal)
    assert wet.params.rho == salt.vehicle_in_water.rho != nominal.params.rho, (
        f"want the plant in 1025 kg/m^3 water got {wet.params.rho}"
    )
