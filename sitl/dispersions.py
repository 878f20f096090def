"""The distributions a dispersion draws from, and how run i draws: its own seeded stream.

One definition for campaigns (``ground.campaign``, from a campaign file) and the Gymnasium
environments (``sitl.gym``, per episode from ``reset(seed=...)``).

Five kinds, as a campaign file writes them (``distribution = "..."``):

=========  ==============================  ==============================================
kind       keys                            a run's value
=========  ==============================  ==============================================
fixed      ``value``                       always ``value``
uniform    ``low``, ``high``               uniform on [low, high)
normal     ``mean``, ``sd`` (``low``,      normal; with low and/or high, truncated to
           ``high`` optional)              [low, high] (inverse CDF of one uniform draw)
choice     ``values`` (``weights``)        one of the values (weights: relative, > 0)
grid       ``values``, or ``low``,         not drawn: the grid dispersions of a campaign
           ``high``, ``count``             form a sweep, run i takes point i % size of
                                           their cartesian product
=========  ==============================  ==============================================

Randomness (the house rule, and the Monte-Carlo trap of one generator shared by workers):
run i's dispersion NAME draws from ``numpy.random.SeedSequence(master, spawn_key=(i,
crc32(NAME)))``, the child ``SeedSequence(master).spawn(n)[i]`` spawned once more under the
dispersion's own key. So a run's values depend only on the master seed, i and the names:
not on the worker, the order runs execute in, or the other dispersions (adding one leaves
every other draw as it was).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

#: Smallest probability mass a truncated normal may keep (below that the truncation, not
#: the normal, decides every draw: use a uniform).
MIN_NORMAL_MASS = 1e-6


@dataclass(frozen=True, slots=True, kw_only=True)
class Fixed:
    """Always the same value."""

    value: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.value):
            raise ValueError(f"Fixed: want a finite value, got {self.value}")


@dataclass(frozen=True, slots=True, kw_only=True)
class Uniform:
    """Uniform on [low, high)."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"Uniform: want finite low <= high, got {self.low}, {self.high}")


@dataclass(frozen=True, slots=True, kw_only=True)
class Normal:
    """Normal (mean, sd), optionally truncated to [low, high]."""

    mean: float
    sd: float
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.sd) and self.sd >= 0.0):
            raise ValueError(f"Normal: want finite mean and sd >= 0, got {self.mean}, {self.sd}")
        if self.low > self.high:
            raise ValueError(f"Normal: want low <= high, got {self.low}, {self.high}")

    @property
    def is_truncated(self) -> bool:
        """Whether low or high is finite."""
        return math.isfinite(self.low) or math.isfinite(self.high)

    @property
    def mass(self) -> float:
        """The probability the untruncated normal falls in [low, high]."""
        dist = NormalDist(self.mean, self.sd)
        return dist.cdf(self.high) - dist.cdf(self.low) if self.sd > 0 else 1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Choice:
    """One of ``values``, with relative ``weights`` (None: equally likely)."""

    values: tuple[float, ...]
    weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not self.values:
            raise ValueError("Choice: want at least one value")


@dataclass(frozen=True, slots=True, kw_only=True)
class Grid:
    """A sweep axis: the campaign runs every combination of its grids' values."""

    values: tuple[float, ...]


Distribution = Fixed | Uniform | Normal | Choice | Grid
#: The kinds a run or an episode draws a value from (a grid is walked, not drawn).
Drawn = Fixed | Uniform | Normal | Choice


def support(dist: Distribution) -> tuple[float, float]:
    """The smallest and largest value ``dist`` can give."""
    if isinstance(dist, Fixed):
        return dist.value, dist.value
    if isinstance(dist, Uniform):
        return dist.low, dist.high
    if isinstance(dist, Normal):
        if dist.sd == 0.0:
            return dist.mean, dist.mean
        return dist.low, dist.high
    return min(dist.values), max(dist.values)


def values_of(dist: Distribution) -> tuple[float, ...] | None:
    """The finite set of values ``dist`` gives (None for the continuous kinds)."""
    if isinstance(dist, Fixed):
        return (dist.value,)
    if isinstance(dist, Choice | Grid):
        return dist.values
    if isinstance(dist, Normal) and dist.sd == 0.0:
        return (dist.mean,)
    return None


def name_key(name: str) -> int:
    """A dispersion's spawn key: CRC-32 of its name (stable across runs and machines)."""
    return zlib.crc32(name.encode("utf-8"))


def stream(master: int, index: int, name: str) -> np.random.SeedSequence:
    """Run ``index``'s seed sequence for the dispersion ``name`` (module docstring)."""
    return np.random.SeedSequence(master, spawn_key=(index, name_key(name)))


def draw(dist: Distribution, rng: np.random.Generator) -> float:
    """One value of a drawn (not grid) distribution.

    Raises:
        TypeError: ``dist`` is a grid (grids are not drawn).
    """
    if isinstance(dist, Fixed):
        return dist.value
    if isinstance(dist, Uniform):
        return float(rng.uniform(dist.low, dist.high))
    if isinstance(dist, Normal):
        return _normal(dist, rng)
    if isinstance(dist, Choice):
        p = None
        if dist.weights is not None:
            w = np.asarray(dist.weights, dtype=np.float64)
            p = w / w.sum()
        return dist.values[int(rng.choice(len(dist.values), p=p))]
    raise TypeError("a grid is not drawn: runs take its points in turn")


def _normal(dist: Normal, rng: np.random.Generator) -> float:
    if dist.sd == 0.0:
        return dist.mean
    if not dist.is_truncated:
        return float(rng.normal(dist.mean, dist.sd))
    # Inverse CDF of one uniform on [F(low), F(high)]: exactly the truncated law, one draw
    # per value whatever the truncation (rejection would draw a varying number).
    nd = NormalDist(dist.mean, dist.sd)
    lo, hi = nd.cdf(dist.low), nd.cdf(dist.high)
    u = float(rng.uniform(lo, hi))
    tiny = 1e-300  # inv_cdf needs 0 < u < 1
    x = nd.inv_cdf(min(max(u, tiny), 1.0 - 1e-16))
    return min(max(x, dist.low), dist.high)


def grid_point(sizes: tuple[int, ...], index: int) -> tuple[int, ...]:
    """Run ``index``'s position on each grid axis (mixed radix, the first axis slowest).

    Run i takes point ``i % prod(sizes)``, so the first ``prod(sizes)`` runs cover the whole
    sweep once and further runs repeat it (with fresh draws of the random dispersions).
    """
    point = index % math.prod(sizes) if sizes else 0
    out = []
    for size in reversed(sizes):
        point, at = divmod(point, size)
        out.append(at)
    return tuple(reversed(out))
