"""Strict reading of environment-file tables: units checked, converted once, key paths named.

The environment file follows the vehicle file's convention (``sitl.plant.params``): every
number is either a bare number in the unit its key names, or an inline table
``{ value, unit, source, note }`` whose ``unit`` must be that unit. Keys carry their unit as
a suffix (``speed_m_s``, ``toward_deg``, ``depth_m``) because the issue and the users write
them that way; the schema of each section says which unit a key has, the loader converts
degrees, hours and deg/h/sqrt(h) to SI once, and rejects unknown, missing or non-finite
values with the key path in the message.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

#: Accepted units and their factor to SI (rad for angles, rad/s for rates, s for times).
UNITS: Mapping[str, float] = {
    "1": 1.0,
    "m": 1.0,
    "m/s": 1.0,
    "s": 1.0,
    "h": 3600.0,
    "Hz": 1.0,
    "kg/m^3": 1.0,
    "deg": math.pi / 180.0,
    "deg/s": math.pi / 180.0,
    # Rate random walk (IEEE Std 952 notation): deg/h per sqrt(h) -> rad/s per sqrt(s).
    "deg/h/sqrt(h)": math.pi / 180.0 / 3600.0 / 60.0,
}
_VALUE_FIELDS = frozenset({"value", "unit", "source", "note"})


class EnvironmentFileError(ValueError):
    """An environment file is malformed; the message names the file and the key path."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Field:
    """One numeric key of a section.

    Attributes:
        unit: The key's unit (a key of ``UNITS``).
        default: Value in the file's unit when the key is absent; None makes it required.
        low: Smallest allowed value in the file's unit (inclusive), or None.
        high: Largest allowed value in the file's unit (inclusive), or None.
        positive: The value must be > 0.
    """

    unit: str
    default: float | None = None
    low: float | None = None
    high: float | None = None
    positive: bool = False


def subtable(doc: Mapping[str, Any], key: str, *, path: str) -> Mapping[str, Any] | None:
    """The table ``doc[key]`` or None when absent.

    Raises:
        EnvironmentFileError: ``doc[key]`` exists but is not a table.
    """
    if key not in doc:
        return None
    item = doc[key]
    if not isinstance(item, Mapping):
        raise EnvironmentFileError(f"'{path}' must be a table")
    return item


def check_keys(table: Mapping[str, Any], allowed: set[str] | frozenset[str], *, path: str) -> None:
    """Reject any key of ``table`` not in ``allowed`` (message: the full key path)."""
    for key in table:
        if key not in allowed:
            raise EnvironmentFileError(f"unknown key '{path}.{key}'")


def read_numbers(
    table: Mapping[str, Any], schema: Mapping[str, Field], *, path: str, other: frozenset[str]
) -> dict[str, float]:
    """Read every schema key of a section, in SI units.

    Args:
        table: The section.
        schema: Numeric keys of the section.
        path: Key path of the section, for messages (e.g. ``sensors.dvl``).
        other: Non-numeric keys the caller reads itself (accepted, not read here).

    Returns:
        Key -> value in SI units (radians, seconds, rad/s ...).

    Raises:
        EnvironmentFileError: unknown key, missing required key, bad value, wrong unit,
            non-finite or out-of-range value.
    """
    check_keys(table, set(schema) | other, path=path)
    out: dict[str, float] = {}
    for key, spec in schema.items():
        raw = _number(table, key, spec, path=f"{path}.{key}")
        out[key] = raw * UNITS[spec.unit]
    return out


def _number(table: Mapping[str, Any], key: str, spec: Field, *, path: str) -> float:
    if key not in table:
        if spec.default is None:
            raise EnvironmentFileError(f"missing key '{path}'")
        return spec.default
    item = table[key]
    where = path
    if isinstance(item, Mapping):
        for f in item:
            if f not in _VALUE_FIELDS:
                raise EnvironmentFileError(f"unknown field '{path}.{f}'")
        if item.get("unit") != spec.unit:
            raise EnvironmentFileError(
                f'{path}.unit: expected "{spec.unit}", got {item.get("unit")!r}'
            )
        item, where = item.get("value"), f"{path}.value"
    if isinstance(item, bool) or not isinstance(item, int | float):
        raise EnvironmentFileError(f"{where}: expected a number, got {item!r}")
    value = float(item)
    if not math.isfinite(value):
        raise EnvironmentFileError(f"{where}: must be finite, got {value}")
    _check_range(value, spec, where=where)
    return value


def _check_range(value: float, spec: Field, *, where: str) -> None:
    if spec.positive and not value > 0.0:
        raise EnvironmentFileError(f"{where}: must be positive, got {value}")
    if spec.low is not None and value < spec.low:
        raise EnvironmentFileError(f"{where}: must be >= {spec.low:g}, got {value}")
    if spec.high is not None and value > spec.high:
        raise EnvironmentFileError(f"{where}: must be <= {spec.high:g}, got {value}")


def read_string(table: Mapping[str, Any], key: str, *, path: str) -> str | None:
    """The string ``table[key]``, or None when absent.

    Raises:
        EnvironmentFileError: present but not a string.
    """
    if key not in table:
        return None
    value = table[key]
    if not isinstance(value, str):
        raise EnvironmentFileError(f"{path}.{key}: expected a string, got {value!r}")
    return value


def read_rows(table: Mapping[str, Any], key: str, *, path: str) -> list[Mapping[str, Any]]:
    """The array of tables ``table[key]`` (``[[path.key]]`` in TOML), [] when absent.

    Raises:
        EnvironmentFileError: present but not an array of tables.
    """
    rows = table.get(key, [])
    if not isinstance(rows, list) or not all(isinstance(r, Mapping) for r in rows):
        raise EnvironmentFileError(f"'{path}.{key}' must be an array of tables ([[{path}.{key}]])")
    return rows
