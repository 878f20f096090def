"""Environment files: the default changes nothing, the shipped example loads, errors name keys."""

from __future__ import annotations

import math

import pytest

from sitl.ocean import EnvironmentFileError, load_environment, resolve, shipped
from sitl.ocean.environment import Environment
from tests.sitl.ocean.harness import QUIET_SENSORS, environment


def test_no_file_and_an_empty_file_are_the_default(tmp_path):
    assert load_environment(None) == Environment()
    assert load_environment(None).is_default
    empty = environment(tmp_path, "")
    assert empty.is_default, "want an empty file to change nothing"
    still = environment(tmp_path, "[current]\nspeed_m_s = 0.0\n")
    assert still.is_default, "want zero current to count as still water"


def test_any_section_makes_it_non_default(tmp_path):
    for text in ("[seafloor]\ndepth_m = 20\n", "[water]\nkind = 'fresh'\n", QUIET_SENSORS,
                 "[current]\nspeed_m_s = 0.1\n"):  # fmt: skip
        assert not environment(tmp_path, text).is_default, f"want non-default for {text!r}"


def test_the_shipped_coastal_survey_loads_by_name():
    assert resolve("coastal_survey") == shipped("coastal_survey")
    env = load_environment("coastal_survey")
    assert env.seafloor is not None
    assert env.seafloor.depth == 25.0
    assert env.water is not None
    assert env.water.density == 1025.0
    assert env.current is not None
    assert env.current.tide is not None
    assert env.current.tide.period == pytest.approx(12.42 * 3600.0)
    assert env.sensors is not None
    assert env.sensors.dvl is not None
    assert env.sensors.gps is not None
    assert env.sensors.usbl is None
    assert env.sensors.compass.deviation == pytest.approx(math.radians(0.6))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[curent]\n", "unknown section 'curent'"),
        ("[current]\nspeed = 1\n", "unknown key 'current.speed'"),
        ("[current.tide]\namplitude = 0.3\n", "unknown key 'current.tide.amplitude'"),
        ("[sensors.depth]\nrate_hz = 1\nnoise_sd_m = 0\n", "missing table 'sensors.ahrs'"),
        ("[sensors.sonar]\n", "unknown key 'sensors.sonar'"),
        ("[meta]\nname = 3\n", "meta.name: expected a string"),
        ("[water]\nkind = 'brackish'\n", 'water.kind: expected "fresh" or "salt"'),
        ("[water]\ndensity_kg_m3 = 1300\n", "water.density_kg_m3: must be <= 1100"),
        ("[seafloor]\ndepth_m = 20\ngrid = 'x.csv'\n", "give either depth_m or grid"),
        ("current = 3\n", "'current' must be a table"),
        ("[current\n", "not valid TOML"),
    ],
)
def test_bad_files_name_the_file_and_the_key_path(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(EnvironmentFileError) as info:
        load_environment(path)
    assert str(path) in str(info.value), f"want the file named in {info.value}"
    assert message in str(info.value), f"want {message!r} in {info.value}"


def test_a_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(EnvironmentFileError, match="cannot read environment file"):
        load_environment(tmp_path / "nope.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe[current]")  # not UTF-8: no traceback
    with pytest.raises(EnvironmentFileError, match=r"bin\.toml: not valid TOML: .*utf-8"):
        load_environment(tmp_path / "bin.toml")


def test_the_shipped_shelf_edge_has_a_grid_and_a_usbl():
    env = load_environment("shelf_edge")
    assert env.seafloor is not None
    assert env.seafloor.grid is not None
    assert env.seafloor.depth_at(-500.0, 0.0) == pytest.approx(20.0)
    assert env.seafloor.depth_at(800.0, 0.0) == pytest.approx(60.0)
    assert env.sensors is not None
    assert env.sensors.usbl is not None
    assert env.sensors.usbl.sd_at(1000.0) == pytest.approx(math.hypot(0.5, 5.0))
