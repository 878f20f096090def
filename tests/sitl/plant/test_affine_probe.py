"""VehicleModel.affine_probe (the autopilot's fast path) equals the per-probe derivatives."""

import math

import numpy as np
import pytest

from sitl.plant import AttitudeSingularityError, load_vehicle

N_PROBE_RPM = 3100.0


@pytest.fixture(scope="module")
def model():
    return load_vehicle()


def _states(model, n: int = 20) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    out = []
    for _ in range(n):
        s = model.initial_state(depth_m=float(rng.uniform(0.0, 30.0)), u_m_s=2.0)
        s[:6] += rng.normal(0.0, 0.3, 6)
        s[9:12] += rng.normal(0.0, 0.3, 3)
        s[12:14] = rng.uniform(-0.2, 0.2, 2)  # fin states must not enter the probes
        s[14] = float(rng.uniform(-6000.0, 6000.0))
        out.append(s)
    out.append(model.initial_state())  # floating at the surface, at rest
    return out


def test_rows_equal_the_derivatives_at_the_probe_inputs_bit_for_bit(model):
    for s in _states(model):
        n0 = float(s[14])
        got = model.affine_probe(s, N_PROBE_RPM)
        f = model.derivatives(s, (0.0, 0.0, n0))
        want = [
            f,
            model.derivatives(s, (1.0, 0.0, n0)) - f,
            model.derivatives(s, (0.0, 1.0, n0)) - f,
            model.derivatives(s, (0.0, 0.0, N_PROBE_RPM)) - f,
        ]
        for row, w in enumerate(want):
            assert np.array_equal(got[row], w), f"want row {row} = {w} got {got[row]} at state {s}"


def test_without_a_probe_speed_the_thrust_row_is_zero(model):
    s = _states(model, 1)[0]
    got = model.affine_probe(s)
    assert np.array_equal(got[3], np.zeros(12)), f"want zeros got {got[3]}"
    assert np.array_equal(got[:3], model.affine_probe(s, N_PROBE_RPM)[:3])


def test_is_pure_and_returns_a_new_array(model):
    s = _states(model, 1)[0]
    before = s.copy()
    a, b = model.affine_probe(s, N_PROBE_RPM), model.affine_probe(s, N_PROBE_RPM)
    assert a is not b, "want a new array per call"
    assert np.array_equal(a, b), f"want equal results got {a} and {b}"
    assert np.array_equal(s, before), "want the state unchanged"


def test_pitch_guard_and_short_state_fail_loudly(model):
    s = model.initial_state(depth_m=5.0)
    s[10] = math.radians(85.0)
    with pytest.raises(AttitudeSingularityError):
        model.affine_probe(s)
    with pytest.raises(ValueError, match="15 entries"):
        model.affine_probe(np.zeros(12))
