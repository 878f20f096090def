"""AHRS: roll and pitch with noise and a per-run bias; body rates with a random-walk gyro bias.

Per sample (period T = the sample period)::

    phi_m   = phi   + b_phi   + sd_att n          b_phi, b_theta ~ N(0, att_bias_sd^2) per run
    theta_m = theta + b_theta + sd_att n
    omega_m = omega + b_g + sd_rate n             omega = (p, q, r), body FRD
    b_g[k+1] = b_g[k] + sigma_rrw sqrt(T) n       b_g[0] ~ N(0, gyro_bias_sd^2)

with n independent standard normals. ``sigma_rrw`` is the gyro's rate random walk
(deg/h/sqrt(h), IEEE Std 952). The bias walks whether or not a sample is dropped. Heading
comes from the compass model (``sitl.ocean.sensors.compass``), as in a magnetic AHRS.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_P, I_PHI, I_THETA
from sitl.ocean.fields import Field
from sitl.ocean.layout import (
    Q_AHRS_DROP,
    Q_AHRS_PERIOD,
    Q_ATT_SD,
    Q_BIAS_WALK,
    Q_RATE_SD,
    R_AHRS,
    W_AHRS_AGE,
    W_ATT,
    W_ATT_BIAS,
    W_GYRO_BIAS,
    W_RATES,
)
from sitl.ocean.sensors.common import draw, dropout_threshold, period_steps, read_sensor

Vec: TypeAlias = npt.NDArray[np.float64]

_SCHEMA = {
    "attitude_sd_deg": Field(unit="deg", low=0.0),
    "attitude_bias_sd_deg": Field(unit="deg", default=0.0, low=0.0),
    "rate_sd_deg_s": Field(unit="deg/s", low=0.0),
    "gyro_bias_sd_deg_s": Field(unit="deg/s", default=0.0, low=0.0),
    "bias_walk_deg_h_rt_h": Field(unit="deg/h/sqrt(h)", default=0.0, low=0.0),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class AhrsSpec:
    """AHRS (SI: rad, rad/s, rad/s/sqrt(s)); see the module docstring for the symbols."""

    rate_hz: float
    attitude_sd: float
    rate_sd: float
    attitude_bias_sd: float = 0.0
    gyro_bias_sd: float = 0.0
    bias_walk: float = 0.0
    dropout: float = 0.0


def parse_ahrs(table: Mapping[str, Any], *, path: str) -> AhrsSpec:
    """Read ``[sensors.ahrs]``."""
    v = read_sensor(table, _SCHEMA, path=path)
    return AhrsSpec(
        rate_hz=v["rate_hz"], attitude_sd=v["attitude_sd_deg"], rate_sd=v["rate_sd_deg_s"],
        attitude_bias_sd=v["attitude_bias_sd_deg"], gyro_bias_sd=v["gyro_bias_sd_deg_s"],
        bias_walk=v["bias_walk_deg_h_rt_h"], dropout=v["dropout_frac"],
    )  # fmt: skip


def pack_ahrs(spec: AhrsSpec, ps: Vec, *, dt: float) -> None:
    """Write the AHRS constants into ``ps`` (plant step ``dt`` in s)."""
    period = period_steps(spec.rate_hz, dt)
    ps[Q_AHRS_PERIOD], ps[Q_ATT_SD], ps[Q_RATE_SD] = period, spec.attitude_sd, spec.rate_sd
    ps[Q_BIAS_WALK] = spec.bias_walk * math.sqrt(period * dt)
    ps[Q_AHRS_DROP] = dropout_threshold(spec.dropout)


def initial_ahrs(spec: AhrsSpec, world: Vec, z: Vec) -> None:
    """Draw the per-run biases (``z``: five standard normals of the AHRS stream)."""
    world[W_GYRO_BIAS : W_GYRO_BIAS + 3] = spec.gyro_bias_sd * z[0:3]
    world[W_ATT_BIAS : W_ATT_BIAS + 2] = spec.attitude_bias_sd * z[3:5]


@kernel
def sample_ahrs(ps, world, s, noise):  # type: ignore[no-untyped-def]
    """One AHRS sample into ``world`` (attitude, rates); returns True when valid."""
    c = draw(world, R_AHRS, 9)
    n = noise[R_AHRS]
    walk = ps[Q_BIAS_WALK]
    for i in range(3):
        world[W_GYRO_BIAS + i] += walk * n[c + 5 + i]
    if n[c + 8] < ps[Q_AHRS_DROP]:
        return False
    sd = ps[Q_ATT_SD]
    world[W_ATT] = s[I_PHI] + world[W_ATT_BIAS] + sd * n[c]
    world[W_ATT + 1] = s[I_THETA] + world[W_ATT_BIAS + 1] + sd * n[c + 1]
    for i in range(3):
        world[W_RATES + i] = s[I_P + i] + world[W_GYRO_BIAS + i] + ps[Q_RATE_SD] * n[c + 2 + i]
    world[W_AHRS_AGE] = 0.0
    return True
