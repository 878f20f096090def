"""Run i of a campaign: its values (a pure function of the campaign and i) and its setup.

``draw_run(campaign, i)`` gives every dispersion's value for run i and the run's seed; the
seeds come from ``numpy.random.SeedSequence(master)``'s children as
:mod:`sitl.dispersions` describes (one stream per dispersion per run), never a
global generator, so the same run is the same on any worker, in any order, at any count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ground.campaign.spec import Campaign
from ground.campaign.targets import RunSetup, setup
from sitl import dispersions as dist

#: The stream the run's own ocean and sensor seed is drawn from (when not dispersed).
SEED_STREAM = "sensors.seed"


@dataclass(frozen=True, slots=True, kw_only=True)
class RunDraw:
    """Run ``index``'s values, in the campaign file's order, and its ocean/sensor seed."""

    index: int
    seed: int
    values: tuple[tuple[str, float], ...]

    def as_dict(self) -> dict[str, float]:
        """The values by dispersion name."""
        return dict(self.values)


def run_seed(master: int, index: int) -> int:
    """Run ``index``'s own seed: 63 bits of its ``sensors.seed`` stream (fits an int64)."""
    state = dist.stream(master, index, SEED_STREAM).generate_state(1, dtype=np.uint64)
    return int(state[0]) >> 1


def draw_run(campaign: Campaign, index: int) -> RunDraw:
    """Every dispersion's value for run ``index`` (0 <= index < campaign.runs).

    Raises:
        IndexError: ``index`` outside the campaign.
    """
    if not 0 <= index < campaign.runs:
        raise IndexError(f"run {index} is not in {campaign.name!r} (runs 0..{campaign.runs - 1})")
    grids = campaign.grid
    sizes = tuple(len(d.distribution.values) for d in grids if isinstance(d.distribution,
                                                                         dist.Grid))  # fmt: skip
    at = dict(zip((d.name for d in grids), dist.grid_point(sizes, index), strict=True))
    values = []
    for d in campaign.dispersions:
        law = d.distribution
        if isinstance(law, dist.Grid):
            value = law.values[at[d.name]]
        else:
            rng = np.random.default_rng(dist.stream(campaign.seed, index, d.name))
            value = dist.draw(law, rng)
        values.append((d.name, float(value)))
    seed = dict(values).get(SEED_STREAM)
    return RunDraw(index=index, seed=int(seed) if seed is not None else run_seed(
        campaign.seed, index), values=tuple(values))  # fmt: skip


def run_setup(campaign: Campaign, run: RunDraw) -> RunSetup:
    """The vehicle, gains, ocean and start of one run.

    Raises:
        ValueError: a drawn value the vehicle, gains or ocean reject.
    """
    return setup(campaign.base, run.as_dict(), seed=run.seed)
