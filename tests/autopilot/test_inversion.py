"""The inversion model: f and g come from the injected model, and are exact."""

import numpy as np
import pytest

from autopilot.inversion import affine_terms, affine_terms_generic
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


def _spy(model):
    """A model that records every derivatives() call (and has no fast affine_probe)."""
    calls = []

    class Spy:
        def derivatives(self, x, u):
            calls.append(tuple(u))
            return model.derivatives(x, u)

    return calls, Spy()


def test_autopilot_uses_only_the_injected_model(model):
    calls, spy = _spy(model)
    s = model.initial_state(depth_m=5.0, u_m_s=2.0)
    aff = affine_terms(spy, s)
    assert len(calls) == 3, f"want 3 model evaluations got {len(calls)}"
    assert aff.g_s[4] < 0.0, f"want +delta_s to pitch nose down got {aff.g_s[4]}"
    assert aff.g_r[5] < 0.0, f"want +delta_r to turn to port got {aff.g_r[5]}"


def _random_states(model, n=10):
    rng = np.random.default_rng(11)
    for _ in range(n):
        s = model.initial_state(depth_m=float(rng.uniform(0.0, 20.0)), u_m_s=2.5)
        s[:6] += rng.normal(0.0, 0.2, 6)
        s[9:12] += rng.normal(0.0, 0.2, 3)
        s[14] = float(rng.uniform(-6000.0, 6000.0))
        yield s


@pytest.mark.parametrize("with_thrust", [False, True])
def test_fast_path_equals_the_generic_path_exactly(model, with_thrust):
    from autopilot.inversion import thrust_probe as _thrust_probe

    for s in _random_states(model):
        fast = affine_terms(model, s, with_thrust=with_thrust)
        n_probe = _thrust_probe(float(s[14])) if with_thrust else None
        slow = affine_terms_generic(model, s, n_probe=n_probe)
        for name in ("f", "g_s", "g_r", "g_n"):
            want, got = getattr(slow, name), getattr(fast, name)
            assert got == want, f"want {name} = {want} got {got} at state {s}"


def test_fast_path_is_one_model_call(model):
    calls = []

    class FastSpy:
        def derivatives(self, x, u):
            raise AssertionError("want the fast path only")

        def affine_probe(self, x, n_probe=None):
            calls.append(n_probe)
            return model.affine_probe(x, n_probe)

    s = model.initial_state(depth_m=5.0, u_m_s=2.0)
    aff = affine_terms(FastSpy(), s, with_thrust=True)
    assert len(calls) == 1, f"want 1 model call got {len(calls)}"
    assert aff.g_n is not None, "want the thrust column"
    assert aff.g_n[0] > 0.0, f"want thrust to push ahead got {aff.g_n}"


def test_generic_path_with_thrust_is_four_model_calls(model):
    calls, spy = _spy(model)
    s = model.initial_state(depth_m=5.0, u_m_s=2.0)
    affine_terms(spy, s, with_thrust=True)
    assert len(calls) == 4, f"want 4 model evaluations got {len(calls)}"
