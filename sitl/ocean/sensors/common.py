"""What every sensor model shares: rate on the step grid, dropout, noise draws, reading age."""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping
from typing import Any

from autopilot.jit import kernel
from sitl.ocean.fields import Field, read_numbers
from sitl.ocean.layout import W_CURSOR
from sitl.plant.kinematics import ssa

#: Keys every sensor section has.
COMMON = {
    "rate_hz": Field(unit="Hz", positive=True),
    "dropout_frac": Field(unit="1", default=0.0, low=0.0, high=1.0),
}


def read_sensor(
    table: Mapping[str, Any], schema: Mapping[str, Field], *, path: str
) -> dict[str, float]:
    """Read a sensor section: the common keys plus the sensor's own (SI units)."""
    return read_numbers(table, {**COMMON, **schema}, path=path, other=frozenset())


def period_steps(rate_hz: float, dt: float) -> int:
    """Sample period in whole plant steps (>= 1): the sensor samples where k % period == 0.

    Args:
        rate_hz: Nominal sample rate (Hz).
        dt: Plant step (s).
    """
    return max(1, round(1.0 / (rate_hz * dt)))


def dropout_threshold(fraction: float) -> float:
    """A standard normal below this value drops the sample (probability ``fraction``)."""
    if fraction <= 0.0:
        return -math.inf
    if fraction >= 1.0:
        return math.inf
    return statistics.NormalDist().inv_cdf(fraction)


@kernel
def draw(world, row, width):  # type: ignore[no-untyped-def]
    """Column of the first of ``width`` fresh normals of stream ``row``; advances its cursor."""
    c = int(world[W_CURSOR + row])
    world[W_CURSOR + row] = c + width
    return c


#: The plant's angle wrap (``sitl.plant.kinematics.ssa``, to [-pi, pi)), compiled for kernels.
wrap = kernel(ssa)
