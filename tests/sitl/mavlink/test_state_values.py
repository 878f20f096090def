"""sitl/mavlink/state_values.py: the state-derived telemetry values, frames and units."""

from __future__ import annotations

import math

import numpy as np

from autopilot.state import I_N, I_PSI, I_THETA, I_U, I_W, I_Z
from sitl.mavlink import state_values as sv


def _state(**entries: float) -> list[float]:
    s = [0.0] * 15
    for index, value in entries.items():
        s[{"u": I_U, "w": I_W, "theta": I_THETA, "psi": I_PSI, "z": I_Z, "n": I_N}[index]] = value
    return s


def test_surge_at_heading_east_is_eastward_and_pitch_down_sinks():
    vn, ve, vd = sv.ned_velocity(_state(u=1.5, psi=math.pi / 2))
    assert np.allclose((vn, ve, vd), (0.0, 1.5, 0.0), atol=1e-12), f"got {(vn, ve, vd)}"
    vn, ve, vd = sv.ned_velocity(_state(u=1.0, theta=-math.radians(30)))
    assert math.isclose(vd, 0.5, rel_tol=1e-12), f"want 0.5 m/s down (nose down) got {vd}"


def test_headings_in_centidegrees_wrap_to_0_35999():
    for angle, want in ((0.0, 0), (math.radians(-1.0), 35900), (math.radians(361.0), 100),
                        (math.radians(359.996), 0)):  # fmt: skip
        got = sv.cdeg360(angle)
        assert got == want, f"want {want} cdeg got {got} for {math.degrees(angle):.3f} deg"


def test_vfr_hud_reports_ground_speed_with_the_current_and_throttle_of_max_rpm():
    s = _state(u=1.2, psi=0.0, z=3.0, n=-750.0)
    vn, ve, vd = sv.with_current(sv.ned_velocity(s), 0.3, 0.4)
    air, ground, heading, throttle, alt, climb = sv.vfr_hud_values(s, vn, ve, vd, 0.0, 1500.0)
    assert air == 1.2, f"want the surge as airspeed got {air}"
    assert math.isclose(ground, math.hypot(1.5, 0.4), rel_tol=1e-15), f"got {ground}"
    assert (heading, throttle) == (0, 50), f"want heading 0, 50 % astern got {heading, throttle}"
    assert (alt, climb) == (-3.0, -0.0), f"want 3 m below the datum, level got {alt, climb}"


def test_global_position_int_altitudes_are_mm_and_velocities_cm_s():
    s = _state(u=1.0, psi=math.pi, z=12.3456)
    vn, ve, vd = sv.ned_velocity(s)
    v = sv.global_position_int_values(1000, s, vn, ve, vd, 2.0, 10, 20)
    assert v[3:5] == (-10346, -12346), f"want alt -10346 mm AMSL, rel -12346 mm got {v[3:5]}"
    assert v[5:9] == (-100, 0, 0, 18000), f"want south 1 m/s at 180 deg got {v[5:9]}"


def test_wire_int_rounds_in_range_and_clamps_far_outside_as_compiled_code_can():
    for v in (0.4, -0.6, 2.5, 3.5, -1234567.49, 2.0**40 + 0.5):
        assert sv.wire_int(v) == round(v), f"want round({v}) = {round(v)} got {sv.wire_int(v)}"
    big = int(sv.ROUND_LIMIT)
    for v, want in ((1e40, big), (-1e300, -big), (float(2**63), big)):
        got = sv.wire_int(v)
        assert got == want, f"want {v:g} clamped to {want} got {got}"
        assert -(2**63) <= got < 2**63, f"want inside int64 got {got}"
