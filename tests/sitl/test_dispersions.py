"""Distributions and the per-run, per-dispersion seed streams."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl import dispersions as dist

DRAWS = 4000
#: Sampling tolerance on a mean: 5 standard errors.
SIGMAS = 5.0


def _draws(law: dist.Distribution, n: int = DRAWS, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([dist.draw(law, rng) for _ in range(n)])


def test_uniform_stays_in_range_and_has_its_mean() -> None:
    x = _draws(dist.Uniform(low=0.8, high=1.2))
    assert 0.8 <= x.min() <= x.max() < 1.2, f"want [0.8, 1.2) got [{x.min()}, {x.max()}]"
    tol = SIGMAS * 0.4 / math.sqrt(12 * DRAWS)
    assert abs(x.mean() - 1.0) < tol, f"want mean 1.0 (± {tol:.4f}) got {x.mean():.4f}"


def test_truncated_normal_stays_in_range_and_matches_the_truncated_mean() -> None:
    law = dist.Normal(mean=0.0, sd=1.0, low=-0.5, high=2.0)
    x = _draws(law)
    assert -0.5 <= x.min() <= x.max() <= 2.0, f"want [-0.5, 2] got [{x.min()}, {x.max()}]"
    # Mean of a normal truncated to [a, b]: (phi(a) - phi(b)) / (Phi(b) - Phi(a)).
    phi = [math.exp(-v * v / 2) / math.sqrt(2 * math.pi) for v in (-0.5, 2.0)]
    want = (phi[0] - phi[1]) / law.mass
    tol = SIGMAS / math.sqrt(DRAWS)
    assert abs(x.mean() - want) < tol, f"want mean {want:.4f} (± {tol:.4f}) got {x.mean():.4f}"


def test_untruncated_normal_has_its_mean_and_sd() -> None:
    x = _draws(dist.Normal(mean=3.0, sd=0.5))
    tol = SIGMAS * 0.5 / math.sqrt(DRAWS)
    assert abs(x.mean() - 3.0) < tol, f"want mean 3 (± {tol:.4f}) got {x.mean():.4f}"
    assert abs(x.std() - 0.5) < 0.05, f"want sd 0.5 (± 0.05) got {x.std():.4f}"


def test_choice_follows_its_weights() -> None:
    x = _draws(dist.Choice(values=(1.0, 2.0), weights=(3.0, 1.0)))
    share = float(np.mean(x == 1.0))
    tol = SIGMAS * math.sqrt(0.75 * 0.25 / DRAWS)
    assert set(np.unique(x)) == {1.0, 2.0}
    assert abs(share - 0.75) < tol, f"want 75 % ones (± {tol:.3f}) got {share:.3f}"


def test_fixed_and_zero_sd_normal_are_constant() -> None:
    assert set(_draws(dist.Fixed(value=7.0), 50)) == {7.0}
    assert set(_draws(dist.Normal(mean=2.0, sd=0.0), 50)) == {2.0}


def test_a_grid_is_not_drawn() -> None:
    with pytest.raises(TypeError, match="grid"):
        dist.draw(dist.Grid(values=(1.0,)), np.random.default_rng(0))


def test_stream_is_the_spawned_child_spawned_again_under_the_name() -> None:
    master, n = 1234, 6
    children = np.random.SeedSequence(master).spawn(n)
    for i, child in enumerate(children):
        via_spawn = np.random.SeedSequence(
            child.entropy, spawn_key=(*child.spawn_key, dist.name_key("x.y"))
        )
        got = dist.stream(master, i, "x.y").generate_state(4)
        want = via_spawn.generate_state(4)
        assert (got == want).all(), f"run {i}: want the spawn(n)[i] child's stream"


def test_streams_differ_by_run_and_by_name() -> None:
    a = dist.stream(1, 0, "plant.hydro").generate_state(2)
    assert not (a == dist.stream(1, 1, "plant.hydro").generate_state(2)).all()
    assert not (a == dist.stream(1, 0, "plant.mass").generate_state(2)).all()
    assert (a == dist.stream(1, 0, "plant.hydro").generate_state(2)).all()


def test_grid_points_cover_the_cartesian_product_then_repeat() -> None:
    sizes = (2, 3)
    points = [dist.grid_point(sizes, i) for i in range(12)]
    assert sorted(points[:6]) == [(a, b) for a in range(2) for b in range(3)]
    assert points[6:] == points[:6]
    assert points[:3] == [(0, 0), (0, 1), (0, 2)], "the last axis changes fastest"
    assert dist.grid_point((), 5) == ()


def test_support_and_values() -> None:
    assert dist.support(dist.Normal(mean=0, sd=1)) == (-math.inf, math.inf)
    assert dist.support(dist.Grid(values=(3.0, 1.0, 2.0))) == (1.0, 3.0)
    assert dist.values_of(dist.Uniform(low=0, high=1)) is None
    assert dist.values_of(dist.Choice(values=(1.0, 2.0))) == (1.0, 2.0)


def test_bad_parameters_are_refused_when_built_from_python():
    """A campaign file is checked key by key first; code building values gets a ValueError."""
    bad = (
        lambda: dist.Uniform(low=2.0, high=1.0), lambda: dist.Normal(mean=0.0, sd=-1.0),
        lambda: dist.Normal(mean=0.0, sd=1.0, low=1.0, high=0.0), lambda: dist.Choice(values=()),
        lambda: dist.Fixed(value=math.nan),
    )  # fmt: skip
    for make in bad:
        with pytest.raises(ValueError, match="want"):
            make()
