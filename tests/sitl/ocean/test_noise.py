"""Seeded noise: per-model streams keyed by name, seamless blocks, independence of block size."""

from __future__ import annotations

import numpy as np
import pytest

from sitl.ocean.layout import N_WORLD, STREAMS, W_CURSOR
from sitl.ocean.noise import NoiseStreams, generator, stream_key


def drain(streams: NoiseStreams, row: int, n: int, width: int) -> np.ndarray:
    world = np.zeros(N_WORLD)
    out = []
    while len(out) < n:
        c = int(world[W_CURSOR + row])
        if c + width > streams.z.shape[1]:
            streams.refill_row(row, world)
            continue
        out.extend(streams.z[row, c : c + width])
        world[W_CURSOR + row] = c + width
    return np.array(out[:n])


def test_same_seed_same_numbers_other_seed_other_numbers():
    a = generator(3, "dvl").standard_normal(5)
    assert np.array_equal(a, generator(3, "dvl").standard_normal(5))
    assert not np.array_equal(a, generator(4, "dvl").standard_normal(5))
    assert not np.array_equal(a, generator(3, "gps").standard_normal(5))


def test_a_model_stream_depends_only_on_seed_and_name():
    """Adding or reordering models never shifts another model's noise."""
    two = NoiseStreams(11, names=("gps", "dvl"))
    full = NoiseStreams(11)
    assert np.array_equal(two.z[1], full.z[STREAMS.index("dvl")])
    assert stream_key("dvl") == stream_key("dvl")
    assert stream_key("dvl") != stream_key("gps")


@pytest.mark.parametrize("width", [2, 3, 9])
def test_refills_are_seamless_so_block_size_does_not_matter(width):
    row = STREAMS.index("ahrs")
    small = drain(NoiseStreams(5, block=32), row, 1000, width)
    large = drain(NoiseStreams(5, block=4096), row, 1000, width)
    assert np.array_equal(small, large), "want the same stream whatever the block size"
    assert np.array_equal(large, generator(5, "ahrs").standard_normal(1000))


def test_bad_seed_and_block():
    with pytest.raises(ValueError, match="seed"):
        generator(-1, "dvl")
    with pytest.raises(ValueError, match="block"):
        NoiseStreams(1, block=4)
