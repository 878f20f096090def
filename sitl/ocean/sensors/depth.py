"""Depth (pressure) sensor: depth from pressure with the vehicle's assumed density, noise, bias.

The sensor measures absolute pressure ``p = p_atm + rho g z``; the vehicle turns it into depth
with the density it was set up for (the vehicle file's ``rho``, ArduSub's BARO_SPEC_GRAV), so
in other water the depth carries a scale error ``rho / rho_assumed`` as a real one does::

    z_meas = (rho / rho_assumed) z + b + sd * n,     b ~ N(0, bias_sd^2) once per run

Sampled at ``rate_hz``; a sample is dropped with probability ``dropout_frac``. The reading also
gives the pressure consistent with it, ``p_atm + rho_assumed g z_meas`` (Pa), for
SCALED_PRESSURE in phase 2. Above the surface (z < 0) the gauge pressure is zero.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_Z
from sitl.ocean.fields import Field
from sitl.ocean.layout import (
    Q_DEPTH_DROP,
    Q_DEPTH_PERIOD,
    Q_DEPTH_SD,
    Q_P_ATM,
    Q_RHO_G,
    Q_RHO_RATIO,
    R_DEPTH,
    W_DEPTH,
    W_DEPTH_AGE,
    W_DEPTH_BIAS,
    W_PRESSURE,
)
from sitl.ocean.sensors.common import draw, dropout_threshold, period_steps, read_sensor

Vec: TypeAlias = npt.NDArray[np.float64]

#: Standard atmosphere at sea level (Pa).
P_ATM_PA = 101325.0
_SCHEMA = {
    "noise_sd_m": Field(unit="m", low=0.0),
    "bias_sd_m": Field(unit="m", default=0.0, low=0.0),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class DepthSpec:
    """Depth sensor: rate (Hz), white noise and per-run bias sd (m), dropout probability."""

    rate_hz: float
    noise_sd: float
    bias_sd: float = 0.0
    dropout: float = 0.0


def parse_depth(table: Mapping[str, Any], *, path: str) -> DepthSpec:
    """Read ``[sensors.depth]`` (rate_hz, noise_sd_m, bias_sd_m, dropout_frac)."""
    v = read_sensor(table, _SCHEMA, path=path)
    return DepthSpec(
        rate_hz=v["rate_hz"], noise_sd=v["noise_sd_m"], bias_sd=v["bias_sd_m"],
        dropout=v["dropout_frac"],
    )  # fmt: skip


def pack_depth(
    spec: DepthSpec, ps: Vec, *, dt: float, rho: float, rho_assumed: float, g: float
) -> None:
    """Write the depth sensor's constants into the parameter vector ``ps``.

    Args:
        spec: The sensor.
        ps: Parameter vector (``layout.Q_*``), modified.
        dt: Plant step (s).
        rho: Density of the water (kg/m^3).
        rho_assumed: Density the vehicle converts pressure with (kg/m^3).
        g: Gravity (m/s^2).
    """
    ps[Q_DEPTH_PERIOD] = period_steps(spec.rate_hz, dt)
    ps[Q_DEPTH_SD], ps[Q_DEPTH_DROP] = spec.noise_sd, dropout_threshold(spec.dropout)
    ps[Q_RHO_RATIO], ps[Q_RHO_G], ps[Q_P_ATM] = rho / rho_assumed, rho_assumed * g, P_ATM_PA


def initial_depth(spec: DepthSpec, world: Vec, z: Vec) -> None:
    """Draw the per-run bias (``z``: one standard normal of the depth stream)."""
    world[W_DEPTH_BIAS] = spec.bias_sd * z[0]


@kernel
def sample_depth(ps, world, s, noise):  # type: ignore[no-untyped-def]
    """One depth sample: writes the reading into ``world``; returns True when valid.

    Args:
        ps: Parameters.
        world: Ocean state (the sensor's bias in, the reading out).
        s: True plant state.
        noise: The noise matrix (row ``R_DEPTH`` is read).
    """
    c = draw(world, R_DEPTH, 2)
    n = noise[R_DEPTH]
    if n[c + 1] < ps[Q_DEPTH_DROP]:
        return False
    z = s[I_Z] if s[I_Z] > 0.0 else 0.0
    depth = ps[Q_RHO_RATIO] * z + world[W_DEPTH_BIAS] + ps[Q_DEPTH_SD] * n[c]
    world[W_DEPTH] = depth
    world[W_PRESSURE] = ps[Q_P_ATM] + ps[Q_RHO_G] * depth
    world[W_DEPTH_AGE] = 0.0
    return True
