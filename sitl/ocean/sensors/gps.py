"""GPS: fixes only with the antenna out of the water, after a time to first fix; GM error.

The antenna sits ``antenna_height_m`` above the CB; it is out of the water when
``z - h cos(phi) cos(theta) < 0``. The receiver loses lock as soon as the antenna submerges;
after surfacing it needs the antenna continuously above water for ``time_to_fix_s`` (a hot
start: ephemeris still valid after a dive) before it reports fixes again. The position error
is a first-order Gauss-Markov process per axis (stationary sd ``horizontal_sd_m``, correlation
time ``correlation_s``), the usual model of GNSS error (Fossen 2011, sec. 11.4 cites
Gauss-Markov GNSS errors; the error is not white over minutes), stepped at the GPS rate
whether or not there is a fix. A vehicle that starts with its antenna out of the water starts
with a fix (it was launched with one).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_PHI, I_THETA, I_X, I_Y, I_Z
from sitl.ocean.fields import Field
from sitl.ocean.layout import (
    Q_ANTENNA,
    Q_DT,
    Q_GPS_DROP,
    Q_GPS_PERIOD,
    Q_GPS_PHI,
    Q_GPS_Q,
    Q_GPS_SD,
    Q_GPS_TTFF,
    R_GPS,
    W_GPS_ABOVE,
    W_GPS_AGE,
    W_GPS_ERR,
    W_GPS_FIX,
    W_GPS_POS,
)
from sitl.ocean.sensors.common import draw, dropout_threshold, period_steps, read_sensor

Vec: TypeAlias = npt.NDArray[np.float64]

_SCHEMA = {
    "horizontal_sd_m": Field(unit="m", low=0.0),
    "correlation_s": Field(unit="s", default=60.0, positive=True),
    "time_to_fix_s": Field(unit="s", low=0.0),
    "antenna_height_m": Field(unit="m", low=0.0),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class GpsSpec:
    """GPS (SI): error sd per axis (m) and correlation time (s), time to fix (s), antenna (m)."""

    rate_hz: float
    horizontal_sd: float
    time_to_fix: float
    antenna_height: float
    correlation: float = 60.0
    dropout: float = 0.0


def parse_gps(table: Mapping[str, Any], *, path: str) -> GpsSpec:
    """Read ``[sensors.gps]``."""
    v = read_sensor(table, _SCHEMA, path=path)
    return GpsSpec(
        rate_hz=v["rate_hz"], horizontal_sd=v["horizontal_sd_m"], time_to_fix=v["time_to_fix_s"],
        antenna_height=v["antenna_height_m"], correlation=v["correlation_s"],
        dropout=v["dropout_frac"],
    )  # fmt: skip


def pack_gps(spec: GpsSpec, ps: Vec, *, dt: float) -> None:
    """Write the GPS constants into ``ps`` (plant step ``dt`` in s)."""
    period = period_steps(spec.rate_hz, dt)
    phi = math.exp(-period * dt / spec.correlation)
    ps[Q_GPS_PERIOD], ps[Q_GPS_PHI] = period, phi
    ps[Q_GPS_Q] = spec.horizontal_sd * math.sqrt(1.0 - phi * phi)
    ps[Q_GPS_TTFF], ps[Q_ANTENNA] = spec.time_to_fix, spec.antenna_height
    ps[Q_GPS_SD] = spec.horizontal_sd
    ps[Q_GPS_DROP] = dropout_threshold(spec.dropout)


def initial_gps(spec: GpsSpec, world: Vec, z: Vec, s0: Vec) -> None:
    """Draw the stationary error (``z``: two normals); a vehicle launched above water has a fix."""
    world[W_GPS_ERR : W_GPS_ERR + 2] = spec.horizontal_sd * z[0:2]
    is_above = antenna_depth(s0, spec.antenna_height) < 0.0
    world[W_GPS_ABOVE] = spec.time_to_fix if is_above else 0.0


@kernel
def antenna_depth(s, height):  # type: ignore[no-untyped-def]
    """Depth (m, down) of the antenna tip ``height`` m above the CB along the body -z axis."""
    return s[I_Z] - height * math.cos(s[I_PHI]) * math.cos(s[I_THETA])


@kernel
def sample_gps(ps, world, s, noise):  # type: ignore[no-untyped-def]
    """One GPS epoch into ``world``; returns True when it is a fix."""
    c = draw(world, R_GPS, 3)
    n = noise[R_GPS]
    for i in range(2):
        world[W_GPS_ERR + i] = ps[Q_GPS_PHI] * world[W_GPS_ERR + i] + ps[Q_GPS_Q] * n[c + i]
    period_s = ps[Q_GPS_PERIOD] * ps[Q_DT]
    if antenna_depth(s, ps[Q_ANTENNA]) < 0.0:
        world[W_GPS_ABOVE] += period_s
    else:
        world[W_GPS_ABOVE] = 0.0
    # The tolerance absorbs the rounding of summed periods (0.2 s ten times is 1.9999...).
    above = world[W_GPS_ABOVE]
    fix = above > 0.0 and above >= ps[Q_GPS_TTFF] - 1e-9
    fix = fix and not n[c + 2] < ps[Q_GPS_DROP]
    world[W_GPS_FIX] = 1.0 if fix else 0.0
    if fix:
        world[W_GPS_POS] = s[I_X] + world[W_GPS_ERR]
        world[W_GPS_POS + 1] = s[I_Y] + world[W_GPS_ERR + 1]
        world[W_GPS_AGE] = 0.0
    return fix
