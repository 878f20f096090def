"""The strict reader of environment-file values: units, conversions, key paths in errors."""

from __future__ import annotations

import math

import pytest

from sitl.ocean.fields import EnvironmentFileError, Field, read_numbers, read_rows, read_string

SCHEMA = {
    "speed_m_s": Field(unit="m/s", low=0.0),
    "toward_deg": Field(unit="deg", default=0.0),
    "period_h": Field(unit="h", positive=True, default=12.42),
    "walk_deg_h_rt_h": Field(unit="deg/h/sqrt(h)", default=0.0),
}
NONE = frozenset()


def test_bare_numbers_and_tables_convert_to_si():
    got = read_numbers(
        {"speed_m_s": 0.3, "toward_deg": {"value": 90, "unit": "deg", "source": "X", "note": "y"},
         "walk_deg_h_rt_h": 60.0},
        SCHEMA, path="current", other=NONE,
    )  # fmt: skip
    assert got["speed_m_s"] == 0.3
    assert got["toward_deg"] == pytest.approx(math.pi / 2)
    assert got["period_h"] == pytest.approx(12.42 * 3600.0), "want the default in seconds"
    # 60 deg/h/sqrt(h) = 1 deg/h per sqrt(minute)... in SI: rad/s per sqrt(s)
    assert got["walk_deg_h_rt_h"] == pytest.approx(math.radians(60.0) / 3600.0 / 60.0)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"speed_m_s": 1.0, "sped": 2.0}, "unknown key 'current.sped'"),
        ({}, "missing key 'current.speed_m_s'"),
        ({"speed_m_s": {"value": 1.0, "unit": "kn"}}, 'current.speed_m_s.unit: expected "m/s"'),
        ({"speed_m_s": {"value": 1, "unit": "m/s", "x": 1}}, "unknown field 'current.speed_m_s.x'"),
        ({"speed_m_s": float("nan")}, "current.speed_m_s: must be finite"),
        ({"speed_m_s": {"value": "x", "unit": "m/s"}}, "current.speed_m_s.value: expected a numb"),
        ({"speed_m_s": True}, "current.speed_m_s: expected a number"),
        ({"speed_m_s": -0.1}, "current.speed_m_s: must be >= 0"),
        ({"speed_m_s": 1.0, "period_h": 0.0}, "current.period_h: must be positive"),
    ],
)  # fmt: skip
def test_bad_values_name_the_key_path(table, message):
    with pytest.raises(EnvironmentFileError, match=message.replace("(", r"\(").replace(".", r"\.")):
        read_numbers(table, SCHEMA, path="current", other=NONE)


def test_strings_and_rows_are_type_checked():
    assert read_string({"kind": "salt"}, "kind", path="water") == "salt"
    assert read_string({}, "kind", path="water") is None
    with pytest.raises(EnvironmentFileError, match=r"water\.kind: expected a string"):
        read_string({"kind": 3}, "kind", path="water")
    assert read_rows({}, "profile", path="current") == []
    with pytest.raises(EnvironmentFileError, match=r"\[\[current.profile\]\]"):
        read_rows({"profile": {"depth_m": 1}}, "profile", path="current")
