"""Environment files: the water, its current, the seafloor and the vehicle's sensors, as data.

An environment file is TOML with the sections ``[current]``, ``[seafloor]``, ``[water]``,
``[sensors.*]`` and ``[navigation]``, all optional, plus ``[meta]`` and ``[sources]`` text
tables like the vehicle file's. Values are bare numbers in the unit the key names or
``{ value, unit, source, note }`` tables. Unknown sections and keys, missing required keys,
wrong units and non-finite numbers are rejected with the file and the key path::

    coastal.toml: unknown key 'current.tide.amplitude'
    coastal.toml: sensors.dvl.bottom_sd_m_s.unit: expected "m/s", got 'cm/s'

No file (or an empty one) is the default environment: still, bottomless water with perfect
sensors, exactly today's simulation.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from sitl.ocean.current import CurrentSpec, parse_current
from sitl.ocean.fields import EnvironmentFileError, subtable
from sitl.ocean.navigation import NavSpec, parse_navigation
from sitl.ocean.seafloor import SeafloorSpec, parse_seafloor
from sitl.ocean.sensors import SensorSuite, parse_sensors
from sitl.ocean.water import WaterSpec, parse_water

_SECTIONS = ("current", "seafloor", "water", "sensors", "navigation")
_TEXT = ("meta", "sources")


@dataclass(frozen=True, slots=True, kw_only=True)
class Environment:
    """Everything outside the vehicle's hull and its sensors (None: the default of each part).

    Attributes:
        name: Human-readable name (``[meta] name``) or the file path.
        current: The current, or None for still water.
        seafloor: The seafloor, or None for bottomless water.
        water: The water density, or None for the vehicle file's own ``rho``.
        sensors: The fitted sensors, or None for perfect sensors (estimate = truth).
        navigation: Navigation-filter tuning.
        source: The file it was read from ("" for the default).
    """

    name: str = "still water (default)"
    current: CurrentSpec | None = None
    seafloor: SeafloorSpec | None = None
    water: WaterSpec | None = None
    sensors: SensorSuite | None = None
    navigation: NavSpec = field(default_factory=NavSpec)
    source: str = ""

    @property
    def is_default(self) -> bool:
        """True when the environment changes nothing: still, bottomless, perfect sensors."""
        still = self.current is None or self.current.is_still
        return still and self.seafloor is None and self.water is None and self.sensors is None


def shipped(name: str) -> Path:
    """Path of an environment shipped with the package (``sitl/ocean/data/NAME.toml``)."""
    return Path(str(resources.files("sitl.ocean") / "data" / f"{name}.toml"))


def shipped_names() -> tuple[str, ...]:
    """The names of the environments shipped with the package, sorted."""
    data = resources.files("sitl.ocean") / "data"
    return tuple(sorted(p.name[:-5] for p in data.iterdir() if p.name.endswith(".toml")))


def resolve(spec: str) -> Path:
    """A path, or the name of a shipped environment (``coastal_survey``).

    Raises:
        EnvironmentFileError: a bare name (no suffix) that is neither a file nor shipped.
    """
    path = Path(spec)
    if path.suffix == "" and not path.exists():
        if shipped(spec).exists():
            return shipped(spec)
        raise EnvironmentFileError(
            f"unknown environment {spec!r}: no such file, and not a shipped one "
            f"({', '.join(shipped_names())})"
        )
    return path


def load_environment(path: str | Path | None = None) -> Environment:
    """Read and check an environment file.

    Args:
        path: TOML file, or a shipped environment's name, or None for the default.

    Returns:
        The environment, SI units and radians.

    Raises:
        EnvironmentFileError: unreadable file, bad TOML, or a bad section, key or value;
            the message names the file and the key path.
    """
    if path is None:
        return Environment()
    p = resolve(str(path))
    try:
        with p.open("rb") as fh:
            doc = tomllib.load(fh)
    except OSError as exc:
        raise EnvironmentFileError(
            f"{p}: cannot read environment file: {exc.strerror or exc}"
        ) from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise EnvironmentFileError(f"{p}: not valid TOML: {exc}") from exc
    try:
        return _from_document(doc, base=p.parent, source=str(p))
    except EnvironmentFileError as exc:
        raise EnvironmentFileError(f"{p}: {exc}") from None


def _from_document(doc: Mapping[str, Any], *, base: Path, source: str) -> Environment:
    for section in doc:
        if section not in _SECTIONS + _TEXT:
            raise EnvironmentFileError(f"unknown section '{section}'")
    for section in _TEXT:
        for key, text in (subtable(doc, section, path=section) or {}).items():
            if not isinstance(text, str):
                raise EnvironmentFileError(f"{section}.{key}: expected a string")
    meta = subtable(doc, "meta", path="meta") or {}
    current = subtable(doc, "current", path="current")
    floor = subtable(doc, "seafloor", path="seafloor")
    water = subtable(doc, "water", path="water")
    sensors = subtable(doc, "sensors", path="sensors")
    nav = subtable(doc, "navigation", path="navigation")
    return Environment(
        name=str(meta.get("name", source)),
        current=None if current is None else parse_current(current),
        seafloor=None if floor is None else parse_seafloor(floor, base=base),
        water=None if water is None else parse_water(water),
        sensors=None if sensors is None else parse_sensors(sensors),
        navigation=NavSpec() if nav is None else parse_navigation(nav),
        source=source,
    )
