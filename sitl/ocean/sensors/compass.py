"""Compass heading: per-run bias, a one-cycle deviation with heading, white noise.

    psi_m = ssa(psi + b + A sin(psi + phi_d) + sd n),     b ~ N(0, bias_sd^2) per run

The one-cycle term is the residual hard-iron deviation after calibration, the model that
explained most of the dead-reckoning error of a DVL + compass system in field tests
(Cobra-Tac diver navigator, J. Atmos. Oceanic Technol. 27(7), 2010: 5 % of track length
before, under 1 % after calibration). A straight leg at heading psi sees the constant heading
error b + A sin(psi + phi_d), which turns into a cross-track error growing with distance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_PSI
from sitl.ocean.fields import Field
from sitl.ocean.layout import (
    Q_COMPASS_DROP,
    Q_COMPASS_PERIOD,
    Q_DEV_AMP,
    Q_DEV_PHASE,
    Q_HDG_SD,
    R_COMPASS,
    W_HDG,
    W_HDG_AGE,
    W_HDG_BIAS,
)
from sitl.ocean.sensors.common import draw, dropout_threshold, period_steps, read_sensor, wrap

Vec: TypeAlias = npt.NDArray[np.float64]

_SCHEMA = {
    "noise_sd_deg": Field(unit="deg", low=0.0),
    "bias_sd_deg": Field(unit="deg", default=0.0, low=0.0),
    "deviation_deg": Field(unit="deg", default=0.0, low=0.0),
    "deviation_phase_deg": Field(unit="deg", default=0.0),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class CompassSpec:
    """Compass (rad): noise sd, per-run bias sd, one-cycle deviation amplitude and phase."""

    rate_hz: float
    noise_sd: float
    bias_sd: float = 0.0
    deviation: float = 0.0
    deviation_phase: float = 0.0
    dropout: float = 0.0

    def heading_error(self, psi: float, *, bias: float = 0.0) -> float:
        """The systematic heading error (rad) at heading psi (rad) with a drawn bias (rad)."""
        return bias + self.deviation * math.sin(psi + self.deviation_phase)


def parse_compass(table: Mapping[str, Any], *, path: str) -> CompassSpec:
    """Read ``[sensors.compass]``."""
    v = read_sensor(table, _SCHEMA, path=path)
    return CompassSpec(
        rate_hz=v["rate_hz"], noise_sd=v["noise_sd_deg"], bias_sd=v["bias_sd_deg"],
        deviation=v["deviation_deg"], deviation_phase=v["deviation_phase_deg"],
        dropout=v["dropout_frac"],
    )  # fmt: skip


def pack_compass(spec: CompassSpec, ps: Vec, *, dt: float) -> None:
    """Write the compass constants into ``ps`` (plant step ``dt`` in s)."""
    ps[Q_COMPASS_PERIOD], ps[Q_HDG_SD] = period_steps(spec.rate_hz, dt), spec.noise_sd
    ps[Q_DEV_AMP], ps[Q_DEV_PHASE] = spec.deviation, spec.deviation_phase
    ps[Q_COMPASS_DROP] = dropout_threshold(spec.dropout)


def initial_compass(spec: CompassSpec, world: Vec, z: Vec) -> None:
    """Draw the per-run bias (``z``: one standard normal of the compass stream)."""
    world[W_HDG_BIAS] = spec.bias_sd * z[0]


@kernel
def sample_compass(ps, world, s, noise):  # type: ignore[no-untyped-def]
    """One heading sample into ``world``; returns True when valid."""
    c = draw(world, R_COMPASS, 2)
    n = noise[R_COMPASS]
    if n[c + 1] < ps[Q_COMPASS_DROP]:
        return False
    psi = s[I_PSI]
    err = world[W_HDG_BIAS] + ps[Q_DEV_AMP] * math.sin(psi + ps[Q_DEV_PHASE])
    world[W_HDG] = wrap(psi + err + ps[Q_HDG_SD] * n[c])
    world[W_HDG_AGE] = 0.0
    return True
