"""The vehicle-file loader: conversions, and a clear error naming the key for each mistake."""

# ruff: noqa: E501  (the table of file edits reads best one per line)

import math
import re
from pathlib import Path

import pytest

from sitl.plant import VehicleFileError, default_vehicle_path, load_params

BASE = default_vehicle_path().read_text()


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "vehicle.toml"
    path.write_text(text)
    return path


def test_default_file_loads_in_si_units() -> None:
    p = load_params()
    assert p.W == 299.0
    assert p.B == 306.0
    assert math.isclose(p.m, 299.0 / 9.81)
    assert math.isclose(p.fin_max, math.radians(13.6))
    assert math.isclose(p.fin_rate_max, math.radians(60.0))
    assert p.r_g == (0.0, 0.0, 0.0196)
    assert p.hydro["Y_vv"] == -1310.0
    assert p.hydro["Z_ww"] == -131.0
    assert p.torque_enabled is False


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("X_uu = { value = -1.62,", "X_uuu = { value = -1.62,", "unknown key 'hydrodynamics.X_uuu'"),
        ('W = { value = 299.0, unit = "N"', 'W = { value = nan, unit = "N"', "mass.W.value: must be finite"),
        ('B = { value = 306.0, unit = "N"', 'B = { value = inf, unit = "N"', "mass.B.value: must be finite"),
        ('Ixx = { value = 0.177, unit = "kg*m^2"', 'Ixx = { value = 0.177, unit = "kg*m2"', "mass.Ixx.unit: expected"),
        ('max_angle = { value = 13.6, unit = "deg"', 'max_angle = { value = 13.6, unit = "grad"', "fins.max_angle.unit"),
        ('g = { value = 9.81,', 'g = { value = "9.81",', "environment.g.value: expected a number"),
        ("torque_enabled = false", "torque_enabled = 0", "propeller.torque_enabled: expected true or false"),
        ('rho = { value = 1030.0, unit = "kg/m^3", source = "DSTO" }', 'rho = { value = 1030.0, unit = "kg/m^3", sauce = "x" }', "unknown field 'environment.rho.sauce'"),
        ("[engine]", "[engines]", "unknown section 'engines'"),
        ('diameter = { value = 0.191,', 'diameter = { value = -0.191,', "geometry.diameter: must be positive"),
    ],
)  # fmt: skip
def test_bad_keys_are_rejected_with_their_path(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    assert old in BASE, old
    path = _write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(VehicleFileError, match=re.escape(message)) as info:
        load_params(path)
    assert str(path) in str(info.value)


def test_missing_key_is_named(tmp_path: Path) -> None:
    text = "\n".join(line for line in BASE.splitlines() if not line.startswith("N_uudr"))
    with pytest.raises(VehicleFileError, match=re.escape("missing key 'hydrodynamics.N_uudr'")):
        load_params(_write(tmp_path, text))


def test_degrees_and_radians_are_both_understood(tmp_path: Path) -> None:
    text = BASE.replace(
        'max_angle = { value = 13.6, unit = "deg"', 'max_angle = { value = 0.2373648, unit = "rad"'
    )
    assert math.isclose(load_params(_write(tmp_path, text)).fin_max, 0.2373648)


def test_unreadable_and_malformed_files_give_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(VehicleFileError, match="cannot read vehicle file"):
        load_params(tmp_path / "nope.toml")
    with pytest.raises(VehicleFileError, match="not valid TOML"):
        load_params(_write(tmp_path, "[mass\nW = 1"))
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe[mass]")  # not UTF-8: no traceback
    with pytest.raises(VehicleFileError, match=r"bin\.toml: not valid TOML: .*utf-8"):
        load_params(tmp_path / "bin.toml")


def test_scaled_copy_changes_only_what_it_says() -> None:
    p = load_params()
    s = p.scaled(hydro=0.8, mass=1.1)
    assert math.isclose(s.hydro["M_uw"], 0.8 * p.hydro["M_uw"])
    assert math.isclose(s.Iyy, 1.1 * p.Iyy)
    assert math.isclose(s.m, 1.1 * p.m)
    assert s.B == p.B
    assert s.W == p.W
    assert p.hydro["M_uw"] == 24.0  # the original is untouched
