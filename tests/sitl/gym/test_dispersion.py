"""sitl/gym/dispersion.py: per-episode draws from the seed, applied to plant and ocean."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.gym.dispersion import (
    DEFAULT_DISPERSION,
    Choice,
    Dispersion,
    EpisodeDraw,
    Fixed,
    Normal,
    Uniform,
    dispersed_environment,
    dispersed_params,
    dispersed_plant,
    draw,
)  # fmt: skip
from sitl.ocean import load_environment
from sitl.plant import load_vehicle


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed))


def test_draws_are_a_function_of_the_seed_and_within_their_ranges():
    a = [draw(DEFAULT_DISPERSION, _rng(s)) for s in range(50)]
    b = [draw(DEFAULT_DISPERSION, _rng(s)) for s in range(50)]
    assert a == b, "the same seeds draw the same values"
    assert len({d.sensor_seed for d in a}) == 50, "every episode has its own sensor seed"
    for d in a:
        assert 0.8 <= d.hydro < 1.2, f"hydro {d.hydro} outside U(0.8, 1.2)"
        assert 0.9 <= d.mass < 1.1, f"mass {d.mass} outside U(0.9, 1.1)"
        assert d.current_speed_m_s is not None
        assert 0.0 <= d.current_speed_m_s < 0.3
    assert draw(None, _rng(1)) == EpisodeDraw(sensor_seed=draw(None, _rng(1)).sensor_seed)


def test_the_distributions_draw_what_they_say_and_reject_bad_parameters():
    rng = _rng(0)
    assert Fixed(1.5).draw(rng) == 1.5
    assert Choice((0.9, 1.1)).draw(rng) in (0.9, 1.1)
    xs = [Normal(1.0, 0.1).draw(rng) for _ in range(2000)]
    assert abs(np.mean(xs) - 1.0) < 0.01, f"want mean 1.0 (+- 0.01) got {np.mean(xs)}"
    for bad in (lambda: Uniform(2.0, 1.0), lambda: Normal(0.0, -1.0), lambda: Choice(())):
        with pytest.raises(ValueError, match="want"):
            bad()
    with pytest.raises(ValueError, match="together"):
        Dispersion(current_speed_m_s=Fixed(0.1))


def test_model_factors_and_single_coefficients_scale_the_plant_only():
    nominal = load_vehicle()
    d = EpisodeDraw(hydro=1.1, mass=0.9, coefficients={"M_qq": 1.5})
    p = dispersed_params(nominal.params, d)
    h0 = nominal.params.hydro
    assert math.isclose(p.hydro["X_uu"], 1.1 * h0["X_uu"], rel_tol=1e-15)
    assert math.isclose(p.hydro["M_qq"], 1.5 * 1.1 * h0["M_qq"], rel_tol=1e-15)
    assert math.isclose(p.Iyy, 0.9 * nominal.params.Iyy, rel_tol=1e-15)
    assert dispersed_plant(nominal, EpisodeDraw()) is nominal, "nothing dispersed: nominal"
    with pytest.raises(ValueError, match="X_uuu"):
        dispersed_params(nominal.params, EpisodeDraw(coefficients={"X_uuu": 1.0}))


def test_the_current_draw_replaces_the_mean_flow_and_keeps_the_tide():
    env = load_environment("coastal_survey")
    out = dispersed_environment(env, EpisodeDraw(current_speed_m_s=0.2, current_toward_deg=90.0))
    assert out.current is not None
    assert env.current is not None
    assert (out.current.speed, out.current.profile) == (0.2, ())
    assert math.isclose(out.current.toward, math.pi / 2)
    assert out.current.tide == env.current.tide, "the tide stays"
    assert out.sensors == env.sensors, "only the current changes"
    assert dispersed_environment(env, EpisodeDraw()) is env
