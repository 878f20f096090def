"""Domain randomisation: the campaigns' dispersions, drawn once per episode from its seed.

The same kinds and names as a campaign's dispersions (model factors ``hydro`` and ``mass``
and single coefficients on the *plant*, with the autopilot keeping the nominal inversion
model; the current's speed and direction; the sensor seed), with the same distributions
(fixed, uniform, normal, choice). Every number is drawn from the episode's
``numpy.random.Generator``, itself spawned from ``numpy.random.SeedSequence``: never a global
generator, so an episode is a pure function of its seed.

    =======================  ================================================================
    field                    what it disperses
    =======================  ================================================================
    ``hydro``                factor on every hydrodynamic coefficient (``params.scaled``)
    ``mass``                 factor on the combined mass matrix (``params.scaled``)
    ``coefficients``         factor per named coefficient (``{"M_qq": Uniform(0.8, 1.2)}``)
    ``current_speed_m_s``    a uniform mean flow of this speed replaces the file's mean flow
                             (its tide and variation stay); None keeps the file's current
    ``current_toward_deg``   the direction it flows toward (deg from north)
    =======================  ================================================================

The sensor noise of every episode has its own seed in any case (``EpisodeDraw.sensor_seed``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import TypeAlias

import numpy as np

from sitl.ocean import Environment
from sitl.ocean.current import CurrentSpec
from sitl.plant import VehicleModel
from sitl.plant.params import VehicleParams


@dataclass(frozen=True, slots=True)
class Fixed:
    """Always ``value``."""

    value: float

    def draw(self, rng: np.random.Generator) -> float:
        """The value (draws nothing)."""
        return float(self.value)


@dataclass(frozen=True, slots=True)
class Uniform:
    """Uniform on [low, high)."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"Uniform: want finite low <= high, got {self.low}, {self.high}")

    def draw(self, rng: np.random.Generator) -> float:
        """One draw."""
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True, slots=True)
class Normal:
    """Normal with ``mean`` and standard deviation ``sd``."""

    mean: float
    sd: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.sd) and self.sd >= 0.0):
            raise ValueError(f"Normal: want finite mean and sd >= 0, got {self.mean}, {self.sd}")

    def draw(self, rng: np.random.Generator) -> float:
        """One draw."""
        return float(rng.normal(self.mean, self.sd))


@dataclass(frozen=True, slots=True)
class Choice:
    """One of ``values``, equally likely."""

    values: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.values:
            raise ValueError("Choice: want at least one value")

    def draw(self, rng: np.random.Generator) -> float:
        """One draw."""
        return float(self.values[int(rng.integers(len(self.values)))])


Distribution: TypeAlias = Fixed | Uniform | Normal | Choice


@dataclass(frozen=True, slots=True, kw_only=True)
class Dispersion:
    """What each episode draws (see the module docstring); None leaves a quantity nominal."""

    hydro: Distribution | None = None
    mass: Distribution | None = None
    coefficients: Mapping[str, Distribution] = field(default_factory=dict)
    current_speed_m_s: Distribution | None = None
    current_toward_deg: Distribution | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "coefficients", MappingProxyType(dict(self.coefficients)))
        if (self.current_speed_m_s is None) != (self.current_toward_deg is None):
            raise ValueError("Dispersion: give current_speed_m_s and current_toward_deg together")


#: The campaigns' robustness study: hydrodynamics +-20 %, mass +-10 %, 0-0.3 m/s currents
#: from any direction (issue 16's shipped example).
DEFAULT_DISPERSION = Dispersion(
    hydro=Uniform(0.8, 1.2), mass=Uniform(0.9, 1.1), current_speed_m_s=Uniform(0.0, 0.3),
    current_toward_deg=Uniform(0.0, 360.0),
)  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class EpisodeDraw:
    """The values one episode drew (None: nominal), reported in ``info`` at reset.

    Attributes:
        hydro, mass: Model factors. coefficients: Factor per coefficient.
        current_speed_m_s, current_toward_deg: The mean flow, or None for the file's.
        sensor_seed: Seed of the ocean run (sensor noise, current variation).
    """

    hydro: float = 1.0
    mass: float = 1.0
    coefficients: Mapping[str, float] = field(default_factory=dict)
    current_speed_m_s: float | None = None
    current_toward_deg: float | None = None
    sensor_seed: int = 0


def draw(dispersion: Dispersion | None, rng: np.random.Generator) -> EpisodeDraw:
    """Draw one episode's values, in a fixed order (hydro, mass, coefficients by name, current).

    Args:
        dispersion: What to draw; None draws nothing but the sensor seed.
        rng: The episode's generator.
    """
    sensor_seed = int(rng.integers(2**63))
    if dispersion is None:
        return EpisodeDraw(sensor_seed=sensor_seed)
    d = dispersion
    hydro = d.hydro.draw(rng) if d.hydro is not None else 1.0
    mass = d.mass.draw(rng) if d.mass is not None else 1.0
    coeffs = {name: d.coefficients[name].draw(rng) for name in sorted(d.coefficients)}
    speed = toward = None
    if d.current_speed_m_s is not None and d.current_toward_deg is not None:
        speed = max(0.0, d.current_speed_m_s.draw(rng))
        toward = d.current_toward_deg.draw(rng)
    return EpisodeDraw(hydro=hydro, mass=mass, coefficients=coeffs, current_speed_m_s=speed,
                       current_toward_deg=toward, sensor_seed=sensor_seed)  # fmt: skip


def dispersed_params(nominal: VehicleParams, values: EpisodeDraw) -> VehicleParams:
    """The plant's parameters for an episode: model factors, then single coefficients.

    Raises:
        ValueError: a coefficient name the vehicle file does not have.
    """
    p = nominal.scaled(hydro=values.hydro, mass=values.mass)
    if not values.coefficients:
        return p
    unknown = sorted(set(values.coefficients) - set(p.hydro))
    if unknown:
        raise ValueError(f"dispersion: unknown hydrodynamic coefficient(s) {unknown}")
    hydro = {k: v * values.coefficients.get(k, 1.0) for k, v in p.hydro.items()}
    return p.replace(hydro=hydro)


def dispersed_environment(env: Environment, values: EpisodeDraw) -> Environment:
    """The episode's environment: the drawn mean flow in place of the file's (tide kept)."""
    if values.current_speed_m_s is None or values.current_toward_deg is None:
        return env
    old = env.current or CurrentSpec()
    current = replace(old, speed=values.current_speed_m_s,
                      toward=math.radians(values.current_toward_deg), profile=())  # fmt: skip
    return replace(env, current=current)


def dispersed_plant(nominal: VehicleModel, values: EpisodeDraw) -> VehicleModel:
    """The episode's true vehicle (the nominal model itself when nothing was dispersed)."""
    if values.hydro == 1.0 and values.mass == 1.0 and not values.coefficients:
        return nominal
    return VehicleModel(dispersed_params(nominal.params, values))
