"""Seeded noise: one generator per model, keyed by the model's name, drawn in blocks.

Every random number of the ocean comes from here. The run seed makes a
``numpy.random.SeedSequence(seed, spawn_key=(key,))`` per model with ``key`` a fixed hash
(CRC-32) of the model's name (``layout.STREAMS``), so that adding a sensor never shifts
another's noise, and another seed gives other noise everywhere.

Each model consumes a fixed number of standard normals per sample (``layout.WIDTHS``), valid
reading or not, so the numbers a sample uses depend only on (seed, model, sample index): the
same seed gives bit-identical results at any speed-up, load or block size. The normals are
drawn in blocks of ``block`` per model (numpy's Generator, fast in bulk) into one matrix the
compiled kernel reads; the kernel advances a cursor per model and asks for a refill before a
block runs out, and a refill keeps the unread tail, so the stream is seamless.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from sitl.ocean.layout import STREAMS, W_CURSOR, WIDTHS

Vec: TypeAlias = npt.NDArray[np.float64]

#: Default block length (normals per model per refill).
BLOCK = 4096


def stream_key(name: str) -> int:
    """The fixed spawn key of a model's stream (CRC-32 of its name)."""
    return zlib.crc32(name.encode("utf-8"))


def generator(seed: int, name: str) -> np.random.Generator:
    """The generator of one model's noise for a run seed.

    Args:
        seed: Run seed (a non-negative integer).
        name: Model name (``layout.STREAMS``).
    """
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    return np.random.Generator(
        np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(stream_key(name),)))
    )


class NoiseStreams:
    """The per-model standard-normal blocks of one run (the only holder of generators).

    Attributes:
        z: Normals, one row per model (``layout.STREAMS`` order), ``block`` columns; the
            compiled kernel reads row i from column ``world[W_CURSOR + i]`` on.
    """

    def __init__(self, seed: int, *, block: int = BLOCK, names: Sequence[str] = STREAMS) -> None:
        if block < 2 * max(WIDTHS):
            raise ValueError(f"block must hold at least {2 * max(WIDTHS)} normals, got {block}")
        self._gens = [generator(seed, n) for n in names]
        self._block = block
        self.z: Vec = np.empty((len(names), block))
        for i, g in enumerate(self._gens):
            self.z[i] = g.standard_normal(block)

    @property
    def limit(self) -> int:
        """Cursor beyond which a stream must be refilled before its next sample."""
        return self._block - max(WIDTHS)

    def take(self, row: int, n: int, world: Vec) -> Vec:
        """Draw n normals from a stream on the Python side (initial biases), in order.

        Args:
            row: Stream row.
            n: How many (<= the block length).
            world: The run's world state, whose cursor for the row advances.
        """
        c = int(world[W_CURSOR + row])
        if c + n > self._block:
            self.refill_row(row, world)
            c = 0
        world[W_CURSOR + row] = c + n
        return self.z[row, c : c + n].copy()

    def refill(self, mask: int, world: Vec) -> None:
        """Refill the streams whose bit is set in ``mask`` (from the kernel)."""
        for row in range(len(self._gens)):
            if mask >> row & 1:
                self.refill_row(row, world)

    def refill_row(self, row: int, world: Vec) -> None:
        """Keep the unread tail of a row, top it up with fresh normals, reset its cursor."""
        c = int(world[W_CURSOR + row])
        tail = self.z[row, c:].copy()
        self.z[row, : tail.size] = tail
        self.z[row, tail.size :] = self._gens[row].standard_normal(c)
        world[W_CURSOR + row] = 0.0
