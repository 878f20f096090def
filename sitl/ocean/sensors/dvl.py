"""Doppler velocity log: bottom track within its altitude window, else water track, else none.

With the altitude a = h - z (seafloor depth minus vehicle depth, m) and the transducer at
least ``min_depth_m`` under the surface (at the surface the beams see air and bubbles):

* **bottom track** when ``bottom_min_altitude_m <= a <= bottom_max_altitude_m``: the body
  velocity over ground ``(1 + s) nu + sd_bt n`` and the altitude ``a + sd_alt n``;
* **water track** when the water below is deep enough for the tracked layer
  (``a >= water_min_altitude_m``; RDI DVLs need the layer's far edge inside 80 % of the range
  to the bottom): the velocity through the water ``(1 + s) (nu - R^T v_c) + sd_wt n``; given
  alongside bottom track when both work (RDI's water-mass layer ping), else alone;
* **nothing** otherwise (too close to the floor, or at the surface).

A dropped ping (probability ``dropout_frac``) leaves the last reading in place: it ages, and
the navigation holds it until it is stale (``sitl.ocean.model.STALE_PERIODS``), as a
navigator holds the last good ensemble; "no track" is a reading of its own.

s ~ N(0, scale_sd^2) is the per-run scale-factor error (the "+-0.2 %" of DVL data sheets),
n independent standard normals per ping, nu the true body velocity (FRD).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_U, I_Z
from sitl.ocean.fields import EnvironmentFileError, Field
from sitl.ocean.frames import ned_to_body
from sitl.ocean.layout import (
    DVL_BOTTOM,
    DVL_NONE,
    DVL_WATER,
    Q_ALT_SD,
    Q_BT_MAX,
    Q_BT_MIN,
    Q_BT_SD,
    Q_DVL_DROP,
    Q_DVL_MIN_DEPTH,
    Q_DVL_PERIOD,
    Q_WT_MIN,
    Q_WT_SD,
    R_DVL,
    W_ALT,
    W_DVL_AGE,
    W_DVL_MODE,
    W_DVL_SCALE,
    W_HAS_WT,
    W_VBT,
    W_VWT,
)
from sitl.ocean.sensors.common import draw, dropout_threshold, period_steps, read_sensor

Vec: TypeAlias = npt.NDArray[np.float64]

_SCHEMA = {
    "bottom_min_altitude_m": Field(unit="m", low=0.0),
    "bottom_max_altitude_m": Field(unit="m", positive=True),
    "water_min_altitude_m": Field(unit="m", low=0.0),
    "min_depth_m": Field(unit="m", default=0.3, low=0.0),
    "bottom_sd_m_s": Field(unit="m/s", low=0.0),
    "water_sd_m_s": Field(unit="m/s", low=0.0),
    "altitude_sd_m": Field(unit="m", default=0.0, low=0.0),
    "scale_sd_frac": Field(unit="1", default=0.0, low=0.0, high=0.1),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class DvlSpec:
    """DVL (SI): altitude windows (m), noise sd per ping (m/s, m), per-run scale-error sd."""

    rate_hz: float
    bottom_min_altitude: float
    bottom_max_altitude: float
    water_min_altitude: float
    bottom_sd: float
    water_sd: float
    min_depth: float = 0.3
    altitude_sd: float = 0.0
    scale_sd: float = 0.0
    dropout: float = 0.0


def parse_dvl(table: Mapping[str, Any], *, path: str) -> DvlSpec:
    """Read ``[sensors.dvl]``."""
    v = read_sensor(table, _SCHEMA, path=path)
    if v["bottom_max_altitude_m"] <= v["bottom_min_altitude_m"]:
        raise EnvironmentFileError(
            f"{path}: bottom_max_altitude_m must exceed bottom_min_altitude_m"
        )
    return DvlSpec(
        rate_hz=v["rate_hz"], bottom_min_altitude=v["bottom_min_altitude_m"],
        bottom_max_altitude=v["bottom_max_altitude_m"],
        water_min_altitude=v["water_min_altitude_m"], bottom_sd=v["bottom_sd_m_s"],
        water_sd=v["water_sd_m_s"], min_depth=v["min_depth_m"], altitude_sd=v["altitude_sd_m"],
        scale_sd=v["scale_sd_frac"], dropout=v["dropout_frac"],
    )  # fmt: skip


def pack_dvl(spec: DvlSpec, ps: Vec, *, dt: float) -> None:
    """Write the DVL constants into ``ps`` (plant step ``dt`` in s)."""
    ps[Q_DVL_PERIOD] = period_steps(spec.rate_hz, dt)
    ps[Q_BT_MIN], ps[Q_BT_MAX] = spec.bottom_min_altitude, spec.bottom_max_altitude
    ps[Q_WT_MIN], ps[Q_DVL_MIN_DEPTH] = spec.water_min_altitude, spec.min_depth
    ps[Q_BT_SD], ps[Q_WT_SD], ps[Q_ALT_SD] = spec.bottom_sd, spec.water_sd, spec.altitude_sd
    ps[Q_DVL_DROP] = dropout_threshold(spec.dropout)


def initial_dvl(spec: DvlSpec, world: Vec, z: Vec) -> None:
    """Draw the per-run scale-factor error (``z``: one standard normal of the DVL stream)."""
    world[W_DVL_SCALE] = spec.scale_sd * z[0]


@kernel
def sample_dvl(ps, world, s, vc, floor, noise):  # type: ignore[no-untyped-def]
    """One DVL ping into ``world``; returns the mode (``DVL_NONE/WATER/BOTTOM``), -1 if dropped.

    Args:
        ps: Parameters.
        world: Ocean state (the reading out).
        s: True plant state (body velocity over ground).
        vc: Water velocity at the vehicle (NED, m/s).
        floor: Seafloor depth under the vehicle (m, down).
        noise: The noise matrix (row ``R_DVL``).
    """
    c = draw(world, R_DVL, 8)
    n = noise[R_DVL]
    if n[c + 7] < ps[Q_DVL_DROP]:
        return -1
    alt = floor - s[I_Z]
    mode, has_wt = DVL_NONE, False
    if s[I_Z] >= ps[Q_DVL_MIN_DEPTH]:
        has_wt = alt >= ps[Q_WT_MIN]
        if ps[Q_BT_MIN] <= alt <= ps[Q_BT_MAX]:
            mode = DVL_BOTTOM
        elif has_wt:
            mode = DVL_WATER
    world[W_DVL_MODE], world[W_HAS_WT] = mode, 1.0 if has_wt else 0.0
    world[W_DVL_AGE] = 0.0
    if mode == DVL_NONE:
        world[W_ALT] = math.nan
        return mode
    k = 1.0 + world[W_DVL_SCALE]
    body_c = ned_to_body(s, vc[0], vc[1], vc[2])
    for i in range(3):
        world[W_VBT + i] = k * s[I_U + i] + ps[Q_BT_SD] * n[c + i]
        world[W_VWT + i] = k * (s[I_U + i] - body_c[i]) + ps[Q_WT_SD] * n[c + 3 + i]
    world[W_ALT] = alt + ps[Q_ALT_SD] * n[c + 6] if mode == DVL_BOTTOM else math.nan
    return mode
