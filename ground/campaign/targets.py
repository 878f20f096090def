"""What a dispersion can set, and a run's setup built from its values.

A dispersion is named ``GROUP.KEY`` (``[dispersions.GROUP.KEY]`` in the campaign file):

=================================  ==========================================================
name                               sets (in the unit the name says; factors are multipliers)
=================================  ==========================================================
``plant.hydro``                    every hydrodynamic coefficient, added mass included
``plant.mass``                     the mass matrix: mass, inertias and added mass (W, B kept)
``plant.X_uu``, ``plant.M_q``, ..  one hydrodynamic coefficient (its name in the vehicle file)
``plant.W``, ``plant.B``, ``plant.Ixx``, ``plant.Iyy``, ``plant.Izz``: that number
``gains.NDI_DEP_K1``, ..           a gain by its MAVLink name or field name (``depth_k1``),
                                   in the parameter's unit (degrees for angles)
``environment.current_speed_m_s``  a uniform mean current (replaces the base file's mean
``environment.current_toward_deg``   flow; its tide and variation stay), flowing toward
``environment.seafloor_depth_m``   a flat seafloor at that depth
``environment.water_density_kg_m3``  the water's density
``initial.heading_deg``            where the vehicle starts: heading (deg from north)
``initial.depth_m``                and depth (m; absent: floating at the surface)
``sensors.seed``                   the run's ocean and sensor seed (an integer); absent:
                                   a seed of the run's own, drawn like the dispersions
=================================  ==========================================================

The plant factors change the *plant* only: the autopilot keeps inverting the nominal model
(``inversion_vehicle``), which is the robustness question a model-error campaign asks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

from autopilot.gains import PARAM_RANGES, PARAMS, Gains, gains_from_params
from sitl.core import BatteryParams, Home
from sitl.ocean import Environment
from sitl.ocean.current import CurrentSpec
from sitl.ocean.seafloor import SeafloorSpec
from sitl.ocean.water import WaterSpec
from sitl.plant.params import VehicleParams

GROUPS = ("plant", "gains", "environment", "initial", "sensors")
#: Plant numbers a factor may scale besides the hydrodynamic coefficients.
PLANT_FIELDS = ("W", "B", "Ixx", "Iyy", "Izz")
#: The largest factor on a plant number (a model 10x off is a different vehicle).
MAX_FACTOR = 10.0
_ANGLE = (-720.0, 720.0)
_ENVIRONMENT = {
    "current_speed_m_s": ((0.0, 5.0), "m/s"),
    "current_toward_deg": (_ANGLE, "deg"),
    "seafloor_depth_m": ((0.5, 11000.0), "m"),
    "water_density_kg_m3": ((900.0, 1100.0), "kg/m^3"),
}
SEED_MAX = 2**63 - 1
_FIELD_PARAMS = {field: param for param, field in PARAMS.items()}


@dataclass(frozen=True, slots=True, kw_only=True)
class Base:
    """The nominal campaign: what every run starts from before its dispersions."""

    vehicle: VehicleParams
    battery: BatteryParams | None
    gains: Gains
    environment: Environment
    home: Home


@dataclass(frozen=True, slots=True, kw_only=True)
class Target:
    """What one dispersion sets, and the values it accepts (inclusive, in ``unit``)."""

    name: str
    group: str
    key: str
    low: float
    high: float
    unit: str
    low_open: bool = False
    integer: bool = False

    def admits(self, value: float) -> bool:
        """Whether ``value`` is a valid value of this target."""
        above = value > self.low if self.low_open else value >= self.low
        whole = not self.integer or float(value).is_integer()
        return bool(above and value <= self.high and whole)

    def describe_range(self) -> str:
        """E.g. ``(0, 10]``."""
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"


def target(name: str, *, base: Base) -> Target:
    """The target a dispersion name sets.

    Raises:
        ValueError: an unknown group or key (the message lists what there is).
    """
    group, _, key = name.partition(".")
    if group not in GROUPS or not key:
        raise ValueError(f"unknown target {name!r}: want GROUP.KEY, GROUP one of {GROUPS}")
    found = _lookup(group, key, base=base)
    if found is None:
        raise ValueError(f"unknown target {name!r}: {_known(group, base=base)}")
    (low, high), unit, low_open, integer = found
    return Target(name=name, group=group, key=key, low=low, high=high, unit=unit,
                  low_open=low_open, integer=integer)  # fmt: skip


def _lookup(
    group: str, key: str, *, base: Base
) -> tuple[tuple[float, float], str, bool, bool] | None:
    factor = ((0.0, MAX_FACTOR), "x", True, False)
    if group == "plant":
        known = key in ("hydro", "mass", *PLANT_FIELDS) or key in base.vehicle.hydro
        return factor if known else None
    if group == "gains":
        param = key if key in PARAMS else _FIELD_PARAMS.get(key)
        return None if param is None else (PARAM_RANGES[param], "", False, False)
    if group == "environment":
        spec = _ENVIRONMENT.get(key)
        return None if spec is None else (spec[0], spec[1], False, False)
    if group == "initial":
        if key == "heading_deg":
            return _ANGLE, "deg", False, False
        return ((0.0, base.vehicle.max_depth), "m", False, False) if key == "depth_m" else None
    return ((0.0, float(SEED_MAX)), "", False, True) if key == "seed" else None


def _known(group: str, *, base: Base) -> str:
    if group == "plant":
        return f"plant keys: hydro, mass, {', '.join(PLANT_FIELDS)} or a coefficient of the vehicle"
    if group == "gains":
        return "gains keys: a parameter name (NDI_DEP_K1) or a field name (depth_k1)"
    if group == "environment":
        return f"environment keys: {', '.join(_ENVIRONMENT)}"
    return "initial keys: heading_deg, depth_m" if group == "initial" else "sensors keys: seed"


def check_base(names: set[str], *, base: Base) -> str | None:
    """Why these dispersions cannot apply to the base environment (None if they can)."""
    env = base.environment
    current = {"environment.current_speed_m_s", "environment.current_toward_deg"} & names
    if current and env.current is not None and env.current.profile:
        return f"{sorted(current)[0]}: the base environment's current is a depth profile"
    floor = env.seafloor
    if "environment.seafloor_depth_m" in names and floor is not None and floor.grid is not None:
        return "environment.seafloor_depth_m: the base environment's seafloor is a grid"
    return None


@dataclass(frozen=True, slots=True, kw_only=True)
class RunSetup:
    """Everything one run's vehicle is built from (SI inside, like the loaders give).

    Attributes:
        plant: The vehicle as it is in this run (dispersed).
        inversion: The vehicle the autopilot believes in (the nominal one).
        battery: The pack (None: the vehicle file has none).
        gains: The autopilot's gains.
        environment: The ocean.
        home: Home (and the start heading, ``home.heading``).
        initial_depth_m: Start depth (m), None: floating at the surface.
        seed: The run's ocean and sensor seed.
    """

    plant: VehicleParams
    inversion: VehicleParams
    battery: BatteryParams | None
    gains: Gains
    environment: Environment
    home: Home
    initial_depth_m: float | None
    seed: int


def setup(base: Base, values: Mapping[str, float], *, seed: int) -> RunSetup:
    """Run setup from the base and a run's values by dispersion name (validated names).

    ``seed`` is the run's ocean and sensor seed (``sensors.seed`` when it is dispersed).

    Raises:
        ValueError: a value the vehicle, gains or ocean reject (the message names it).
    """
    by_group: dict[str, dict[str, float]] = {g: {} for g in GROUPS}
    for name, value in values.items():
        group, _, key = name.partition(".")
        by_group[group][key] = value
    initial = by_group["initial"]
    home = base.home
    if "heading_deg" in initial:
        home = dataclasses.replace(home, heading=math.radians(initial["heading_deg"]))
    return RunSetup(
        plant=_plant(base.vehicle, by_group["plant"]), inversion=base.vehicle,
        battery=base.battery, gains=_gains(base.gains, by_group["gains"]),
        environment=_environment(base.environment, by_group["environment"]), home=home,
        initial_depth_m=initial.get("depth_m"), seed=seed,
    )  # fmt: skip


def _plant(nominal: VehicleParams, factors: Mapping[str, float]) -> VehicleParams:
    hydro, mass = factors.get("hydro", 1.0), factors.get("mass", 1.0)
    p = nominal.scaled(hydro=hydro, mass=mass) if (hydro, mass) != (1.0, 1.0) else nominal
    coeffs = {k: f for k, f in factors.items() if k in p.hydro and k not in ("hydro", "mass")}
    if coeffs:
        p = p.replace(hydro={k: v * coeffs.get(k, 1.0) for k, v in p.hydro.items()})
    fields = {k: getattr(p, k) * f for k, f in factors.items() if k in PLANT_FIELDS}
    return p.replace(**fields) if fields else p


def _gains(nominal: Gains, values: Mapping[str, float]) -> Gains:
    if not values:
        return nominal
    return gains_from_params(nominal, {_FIELD_PARAMS.get(k, k): v for k, v in values.items()})


def _environment(base: Environment, values: Mapping[str, float]) -> Environment:
    env = base
    if "current_speed_m_s" in values or "current_toward_deg" in values:
        cur = env.current if env.current is not None else CurrentSpec()
        speed = values.get("current_speed_m_s", cur.speed)
        toward = math.radians(values["current_toward_deg"]) if (
            "current_toward_deg" in values) else cur.toward  # fmt: skip
        env = dataclasses.replace(env, current=dataclasses.replace(cur, speed=speed,
                                                                   toward=toward))  # fmt: skip
    if "seafloor_depth_m" in values:
        env = dataclasses.replace(env, seafloor=SeafloorSpec(depth=values["seafloor_depth_m"]))
    if "water_density_kg_m3" in values:
        rho = values["water_density_kg_m3"]
        env = dataclasses.replace(env, water=WaterSpec(density=rho, source="campaign"))
    return env
