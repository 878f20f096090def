"""Ocean current: a depth profile, a tide with bottom shear, Gauss-Markov variation. NED, m/s.

The water velocity at depth z (m, down) and time t (s) is horizontal (NED, the vertical
component is zero) and built in three layers:

1. **Mean flow** ``V0(z)`` toward ``theta0(z)`` (rad from north, the direction the water flows
   toward): uniform (``speed_m_s``, ``toward_deg``) or a table of depth -> speed, direction,
   interpolated linearly (directions along the shorter arc) and held beyond its ends.
2. **Tide** (a single constituent, e.g. M2 with a 12.42 h period) along the flood direction
   ``theta_t``: ``A cos(2 pi t / T + phi) f(z)``, negative values are the ebb. The shear factor
   ``f(z) = ((h - z) / h) ** alpha`` is the power-law tidal profile (Soulsby 1997, alpha = 1/7)
   over the local water depth h (1 in bottomless water, 0 at and below the seafloor).
3. **Variation** (Fossen 2011, sec. 8.3): the speed and the direction of the sum get first-order
   Gauss-Markov perturbations ``x_dot = -x / tau + w``, discretised exactly on the step grid,
   ``x[k+1] = exp(-dt/tau) x[k] + sigma sqrt(1 - exp(-2 dt/tau)) n[k]`` with n standard normal,
   so the stationary standard deviation is sigma at any dt.

The kernel functions are compiled (numba) because the current is evaluated every plant step.
Still water is the zero vector exactly, so the plant stays bit-identical.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from sitl.ocean.fields import (
    EnvironmentFileError,
    Field,
    read_numbers,
    read_rows,
    subtable,
)

Vec: TypeAlias = npt.NDArray[np.float64]

# Packed parameter layout (indices into the current's parameter vector).
P_ROWS, P_SPEED, P_TOWARD = 0, 1, 2
P_TIDE_A, P_TIDE_W, P_TIDE_PHASE, P_TIDE_TOWARD, P_TIDE_EXP = 3, 4, 5, 6, 7
P_GM_ON, P_GMS_PHI, P_GMS_Q, P_GMD_PHI, P_GMD_Q = 8, 9, 10, 11, 12
P_TABLE = 13  # then rows of (depth m, speed m/s, toward rad unwrapped)
#: Gauss-Markov state: speed perturbation (m/s), direction perturbation (rad).
N_STATE = 2
#: Standard normals the variation draws per step.
N_NOISE = 2

_UNIFORM = {
    "speed_m_s": Field(unit="m/s", default=0.0, low=0.0),
    "toward_deg": Field(unit="deg", default=0.0),
}
_ROW = {
    "depth_m": Field(unit="m", low=0.0),
    "speed_m_s": Field(unit="m/s", low=0.0),
    "toward_deg": Field(unit="deg"),
}
_TIDE = {
    "amplitude_m_s": Field(unit="m/s", low=0.0),
    "period_h": Field(unit="h", positive=True),
    "phase_deg": Field(unit="deg", default=0.0),
    "toward_deg": Field(unit="deg"),
    "shear_exponent": Field(unit="1", default=0.0, low=0.0, high=1.0),
}
_VARIATION = {
    "speed_sd_m_s": Field(unit="m/s", default=0.0, low=0.0),
    "speed_tau_s": Field(unit="s", default=600.0, positive=True),
    "toward_sd_deg": Field(unit="deg", default=0.0, low=0.0),
    "toward_tau_s": Field(unit="s", default=600.0, positive=True),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Tide:
    """One tidal constituent: amplitude (m/s), period (s), phase (rad), flood direction (rad)."""

    amplitude: float
    period: float
    phase: float
    toward: float
    shear_exponent: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Variation:
    """Gauss-Markov variation: stationary sd and time constant of speed (m/s, s) and direction."""

    speed_sd: float = 0.0
    speed_tau: float = 600.0
    toward_sd: float = 0.0
    toward_tau: float = 600.0


@dataclass(frozen=True, slots=True, kw_only=True)
class CurrentSpec:
    """The current model of an environment (SI; directions in rad from north, flowing toward).

    Attributes:
        speed: Uniform mean speed (m/s), used when ``profile`` is empty.
        toward: Uniform mean direction (rad).
        profile: Rows (depth m, speed m/s, toward rad), depths increasing; empty = uniform.
        tide: The tidal term, or None.
        variation: The Gauss-Markov variation, or None.
    """

    speed: float = 0.0
    toward: float = 0.0
    profile: tuple[tuple[float, float, float], ...] = ()
    tide: Tide | None = None
    variation: Variation | None = None

    @property
    def is_still(self) -> bool:
        """True when the water never moves."""
        still_mean = self.speed == 0.0 and all(r[1] == 0.0 for r in self.profile)
        no_tide = self.tide is None or self.tide.amplitude == 0.0
        v = self.variation
        no_var = v is None or (v.speed_sd == 0.0 and v.toward_sd == 0.0)
        return still_mean and no_tide and no_var


def parse_current(table: Mapping[str, Any], *, path: str = "current") -> CurrentSpec:
    """Read the ``[current]`` section (see the module docstring and docs/ocean.md).

    Raises:
        EnvironmentFileError: a bad key or value (the message gives the key path).
    """
    sub = frozenset({"profile", "tide", "variation"})
    top = read_numbers(table, _UNIFORM, path=path, other=sub)
    rows = read_rows(table, "profile", path=path)
    if rows and ("speed_m_s" in table or "toward_deg" in table):
        raise EnvironmentFileError(
            f"{path}: give either speed_m_s/toward_deg or [[{path}.profile]]"
        )
    profile: list[tuple[float, float, float]] = []
    for i, row in enumerate(rows):
        r = read_numbers(row, _ROW, path=f"{path}.profile[{i}]", other=frozenset())
        if profile and r["depth_m"] <= profile[-1][0]:
            raise EnvironmentFileError(f"{path}.profile[{i}].depth_m: depths must increase")
        profile.append((r["depth_m"], r["speed_m_s"], r["toward_deg"]))
    tide_t = subtable(table, "tide", path=f"{path}.tide")
    var_t = subtable(table, "variation", path=f"{path}.variation")
    tide = var = None
    if tide_t is not None:
        t = read_numbers(tide_t, _TIDE, path=f"{path}.tide", other=frozenset())
        tide = Tide(
            amplitude=t["amplitude_m_s"], period=t["period_h"], phase=t["phase_deg"],
            toward=t["toward_deg"], shear_exponent=t["shear_exponent"],
        )  # fmt: skip
    if var_t is not None:
        v = read_numbers(var_t, _VARIATION, path=f"{path}.variation", other=frozenset())
        var = Variation(
            speed_sd=v["speed_sd_m_s"], speed_tau=v["speed_tau_s"],
            toward_sd=v["toward_sd_deg"], toward_tau=v["toward_tau_s"],
        )  # fmt: skip
    return CurrentSpec(
        speed=top["speed_m_s"], toward=top["toward_deg"], profile=tuple(profile), tide=tide,
        variation=var,
    )  # fmt: skip


def pack_current(spec: CurrentSpec, *, dt: float) -> Vec:
    """The parameter vector the compiled current kernel reads (layout ``P_*``).

    Args:
        spec: The current model.
        dt: Plant step (s): the Gauss-Markov variation is discretised on it.
    """
    rows = np.array(spec.profile, dtype=np.float64).reshape(-1, 3)
    if rows.shape[0]:
        rows[:, 2] = np.unwrap(rows[:, 2])  # interpolate directions along the shorter arc
    p = np.zeros(P_TABLE + rows.size)
    p[P_ROWS], p[P_SPEED], p[P_TOWARD] = rows.shape[0], spec.speed, spec.toward
    if spec.tide is not None:
        td = spec.tide
        p[P_TIDE_A], p[P_TIDE_W] = td.amplitude, 2.0 * math.pi / td.period
        p[P_TIDE_PHASE], p[P_TIDE_TOWARD], p[P_TIDE_EXP] = td.phase, td.toward, td.shear_exponent
    var = spec.variation
    if var is not None and (var.speed_sd > 0.0 or var.toward_sd > 0.0):
        p[P_GM_ON] = 1.0
        p[P_GMS_PHI], p[P_GMS_Q] = _gauss_markov(var.speed_sd, var.speed_tau, dt)
        p[P_GMD_PHI], p[P_GMD_Q] = _gauss_markov(var.toward_sd, var.toward_tau, dt)
    p[P_TABLE:] = rows.ravel()
    return p


def _gauss_markov(sd: float, tau: float, dt: float) -> tuple[float, float]:
    phi = math.exp(-dt / tau)
    return phi, sd * math.sqrt(1.0 - phi * phi)


def initial_variation(spec: CurrentSpec, z: Vec) -> Vec:
    """Gauss-Markov state drawn from its stationary law (so the statistics hold from t = 0).

    Args:
        spec: The current model.
        z: Two standard normals (the current's noise stream).
    """
    var = spec.variation or Variation()
    return np.array([var.speed_sd * z[0], var.toward_sd * z[1]])


@kernel
def _mean_flow(p, z):  # type: ignore[no-untyped-def]
    n = int(p[P_ROWS])
    if n == 0:
        return p[P_SPEED], p[P_TOWARD]
    b = P_TABLE
    if z <= p[b] or n == 1:
        return p[b + 1], p[b + 2]
    last = b + 3 * (n - 1)
    if z >= p[last]:
        return p[last + 1], p[last + 2]
    i = b
    while p[i + 3] < z:
        i += 3
    f = (z - p[i]) / (p[i + 3] - p[i])
    return p[i + 1] + f * (p[i + 4] - p[i + 1]), p[i + 2] + f * (p[i + 5] - p[i + 2])


@kernel
def current_ned(p, gm, z, t, floor, out):  # type: ignore[no-untyped-def]
    """Water velocity (NED, m/s) at depth z and time t into ``out[0:3]``.

    Args:
        p: Packed parameters (``pack_current``).
        gm: Gauss-Markov state (speed m/s, direction rad).
        z: Depth of the vehicle (m, down).
        t: Simulated time (s).
        floor: Seafloor depth under the vehicle (m, down; inf when bottomless).
        out: Output, 3 float64 (the vertical entry is 0).
    """
    speed, toward = _mean_flow(p, z)
    vn, ve = speed * math.cos(toward), speed * math.sin(toward)
    a = p[P_TIDE_A]
    if a != 0.0:
        shape = 1.0
        if p[P_TIDE_EXP] != 0.0 and math.isfinite(floor):
            h = floor if floor > 0.0 else 0.0
            frac = 0.0 if h == 0.0 else min(1.0, max(0.0, (h - z) / h))
            shape = frac ** p[P_TIDE_EXP]
        tide = a * math.cos(p[P_TIDE_W] * t + p[P_TIDE_PHASE]) * shape
        vn += tide * math.cos(p[P_TIDE_TOWARD])
        ve += tide * math.sin(p[P_TIDE_TOWARD])
    if p[P_GM_ON] != 0.0:
        mag = math.sqrt(vn * vn + ve * ve)
        heading = math.atan2(ve, vn) if mag > 0.0 else p[P_TOWARD]
        mag = max(0.0, mag + gm[0])
        vn, ve = mag * math.cos(heading + gm[1]), mag * math.sin(heading + gm[1])
    out[0], out[1], out[2] = vn, ve, 0.0


@kernel
def step_variation(p, gm, n0, n1):  # type: ignore[no-untyped-def]
    """Advance the Gauss-Markov state by one step in place (n0, n1 standard normals)."""
    gm[0] = p[P_GMS_PHI] * gm[0] + p[P_GMS_Q] * n0
    gm[1] = p[P_GMD_PHI] * gm[1] + p[P_GMD_Q] * n1
