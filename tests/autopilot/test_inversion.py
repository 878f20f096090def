"""The inversion model: f and g come from the injected model, and are exact."""

import numpy as np
import pytest

from autopilot.inversion import affine_terms
from sitl.plant import load_vehicle

ABS_TOL = 1e-9  # x_dot units


@pytest.fixture(scope="module")
def model():
    return load_vehicle()


def test_affine_decomposition_reproduces_the_model(model):
    rng = np.random.default_rng(3)
    for _ in range(5):
        s = model.initial_state(depth_m=10.0, u_m_s=3.0)
        s[:6] += rng.normal(0.0, 0.1, 6)
        s[9:12] += rng.normal(0.0, 0.1, 3)
        s[14] = 3000.0
        aff = affine_terms(model, s, with_thrust=True)
        ds, dr, n = 0.1, -0.07, 4200.0
        want = model.derivatives(s, (ds, dr, n))
        got = (np.array(aff.f) + ds * np.array(aff.g_s) + dr * np.array(aff.g_r)
               + (n * n - s[14] ** 2) * np.array(aff.g_n))  # fmt: skip
        err = np.max(np.abs(got - want))
        assert err < ABS_TOL, f"want x_dot within {ABS_TOL} got max error {err}"


def test_autopilot_uses_only_the_injected_model(model):
    calls = []

    class Spy:
        def derivatives(self, x, u):
            calls.append(tuple(u))
            return model.derivatives(x, u)

    s = model.initial_state(depth_m=5.0, u_m_s=2.0)
    aff = affine_terms(Spy(), s)
    assert len(calls) == 3, f"want 3 model evaluations got {len(calls)}"
    assert aff.g_s[4] < 0.0, f"want +delta_s to pitch nose down got {aff.g_s[4]}"
    assert aff.g_r[5] < 0.0, f"want +delta_r to turn to port got {aff.g_r[5]}"
