"""Gains file loader, run-time changes and the MAVLink parameter mapping."""

import math
from pathlib import Path

import pytest

from autopilot.gains import (
    PARAM_UNITS,
    PARAMS,
    Gains,
    GainsFileError,
    default_gains_path,
    gains_from_params,
    gains_to_params,
    load_gains,
)

REL_TOL = 1e-12  # round trip through wire units, relative


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = default_gains_path().read_text(encoding="utf-8")
    assert old in text, f"want {old!r} in the shipped gains file"
    p = tmp_path / "gains.toml"
    p.write_text(text.replace(old, new, 1), encoding="utf-8")
    return p


def test_shipped_file_loads_and_converts_degrees():
    g = load_gains()
    assert g.fin_max == pytest.approx(math.radians(13.6)), f"want 13.6 deg got {g.fin_max} rad"
    assert g.pitch_max == pytest.approx(math.radians(30.0))
    assert g.depth_max == pytest.approx(100.0)


@pytest.mark.parametrize(
    ("old", "new", "fragment"),
    [
        ("[limits]\n", '[limits]\nbogus = { value = 1.0, unit = "m" }\n', "limits.bogus"),
        ('k3 = { value = 27.0, unit = "1/s^3"', 'k3 = { value = nan, unit = "1/s^3"', "pitch.k3"),
        (
            'fin_max = { value = 13.6, unit = "deg"',
            'fin_max = { value = 13.6, unit = "rad"',
            "limits.fin_max",
        ),
        ("pitch_max = { value = 30.0", "pitch_max = { value = 300.0", "limits.pitch_max"),
        ("[speed]\n", "[sped]\n", "[sped]"),
        ('k2 = { value = 0.25, unit = "1/s^2", note = "integral gain" }\n', "", "depth.k2"),
        ("bump_tau = { value = 0.5,", 'bump_tau = { value = "x",', "inversion.bump_tau"),
    ],
    ids=["unknown", "nonfinite", "unit", "range", "section", "missing", "type"],
)
def test_loader_rejects_bad_files_with_key_path(tmp_path, old, new, fragment):
    p = _edited(tmp_path, old, new)
    with pytest.raises(GainsFileError) as exc:
        load_gains(p)
    assert fragment in str(exc.value), f"want {fragment!r} in the message got {exc.value}"


def test_loader_rejects_unreadable_file(tmp_path):
    with pytest.raises(GainsFileError, match="cannot read"):
        load_gains(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[limits\n", encoding="utf-8")
    with pytest.raises(GainsFileError, match="cannot read"):
        load_gains(bad)


def test_replace_validates():
    g = load_gains()
    g2 = g.replace(depth_k1=0.5)
    assert g2.depth_k1 == 0.5, "want the change applied"
    assert g.depth_k1 != 0.5, "want the original unchanged"
    with pytest.raises(ValueError, match="unknown gain"):
        g.replace(depth_kk=1.0)
    with pytest.raises(ValueError, match="finite"):
        g.replace(pitch_k1=math.inf)
    with pytest.raises(ValueError, match="outside"):
        g.replace(fin_max=math.radians(90.0))


def test_param_names_are_mavlink_sized_and_cover_every_field():
    fields = set(Gains.__dataclass_fields__)
    assert set(PARAMS.values()) == fields, "want one parameter per Gains field"
    assert set(PARAM_UNITS) == set(PARAMS)
    for name in PARAMS:
        assert len(name) <= 16, f"want <= 16 characters got {name}"
        assert name == name.upper(), f"want upper case got {name}"


def test_params_round_trip_in_wire_units():
    g = load_gains()
    wire = gains_to_params(g)
    assert wire["NDI_FIN_MAX"] == pytest.approx(13.6), "want degrees on the wire"
    assert PARAM_UNITS["NDI_FIN_MAX"] == "deg"
    back = gains_from_params(g, wire)
    for f in Gains.__dataclass_fields__:
        want, got = getattr(g, f), getattr(back, f)
        assert got == pytest.approx(want, rel=REL_TOL), f"{f}: want {want} got {got}"
    g2 = gains_from_params(g, {"NDI_PIT_MAX": 20.0})
    assert g2.pitch_max == pytest.approx(math.radians(20.0))


@pytest.mark.parametrize(
    ("params", "fragment"),
    [
        ({"NDI_NOPE": 1.0}, "unknown parameter"),
        ({"NDI_PIT_MAX": 1e6}, "NDI_PIT_MAX"),
        ({"NDI_DEP_K1": math.nan}, "finite"),
    ],
)
def test_params_reject_bad_values(params, fragment):
    with pytest.raises(ValueError, match=fragment):
        gains_from_params(load_gains(), params)


def test_roll_damping_gain_is_a_runtime_parameter():
    g = load_gains()
    assert PARAMS["NDI_YR_ROLL_K"] == "yaw_rate_roll_k"
    assert gains_from_params(g, {"NDI_YR_ROLL_K": 0.0}).yaw_rate_roll_k == 0.0, "want 0 = off"
    with pytest.raises(ValueError, match="NDI_YR_ROLL_K"):
        gains_from_params(g, {"NDI_YR_ROLL_K": 0.6})  # toward G_r + k G_p = 0 (k ~ 2.3)
