"""Campaign files: a scenario, N seeded runs and the dispersions they draw (TOML).

Schema (paths relative to the campaign file; errors name the key path, e.g.
``dispersions.plant.hydro.low: want a number, got 'x'``)::

    [campaign]
    name = "paper-robustness"            # required
    description = "..."                  # optional
    scenario = "../scenarios/paper.toml" # required: its checks are the pass criteria
    runs = 200                           # required unless grids give it (then a multiple)
    seed = 20240601                      # required: the master seed (integer >= 0)

    [vehicle]                            # optional: the nominal vehicle every run starts from
    file = "my_auv.toml"                 # vehicle file (default: the shipped REMUS 100)
    gains = "my_gains.toml"              # gains file (default: the shipped gains)
    environment = "coastal_survey"       # environment file or shipped name (default: still)
    home = { lat_deg = 41.52, lon_deg = -70.67, alt_m = 0.0, heading_deg = 0.0 }

    [dispersions.plant.hydro]            # [dispersions.GROUP.KEY]: see ground.campaign.targets
    distribution = "uniform"             # fixed / uniform / normal / choice / grid
    low = 0.8                            #   (keys: sitl.dispersions)
    high = 1.2
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import autopilot as ap
from ground import scenario as scenario_file
from ground.campaign.targets import Base, Target, check_base, target
from ground.errors import GroundError, ScenarioError
from sitl import dispersions as dist
from sitl.core import DEFAULT_HOME, Home, load_battery
from sitl.ocean import Environment, EnvironmentFileError, load_environment, shipped
from sitl.plant import VehicleFileError, load_params

_TOP = {"campaign", "vehicle", "dispersions"}
_HEAD = {"name", "description", "scenario", "runs", "seed"}
_VEHICLE = {"file", "gains", "environment", "home"}
_HOME = {"lat_deg", "lon_deg", "alt_m", "heading_deg"}
_KEYS = {
    "fixed": ({"value"}, set()),
    "uniform": ({"low", "high"}, set()),
    "normal": ({"mean", "sd"}, {"low", "high"}),
    "choice": ({"values"}, {"weights"}),
    "grid": (set(), {"values", "low", "high", "count"}),
}
#: Largest sweep or campaign (runs): a typo'd count should not start a year of work.
MAX_RUNS = 10_000_000


class CampaignError(GroundError):
    """A campaign file is malformed; the message names the file and the key path."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Dispersion:
    """One dispersed quantity: what it sets and how its value is chosen per run."""

    target: Target
    distribution: dist.Distribution

    @property
    def name(self) -> str:
        """``GROUP.KEY``, also the column of its values in the results."""
        return self.target.name


@dataclass(frozen=True, slots=True, kw_only=True)
class Campaign:
    """A loaded campaign file (everything checked)."""

    name: str
    description: str
    path: Path
    scenario: scenario_file.Scenario
    runs: int
    seed: int
    base: Base
    dispersions: tuple[Dispersion, ...]
    #: Files read besides the shipped defaults (the campaign, its scenario, missions, ...).
    files: tuple[Path, ...]

    @property
    def grid(self) -> tuple[Dispersion, ...]:
        """The sweep axes, in file order."""
        return tuple(d for d in self.dispersions if isinstance(d.distribution, dist.Grid))

    @property
    def has_sensors(self) -> bool:
        """Whether runs navigate on sensors (then the results have navigation errors)."""
        return self.base.environment.sensors is not None


def _fail(where: str, text: str) -> CampaignError:
    return CampaignError(f"{where}: {text}")


def _table(value: Any, where: str, allowed: set[str] | None = None) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _fail(where, f"want a table, got {type(value).__name__}")
    if allowed is not None and (extra := sorted(set(value) - allowed)):
        raise _fail(f"{where}.{extra[0]}", f"unknown key (allowed: {', '.join(sorted(allowed))})")
    return value


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(where, f"want a finite number, got {value!r}")
    return float(value)


def _integer(value: Any, where: str, *, low: int, high: int = MAX_RUNS) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise _fail(where, f"want an integer in [{low}, {high}], got {value!r}")
    return value


def _text(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise _fail(where, f"want a non-empty string, got {value!r}")
    return value


def _numbers(value: Any, where: str) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise _fail(where, "want a non-empty array of numbers")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))


def _distribution(raw: dict[str, Any], where: str) -> dist.Distribution:
    kind = raw.get("distribution")
    if kind not in _KEYS:
        raise _fail(f"{where}.distribution", f"want one of {', '.join(_KEYS)}, got {kind!r}")
    needed, optional = _KEYS[kind]
    _table(raw, where, {"distribution", *needed, *optional})
    for key in sorted(needed - set(raw)):
        raise _fail(f"{where}.{key}", f"required with distribution = {kind!r}")
    keys = ("value", "low", "high", "mean", "sd")
    num: dict[str, float] = {k: _number(raw[k], f"{where}.{k}") for k in keys if k in raw}
    if kind == "fixed":
        return dist.Fixed(value=num["value"])
    if kind in ("uniform", "normal") and num.get("low", -math.inf) > num.get("high", math.inf):
        raise _fail(f"{where}.high", f"want >= low ({num['low']:g}), got {num['high']:g}")
    if kind == "uniform":
        return dist.Uniform(low=num["low"], high=num["high"])
    if kind == "normal":
        return _normal(num, where)
    if kind == "choice":
        return _choice(raw, where)
    return _grid(raw, num, where)


def _normal(num: dict[str, float], where: str) -> dist.Normal:
    if num["sd"] < 0.0:
        raise _fail(f"{where}.sd", f"want >= 0, got {num['sd']:g}")
    normal = dist.Normal(mean=num["mean"], sd=num["sd"], low=num.get("low", -math.inf),
                         high=num.get("high", math.inf))  # fmt: skip
    if normal.sd > 0 and normal.mass < dist.MIN_NORMAL_MASS:
        raise _fail(where, f"[low, high] keeps {normal.mass:.1e} of the normal: use a uniform")
    if normal.sd == 0 and not normal.low <= normal.mean <= normal.high:
        raise _fail(f"{where}.mean", "outside [low, high]")
    return normal


def _choice(raw: dict[str, Any], where: str) -> dist.Choice:
    values = _numbers(raw["values"], f"{where}.values")
    if "weights" not in raw:
        return dist.Choice(values=values)
    weights = _numbers(raw["weights"], f"{where}.weights")
    if len(weights) != len(values):
        raise _fail(f"{where}.weights", f"want {len(values)} weights (one per value)")
    if not all(w > 0 for w in weights):
        raise _fail(f"{where}.weights", "want every weight > 0")
    return dist.Choice(values=values, weights=weights)


def _grid(raw: dict[str, Any], num: dict[str, float], where: str) -> dist.Grid:
    if "values" in raw:
        if {"low", "high", "count"} & set(raw):
            raise _fail(where, "a grid takes values, or low + high + count, not both")
        return dist.Grid(values=_numbers(raw["values"], f"{where}.values"))
    for key in ("low", "high", "count"):
        if key not in raw:
            raise _fail(f"{where}.{key}", "required for a grid without values")
    count = _integer(raw["count"], f"{where}.count", low=1)
    if count > 1 and num["low"] >= num["high"]:
        raise _fail(f"{where}.high", f"want > low ({num['low']:g}), got {num['high']:g}")
    step = (num["high"] - num["low"]) / (count - 1) if count > 1 else 0.0
    return dist.Grid(values=tuple(num["low"] + i * step for i in range(count)))


def _dispersion(name: str, raw: Any, base: Base) -> Dispersion:
    where = f"dispersions.{name}"
    table = _table(raw, where)
    try:
        tgt = target(name, base=base)
    except ValueError as exc:
        raise _fail(where, str(exc)) from None
    law = _distribution(table, where)
    _check_support(tgt, law, where)
    return Dispersion(target=tgt, distribution=law)


def _check_support(tgt: Target, law: dist.Distribution, where: str) -> None:
    """Every value ``law`` can give must be one the target takes."""
    takes = f"{tgt.name} takes {'integers ' if tgt.integer else ''}{tgt.describe_range()}"
    takes = f"{takes} {tgt.unit}".rstrip()
    values = dist.values_of(law)
    if values is not None:
        bad = next((v for v in values if not tgt.admits(v)), None)
        if bad is not None:
            raise _fail(where, f"{takes}, the distribution gives {bad:g}")
        return
    if tgt.integer:
        raise _fail(f"{where}.distribution", f"{tgt.name} is an integer: use fixed, choice or grid")
    lo, hi = dist.support(law)
    if not (lo > tgt.low if tgt.low_open else lo >= tgt.low) or hi > tgt.high:
        hint = ": truncate it (low, high)" if isinstance(law, dist.Normal) else ""
        raise _fail(where, f"{takes}, the distribution gives [{lo:g}, {hi:g}]{hint}")


def _dispersions(raw: Any, base: Base) -> tuple[Dispersion, ...]:
    groups = _table(raw, "dispersions")
    out = []
    for group, keys in groups.items():
        for key, table in _table(keys, f"dispersions.{group}").items():
            out.append(_dispersion(f"{group}.{key}", table, base))
    why = check_base({d.name for d in out}, base=base)
    if why is not None:
        raise CampaignError(f"dispersions.{why}")
    return tuple(out)


def _home(raw: Any) -> Home:
    table = _table(raw, "vehicle.home", _HOME)
    for key in ("lat_deg", "lon_deg"):
        if key not in table:
            raise _fail(f"vehicle.home.{key}", "required")
    num = {k: _number(v, f"vehicle.home.{k}") for k, v in table.items()}
    if not (abs(num["lat_deg"]) <= 90 and abs(num["lon_deg"]) <= 180):
        raise _fail("vehicle.home", "lat_deg within +-90 and lon_deg within +-180")
    return Home(lat_deg=num["lat_deg"], lon_deg=num["lon_deg"], alt_m=num.get("alt_m", 0.0),
                heading=math.radians(num.get("heading_deg", 0.0)))  # fmt: skip


def _base(raw: Any, folder: Path, files: list[Path]) -> Base:
    table = _table(raw if raw is not None else {}, "vehicle", _VEHICLE)

    def path(key: str) -> Path | None:
        if key not in table:
            return None
        p = (folder / _text(table[key], f"vehicle.{key}")).resolve()
        files.append(p)
        return p

    vehicle, gains = path("file"), path("gains")
    environment = Environment()
    if "environment" in table:
        spec = _text(table["environment"], "vehicle.environment")
        local = folder / spec
        if local.suffix == "" and not local.exists() and shipped(spec).exists():
            environment = load_environment(shipped(spec))  # in the package, not the bundle
        else:
            environment = load_environment(local.resolve())
            files.append(local.resolve())
            grid = environment.seafloor.source if environment.seafloor is not None else ""
            files.extend([Path(grid).resolve()] if grid else [])
    home = _home(table["home"]) if "home" in table else DEFAULT_HOME
    return Base(vehicle=load_params(vehicle), battery=load_battery(vehicle),
                gains=ap.load_gains(gains), environment=environment, home=home)  # fmt: skip


#: The SITL arguments of a scenario (``sitl_args``) a campaign takes, as the [vehicle] key each
#: gives when the campaign does not set it.
SCENARIO_VEHICLE_ARGS = {"--home": "home", "--environment": "environment"}


def _scenario_vehicle(args: Sequence[str], scenario: Path) -> dict[str, Any]:
    """The [vehicle] keys a scenario's ``sitl_args`` give: ``--home``, ``--environment``.

    ``--home LAT,LON,ALT,HEADING`` as ``remus-sitl`` takes it; an environment file relative
    to the scenario's folder (a shipped name as it is). Any other argument is refused: a
    campaign sets the vehicle in [vehicle] and each run's seed itself (``sensors.seed``).
    """
    where = f"{scenario.name}: scenario.sitl_args"
    out: dict[str, Any] = {}
    pairs = [a.split("=", 1) if a.startswith("--") and "=" in a else [a] for a in args]
    flat = [x for p in pairs for x in p]
    for i in range(0, len(flat), 2):
        flag, value = flat[i], flat[i + 1] if i + 1 < len(flat) else None
        key = SCENARIO_VEHICLE_ARGS.get(flag)
        if key is None or value is None:
            raise _fail("campaign.scenario", f"{where}: {flag!r} is not for a campaign, which "
                        "takes only --home and --environment from a scenario (the rest in "
                        "[vehicle], each run's seed its own: sensors.seed)")  # fmt: skip
        if key == "home":
            try:
                lat, lon, alt, hdg = (float(v) for v in value.split(","))
            except ValueError:
                raise _fail("campaign.scenario", f"{where}: --home wants LAT,LON,ALT,HEADING, "
                            f"got {value!r}") from None  # fmt: skip
            out["home"] = {"lat_deg": lat, "lon_deg": lon, "alt_m": alt, "heading_deg": hdg}
        else:
            local = scenario.parent / value
            out["environment"] = str(local.resolve()) if local.exists() else value
    return out


def _runs(head: dict[str, Any], dispersions: tuple[Dispersion, ...]) -> int:
    sizes = [len(d.distribution.values) for d in dispersions
             if isinstance(d.distribution, dist.Grid)]  # fmt: skip
    size = math.prod(sizes)
    if size > MAX_RUNS:
        raise _fail("dispersions", f"the grid has {size} points (more than {MAX_RUNS})")
    if "runs" not in head:
        if not sizes:
            raise _fail("campaign.runs", "required (no grid gives it)")
        return size
    runs = _integer(head["runs"], "campaign.runs", low=1)
    if runs % size:
        shape = " x ".join(str(s) for s in sizes)
        raise _fail("campaign.runs", f"{runs} is not a multiple of the grid's {size} ({shape})")
    return runs


def parse(data: Mapping[str, Any], path: Path) -> Campaign:
    """Validate a decoded campaign document (errors name the key path)."""
    _table(dict(data), "(top level)", _TOP)
    head = _table(data.get("campaign"), "campaign", _HEAD)
    name = _text(head.get("name"), "campaign.name")
    seed = _integer(head.get("seed"), "campaign.seed", low=0, high=2**63 - 1)
    scenario_path = (path.parent / _text(head.get("scenario"), "campaign.scenario")).resolve()
    plan = scenario_file.load(scenario_path)
    vehicle = data.get("vehicle")
    if plan.sitl_args:  # the scenario's home and water, unless [vehicle] sets its own
        given = _scenario_vehicle(plan.sitl_args, scenario_path)
        vehicle = {**given, **vehicle} if isinstance(vehicle, dict) else (
            given if vehicle is None else vehicle)  # fmt: skip
    files = [path.resolve(), scenario_path]
    files += [Path(v) for s in plan.steps for k, v in s.actions if k == "mission_upload"]
    base = _base(vehicle, path.parent, files)
    dispersions = _dispersions(data.get("dispersions", {}), base)
    return Campaign(
        name=name, description=str(head.get("description", "")), path=path, scenario=plan,
        runs=_runs(head, dispersions), seed=seed, base=base, dispersions=dispersions,
        files=tuple(dict.fromkeys(files)),
    )  # fmt: skip


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file and everything it names.

    Raises:
        CampaignError: unreadable file, bad TOML, a schema violation, or a bad scenario,
            vehicle, gains or environment file (the message names the file and the key).
    """
    file = Path(path)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CampaignError(f"{file}: {exc.strerror or exc}") from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise CampaignError(f"{file}: not valid TOML: {exc}") from exc
    try:
        return parse(data, file)
    except (CampaignError, ScenarioError) as exc:
        raise CampaignError(f"{file}: {exc}") from None
    except (VehicleFileError, ap.GainsFileError, EnvironmentFileError) as exc:
        raise CampaignError(f"{file}: {exc}") from None
