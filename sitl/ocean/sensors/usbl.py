"""USBL: acoustic position fixes from a surface transceiver, noise growing with range, late.

A transceiver at a fixed NED position (a ship's pole or a buoy) interrogates the vehicle every
1 / ``rate_hz`` s. With slant range R from the transceiver to the vehicle the fix is

    p_fix = p(t_ping) + sd(R) n,    sd(R) = sqrt(noise_sd^2 + (range_sd_frac R)^2)   per axis

(USBL accuracy is quoted as a fraction of slant range, e.g. 0.5 % RMS for a Trackpoint II+,
above a floor). The vehicle receives it ``latency_s + 3 R / c`` later: the two-way travel of
the interrogation, then the fix sent down by acoustic modem, plus processing. Beyond
``max_range_m`` or on a dropout there is no fix. A fix still in flight when the next ping
goes out is lost (set the interval above the latency).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_X, I_Y, I_Z
from sitl.ocean.fields import Field
from sitl.ocean.layout import (
    Q_SOUND_SPEED,
    Q_TX_D,
    Q_TX_E,
    Q_TX_N,
    Q_USBL_DROP,
    Q_USBL_LATENCY,
    Q_USBL_PERIOD,
    Q_USBL_RANGE,
    Q_USBL_SD0,
    Q_USBL_SD_FRAC,
    R_USBL,
    W_USBL_FIX,
    W_USBL_PENDING,
    W_USBL_SD,
    W_USBL_T_DUE,
)
from sitl.ocean.sensors.common import draw, dropout_threshold, period_steps, read_sensor

Vec: TypeAlias = npt.NDArray[np.float64]

_SCHEMA = {
    "transceiver_north_m": Field(unit="m", default=0.0),
    "transceiver_east_m": Field(unit="m", default=0.0),
    "transceiver_depth_m": Field(unit="m", default=2.0),
    "noise_sd_m": Field(unit="m", low=0.0),
    "range_sd_frac": Field(unit="1", default=0.0, low=0.0, high=0.1),
    "latency_s": Field(unit="s", default=0.5, low=0.0),
    "sound_speed_m_s": Field(unit="m/s", default=1500.0, low=1400.0, high=1600.0),
    "max_range_m": Field(unit="m", default=1000.0, positive=True),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class UsblSpec:
    """USBL (SI): transceiver NED position (m), noise floor (m) and range fraction, timing."""

    rate_hz: float
    noise_sd: float
    transceiver: tuple[float, float, float] = (0.0, 0.0, 2.0)
    range_sd_frac: float = 0.0
    latency: float = 0.5
    sound_speed: float = 1500.0
    max_range: float = 1000.0
    dropout: float = 0.0

    def sd_at(self, slant_range_m: float) -> float:
        """Per-axis fix sd (m) at a slant range (m)."""
        return math.hypot(self.noise_sd, self.range_sd_frac * slant_range_m)


def parse_usbl(table: Mapping[str, Any], *, path: str) -> UsblSpec:
    """Read ``[sensors.usbl]``."""
    v = read_sensor(table, _SCHEMA, path=path)
    tx = (v["transceiver_north_m"], v["transceiver_east_m"], v["transceiver_depth_m"])
    return UsblSpec(
        rate_hz=v["rate_hz"], noise_sd=v["noise_sd_m"], transceiver=tx,
        range_sd_frac=v["range_sd_frac"], latency=v["latency_s"],
        sound_speed=v["sound_speed_m_s"], max_range=v["max_range_m"], dropout=v["dropout_frac"],
    )  # fmt: skip


def pack_usbl(spec: UsblSpec, ps: Vec, *, dt: float) -> None:
    """Write the USBL constants into ``ps`` (plant step ``dt`` in s)."""
    ps[Q_USBL_PERIOD] = period_steps(spec.rate_hz, dt)
    ps[Q_TX_N], ps[Q_TX_E], ps[Q_TX_D] = spec.transceiver
    ps[Q_USBL_SD0], ps[Q_USBL_SD_FRAC] = spec.noise_sd, spec.range_sd_frac
    ps[Q_USBL_LATENCY], ps[Q_SOUND_SPEED] = spec.latency, spec.sound_speed
    ps[Q_USBL_RANGE], ps[Q_USBL_DROP] = spec.max_range, dropout_threshold(spec.dropout)


@kernel
def sample_usbl(ps, world, s, t, noise):  # type: ignore[no-untyped-def]
    """One interrogation at time t (s): puts a fix in flight; returns True if one was made."""
    c = draw(world, R_USBL, 4)
    n = noise[R_USBL]
    dn, de, dd = s[I_X] - ps[Q_TX_N], s[I_Y] - ps[Q_TX_E], s[I_Z] - ps[Q_TX_D]
    slant = math.sqrt(dn * dn + de * de + dd * dd)
    world[W_USBL_PENDING] = 0.0
    if slant > ps[Q_USBL_RANGE] or n[c + 3] < ps[Q_USBL_DROP]:
        return False
    sd = math.sqrt(ps[Q_USBL_SD0] ** 2 + (ps[Q_USBL_SD_FRAC] * slant) ** 2)
    world[W_USBL_FIX] = s[I_X] + sd * n[c]
    world[W_USBL_FIX + 1] = s[I_Y] + sd * n[c + 1]
    world[W_USBL_FIX + 2] = s[I_Z] + sd * n[c + 2]
    world[W_USBL_SD] = sd
    world[W_USBL_T_DUE] = t + ps[Q_USBL_LATENCY] + 3.0 * slant / ps[Q_SOUND_SPEED]
    world[W_USBL_PENDING] = 1.0
    return True
