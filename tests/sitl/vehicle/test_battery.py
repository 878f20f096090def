"""sitl/vehicle/battery.py: the pack's data, its discharge, the published REMUS 100 endurance."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from sitl.plant import VehicleFileError, default_vehicle_path, load_vehicle
from sitl.vehicle.battery import (
    discharge,
    endurance_h,
    full,
    load_battery,
    propulsion_power,
    terminal_current,
)

#: Published REMUS 100 figures (Hydroid's specification sheet): 1 kWh; 22 h at 3 kn, 8 h at 5 kn.
KNOT_M_S = 0.514444
ENDURANCE_3KN_H, ENDURANCE_5KN_H = 22.0, 8.0
ENDURANCE_TOL = 0.05  # fraction
CRUISE_M_S = 1.5
BASE = default_vehicle_path().read_text()


def _steady_power_w(speed_m_s: float) -> float:
    """Battery power at a steady speed: hotel + thrust (= the model's drag) x speed / eta."""
    model, pack = load_vehicle(), load_battery()
    assert pack is not None
    thrust = model.propeller_thrust(model.rpm_for_speed(speed_m_s))
    return pack.hotel_w + propulsion_power(thrust, speed_m_s, pack.efficiency)


def test_shipped_pack_is_the_remus_100s_1_kwh():
    pack = load_battery()
    assert pack is not None
    assert pack.energy_wh == 1000.0
    assert pack.cells == 8
    assert pack.capacity_ah == pytest.approx(1000.0 / (8 * 3.7))
    assert pack.ocv(1.0) == pytest.approx(8 * 4.2)
    assert pack.ocv(0.0) == pytest.approx(8 * 3.0)
    assert pack.ocv(0.55) == pytest.approx(8 * (3.72 + 3.79) / 2)  # linear between points


@pytest.mark.parametrize(("knots", "want_h"), [(3.0, ENDURANCE_3KN_H), (5.0, ENDURANCE_5KN_H)])
def test_endurance_matches_the_published_figures(knots: float, want_h: float):
    got = endurance_h(load_battery(), _steady_power_w(knots * KNOT_M_S))
    assert got == pytest.approx(want_h, rel=ENDURANCE_TOL), (
        f"want {want_h} h (+-{ENDURANCE_TOL:.0%}) at {knots} kn got {got:.2f} h"
    )


def test_endurance_and_range_at_cruise_speed():
    hours = endurance_h(load_battery(), _steady_power_w(CRUISE_M_S))
    range_km = hours * 3600.0 * CRUISE_M_S / 1000.0
    print(f"\nat {CRUISE_M_S} m/s: {hours:.1f} h, {range_km:.0f} km")
    assert hours == pytest.approx(ENDURANCE_3KN_H, rel=0.1)
    assert range_km == pytest.approx(ENDURANCE_3KN_H * 3.6 * 3 * KNOT_M_S, rel=0.1)


def test_terminal_current_delivers_the_power_asked():
    ocv, r = 30.0, 0.1
    for power in (1.0, 45.0, 500.0):
        i = terminal_current(ocv, power, r)
        assert (ocv - i * r) * i == pytest.approx(power, rel=1e-9)
    assert terminal_current(ocv, 1e6, r) == pytest.approx(ocv / (2 * r))  # beyond max power


def test_discharge_integrates_charge_and_energy():
    pack = load_battery()
    state, power, dt, steps = full(pack), 45.0, 0.1, 36000  # one hour at 45 W
    for _ in range(steps):
        state = discharge(state, power_w=power, params=pack, dt=dt)
    assert state.used_wh == pytest.approx(power * steps * dt / 3600.0, rel=1e-6)
    assert state.used_ah == pytest.approx(state.used_wh / state.voltage_v, rel=0.02)
    assert state.soc(pack) == pytest.approx(1.0 - state.used_ah / pack.capacity_ah)
    assert state.time_remaining_s(pack) == pytest.approx(
        state.remaining_ah(pack) / state.current_a * 3600.0, rel=1e-3)  # fmt: skip


def test_an_empty_pack_delivers_nothing():
    pack = load_battery()
    state = discharge(full(pack, soc=0.0), power_w=100.0, params=pack, dt=1.0)
    assert state.current_a == 0.0
    assert state.used_wh == 0.0


def test_no_battery_section_means_no_pack(tmp_path: Path):
    path = tmp_path / "v.toml"
    path.write_text(re.sub(r"\[battery\].*?(?=\[\[choices\]\])", "", BASE, flags=re.S))
    assert load_battery(path) is None
    load_vehicle(path)  # the plant does not need it


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "hotel_power = { value = 23.6,",
            "hotel_powr = { value = 23.6,",
            "unknown key 'battery.hotel_powr'",
        ),
        (
            'energy = { value = 1000.0, unit = "W*h"',
            'energy = { value = 1000.0, unit = "Wh"',
            "battery.energy.unit",
        ),
        (
            "propulsion_efficiency = { value = 0.272,",
            "propulsion_efficiency = { value = 1.5,",
            "battery.propulsion_efficiency: at most 1",
        ),
        (
            "ocv_soc = { value = [0.0, 0.05, 0.1,",
            "ocv_soc = { value = [0.0, 0.05, 0.04,",
            "battery.ocv_soc: must rise strictly",
        ),
        (
            "nominal_cell_voltage = { value = 3.7,",
            "nominal_cell_voltage = { value = 3.2,",
            "more than 5% off the curve's mean",
        ),
        (
            "cells_series = { value = 8,",
            "cells_series = { value = 7.5,",
            "battery.cells_series: must be a whole number",
        ),
    ],
)
def test_a_bad_battery_section_names_the_key(tmp_path: Path, old: str, new: str, message: str):
    assert old in BASE
    path = tmp_path / "v.toml"
    path.write_text(BASE.replace(old, new, 1))
    with pytest.raises(VehicleFileError, match=re.escape(message)):
        load_battery(path)


def test_curve_value_must_be_numbers(tmp_path: Path):
    path = tmp_path / "v.toml"
    path.write_text(BASE.replace("[3.0, 3.35,", '[3.0, "x",', 1))
    with pytest.raises(VehicleFileError, match=r"battery.ocv_cell_voltage.value\[1\]"):
        load_battery(path)
    assert math.isfinite(load_battery().hotel_w)
