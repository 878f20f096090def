"""Campaigns: thousands of seeded runs of a scenario, on one machine or a Dask cluster.

A campaign file names a scenario (its checks are the pass criteria), a number of runs, a
master seed and dispersions (model factors applied to the plant, gains, the ocean, the
start, the sensor seed). ``remus-ground campaign FILE`` flies every run, headless through
the simulation core (default) or against SITL processes over UDP (``--sitl``), on a local
process pool or Dask, appends one row per run to a Parquet dataset as runs finish, and
writes a summary and an HTML report. Run i's row is a pure function of the file and i.

Modules: ``spec`` (the file), ``distributions`` and ``plan`` (what run i draws), ``targets``
(what a dispersion sets), ``host`` (the run's vehicle, also as a SITL process),
``inprocess`` (vehicle and client without sockets), ``execute`` (one run to one row),
``metrics`` and ``columns`` (what a row holds), ``bundle`` (the campaign as bytes for
workers), ``results`` (the Parquet dataset), ``backends`` (local pool, Dask), ``progress``,
``summary`` and ``report`` (terminal and HTML), ``cli`` (``remus-ground campaign``).

This package (only this one of ``ground``) imports the simulator: the headless engine is
the simulation core and remus-sitl's MAVLink vehicle.
"""

from __future__ import annotations

from typing import Any

_LAZY = frozenset({"Campaign", "CampaignError", "load_campaign"})


def __getattr__(name: str) -> Any:
    # The simulator (and numba) load on first use: ``remus-ground``'s other commands, which
    # import this package's command line, never pay for it.
    if name in _LAZY:
        from ground.campaign import spec

        return getattr(spec, name)
    raise AttributeError(f"module 'ground.campaign' has no attribute {name!r}")


__all__ = ["Campaign", "CampaignError", "load_campaign"]
