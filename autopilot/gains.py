"""Gains and limits of the autopilot: a data file with units, converted once at load.

``data/gains.toml`` holds every gain and limit as ``{ value, unit, note }`` in sections. The
loader checks each unit against the one expected here, converts degrees to radians, and
rejects unknown, missing, non-finite or out-of-range keys with the key path in the message.
``Gains.replace`` applies the same checks to run-time changes; ``PARAMS`` names each gain for
MAVLink (ArduPilot style, <= 16 characters) with its wire unit in ``PARAM_UNITS``.

Loop gains are the paper's K1, K2 (K3 for the pitch integral) at the reference speed
``speed_ref``; the controller scales every loop's poles with speed (see ``autopilot.ndi``).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from autopilot.types import Packed


class GainsFileError(ValueError):
    """A gains file is malformed; the message names the file and the key path."""


class _Entry(NamedTuple):
    section: str
    key: str
    unit: str  # unit in the file and on the wire
    param: str  # MAVLink parameter name
    lo: float  # inclusive bounds in file units
    hi: float


_D = math.pi / 180.0
_FACTORS = {"deg": _D, "deg/s": _D, "deg/s^2": _D, "deg/s^3": _D, "deg*s": _D}

# field -> entry; field names are section_key.
_SCHEMA: Mapping[str, _Entry] = MappingProxyType(
    {
        "fin_max": _Entry("limits", "fin_max", "deg", "NDI_FIN_MAX", 0.5, 45.0),
        "pitch_max": _Entry("limits", "pitch_max", "deg", "NDI_PIT_MAX", 1.0, 60.0),
        "pitch_rate_max": _Entry("limits", "pitch_rate_max", "deg/s", "NDI_PIT_RMAX", 0.5, 90.0),
        "yaw_rate_max": _Entry("limits", "yaw_rate_max", "deg/s", "NDI_YAW_RMAX", 0.5, 90.0),
        "depth_max": _Entry("limits", "depth_max", "m", "NDI_DEP_MAX", 0.0, 11000.0),
        "rpm_max": _Entry("limits", "rpm_max", "rpm", "NDI_RPM_MAX", 1.0, 1e5),
        "speed_max": _Entry("limits", "speed_max", "m/s", "NDI_SPD_MAX", 0.1, 20.0),
        "depth_k1": _Entry("depth", "k1", "1/s", "NDI_DEP_K1", 0.0, 10.0),
        "depth_k2": _Entry("depth", "k2", "1/s^2", "NDI_DEP_K2", 0.0, 10.0),
        "depth_int_max": _Entry("depth", "int_max", "m*s", "NDI_DEP_IMAX", 0.0, 1e3),
        "depth_dive_pitch": _Entry("depth", "dive_pitch", "deg", "NDI_DEP_DIVE", 1.0, 60.0),
        "depth_ref_omega": _Entry("depth", "ref_omega", "1/s", "NDI_DEP_RW", 0.01, 10.0),
        "depth_ref_accel": _Entry("depth", "ref_accel", "1/m", "NDI_DEP_RACC", 1e-4, 10.0),
        "depth_filter_omega": _Entry("depth", "filter_omega", "1/s", "NDI_DEP_FW", 0.1, 50.0),
        "pitch_k1": _Entry("pitch", "k1", "1/s", "NDI_PIT_K1", 0.0, 100.0),
        "pitch_k2": _Entry("pitch", "k2", "1/s^2", "NDI_PIT_K2", 0.0, 1e4),
        "pitch_k3": _Entry("pitch", "k3", "1/s^3", "NDI_PIT_K3", 0.0, 1e5),
        "pitch_int_max": _Entry("pitch", "int_max", "deg*s", "NDI_PIT_IMAX", 0.0, 1e3),
        "pitch_ref_omega": _Entry("pitch", "ref_omega", "1/s", "NDI_PIT_RW", 0.01, 50.0),
        "pitch_accel_frac": _Entry("pitch", "accel_frac", "1", "NDI_PIT_AFRAC", 0.01, 1.0),
        "heading_k1": _Entry("heading", "k1", "1/s", "NDI_HDG_K1", 0.0, 10.0),
        "heading_k2": _Entry("heading", "k2", "1/s^2", "NDI_HDG_K2", 0.0, 10.0),
        "heading_int_max": _Entry("heading", "int_max", "deg*s", "NDI_HDG_IMAX", 0.0, 1e4),
        "heading_ref_omega": _Entry("heading", "ref_omega", "1/s", "NDI_HDG_RW", 0.01, 10.0),
        "heading_rate_frac": _Entry("heading", "rate_frac", "1", "NDI_HDG_RFRAC", 0.05, 1.0),
        "heading_accel_frac": _Entry("heading", "accel_frac", "1", "NDI_HDG_AFRAC", 0.01, 1.0),
        "yaw_rate_k1": _Entry("yaw_rate", "k1", "1/s", "NDI_YR_K1", 0.0, 100.0),
        "yaw_rate_k2": _Entry("yaw_rate", "k2", "1/s^2", "NDI_YR_K2", 0.0, 1e4),
        "yaw_rate_int_max": _Entry("yaw_rate", "int_max", "deg", "NDI_YR_IMAX", 0.0, 1e3),
        "yaw_rate_ref_omega": _Entry("yaw_rate", "ref_omega", "1/s", "NDI_YR_RW", 0.01, 50.0),
        "yaw_rate_accel_frac": _Entry("yaw_rate", "accel_frac", "1", "NDI_YR_AFRAC", 0.01, 1.0),
        "yaw_rate_jerk": _Entry("yaw_rate", "jerk_max", "deg/s^3", "NDI_YR_JERK", 0.1, 1e4),
        "yaw_rate_roll_k": _Entry("yaw_rate", "roll_k", "1", "NDI_YR_ROLL_K", 0.0, 0.5),
        "speed_kp": _Entry("speed", "kp", "1/s", "NDI_SPD_KP", 0.0, 100.0),
        "speed_ki": _Entry("speed", "ki", "1/s^2", "NDI_SPD_KI", 0.0, 100.0),
        "speed_int_max": _Entry("speed", "int_max", "m", "NDI_SPD_IMAX", 0.0, 1e3),
        "speed_accel": _Entry("speed", "accel_max", "m/s^2", "NDI_SPD_ACC", 0.001, 10.0),
        "speed_ref": _Entry("inversion", "speed_ref", "m/s", "NDI_SPD_REF", 0.1, 20.0),
        "speed_min": _Entry("inversion", "speed_min", "m/s", "NDI_SPD_MIN", 0.01, 5.0),
        "sched_min": _Entry("inversion", "sched_min", "1", "NDI_SCHED_MIN", 0.05, 1.0),
        "g_min": _Entry("inversion", "g_min", "1/s^2", "NDI_G_MIN", 1e-6, 100.0),
        "bump_tau": _Entry("inversion", "bump_tau", "s", "NDI_BUMP_TAU", 0.01, 60.0),
    }
)

#: MAVLink parameter name -> Gains field name.
PARAMS: Mapping[str, str] = MappingProxyType({e.param: f for f, e in _SCHEMA.items()})
#: MAVLink parameter name -> unit of its value on the wire (angles in degrees).
PARAM_UNITS: Mapping[str, str] = MappingProxyType({e.param: e.unit for e in _SCHEMA.values()})
#: MAVLink parameter name -> accepted (low, high), inclusive, in its wire unit.
PARAM_RANGES: Mapping[str, tuple[float, float]] = MappingProxyType(
    {e.param: (e.lo, e.hi) for e in _SCHEMA.values()}
)


@dataclass(frozen=True, slots=True, kw_only=True)
class Gains(Packed):
    """Every gain and limit, SI and radians (the file's meaning and units: data/gains.toml).

    ``fin_max`` must equal the vehicle's fin limit: the SITL passes the vehicle's value with
    ``gains.replace(fin_max=model.params.fin_max)`` (the autopilot cannot import the plant).

    ``vector`` is every field in its order, packed for the compiled control law
    (``autopilot.layout`` G_* indices): read-only, derived at construction, not a field.
    """

    fin_max: float
    pitch_max: float
    pitch_rate_max: float
    yaw_rate_max: float
    depth_max: float
    rpm_max: float
    speed_max: float
    depth_k1: float
    depth_k2: float
    depth_int_max: float
    depth_dive_pitch: float
    depth_ref_omega: float
    depth_ref_accel: float
    depth_filter_omega: float
    pitch_k1: float
    pitch_k2: float
    pitch_k3: float
    pitch_int_max: float
    pitch_ref_omega: float
    pitch_accel_frac: float
    heading_k1: float
    heading_k2: float
    heading_int_max: float
    heading_ref_omega: float
    heading_rate_frac: float
    heading_accel_frac: float
    yaw_rate_k1: float
    yaw_rate_k2: float
    yaw_rate_int_max: float
    yaw_rate_ref_omega: float
    yaw_rate_accel_frac: float
    yaw_rate_jerk: float
    yaw_rate_roll_k: float
    speed_kp: float
    speed_ki: float
    speed_int_max: float
    speed_accel: float
    speed_ref: float
    speed_min: float
    sched_min: float
    g_min: float
    bump_tau: float

    def __post_init__(self) -> None:
        for name in _SCHEMA:
            _check(name, getattr(self, name), where=name)
        self._pack()

    @property
    def vector(self) -> npt.NDArray[np.float64]:
        """The gains packed in field order (``autopilot.layout`` G_*), read-only."""
        try:
            v: npt.NDArray[np.float64] = self._vector
        except AttributeError:  # unpickled: the slot is not part of the dataclass state
            v = self._pack()
        return v

    def _pack(self) -> npt.NDArray[np.float64]:
        # Read-only like the plant's coefficients: the compiled law is specialised for it.
        v = np.array([float(getattr(self, name)) for name in _SCHEMA])
        v.setflags(write=False)
        object.__setattr__(self, "_vector", v)
        return v

    def replace(self, **changes: float) -> Gains:
        """A validated copy with some fields changed (SI units, radians).

        Raises:
            ValueError: unknown field, non-finite or out-of-range value (named in the message).
        """
        unknown = sorted(set(changes) - set(_SCHEMA))
        if unknown:
            raise ValueError(f"unknown gain(s) {unknown}; known: {sorted(_SCHEMA)}")
        return dataclasses.replace(self, **changes)


def _check(name: str, value: Any, *, where: str) -> None:
    """Raise ValueError unless value is a finite number within the field's bounds (SI)."""
    e = _SCHEMA[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where}: want a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{where}: want a finite number, got {value}")
    f = _FACTORS.get(e.unit, 1.0)
    if not e.lo * f <= value <= e.hi * f:
        raise ValueError(
            f"{where}: {value / f:g} {e.unit} is outside [{e.lo:g}, {e.hi:g}] {e.unit}"
        )


def default_gains_path() -> Path:
    """Path of the gains file shipped with the package."""
    return Path(str(resources.files("autopilot") / "data" / "gains.toml"))


def load_gains(path: str | Path | None = None) -> Gains:
    """Read, check and convert a gains file.

    Args:
        path: TOML gains file; None for the shipped ``autopilot/data/gains.toml``.

    Returns:
        The gains in SI units and radians.

    Raises:
        GainsFileError: unreadable file, bad TOML, unknown/missing/non-finite key, wrong unit
            or out-of-range value; the message names the file and the key path.
    """
    p = Path(path) if path is not None else default_gains_path()
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise GainsFileError(f"{p}: cannot read gains file: {exc}") from exc
    by_path = {f"{e.section}.{e.key}": f for f, e in _SCHEMA.items()}
    sections = {e.section for e in _SCHEMA.values()}
    values: dict[str, float] = {}
    for section, table in doc.items():
        if section == "meta":
            continue
        if section not in sections or not isinstance(table, dict):
            raise GainsFileError(f"{p}: unknown section [{section}]")
        for key, item in table.items():
            kp = f"{section}.{key}"
            if kp not in by_path:
                raise GainsFileError(f"{p}: unknown key {kp}")
            values[by_path[kp]] = _read_value(p, kp, item, by_path[kp])
    missing = sorted(k for k, f in by_path.items() if f not in values)
    if missing:
        raise GainsFileError(f"{p}: missing key(s) {', '.join(missing)}")
    return Gains(**values)


def _read_value(p: Path, kp: str, item: Any, field: str) -> float:
    e = _SCHEMA[field]
    if not isinstance(item, dict) or "value" not in item or "unit" not in item:
        raise GainsFileError(f'{p}: {kp}: want {{ value = ..., unit = "{e.unit}" }}')
    extra = sorted(set(item) - {"value", "unit", "note"})
    if extra:
        raise GainsFileError(f"{p}: {kp}: unknown field(s) {extra}")
    if item["unit"] != e.unit:
        raise GainsFileError(f"{p}: {kp}: want unit {e.unit!r}, got {item['unit']!r}")
    value = item["value"]
    f = _FACTORS.get(e.unit, 1.0)
    try:
        _check(field, value * f if isinstance(value, int | float) else value, where=kp)
    except ValueError as exc:
        raise GainsFileError(f"{p}: {exc}") from exc
    return float(value) * f


def gains_to_params(g: Gains) -> dict[str, float]:
    """Every gain as a MAVLink parameter in its wire unit (PARAM_UNITS)."""
    return {e.param: getattr(g, f) / _FACTORS.get(e.unit, 1.0) for f, e in _SCHEMA.items()}


def gains_from_params(g: Gains, params: Mapping[str, float]) -> Gains:
    """A copy of g with some MAVLink parameters (wire units) applied.

    Raises:
        ValueError: unknown parameter name, non-finite or out-of-range value.
    """
    changes: dict[str, float] = {}
    for name, wire in params.items():
        field = PARAMS.get(name)
        if field is None:
            raise ValueError(f"unknown parameter {name!r}")
        e = _SCHEMA[field]
        if isinstance(wire, bool) or not isinstance(wire, int | float) or not math.isfinite(wire):
            raise ValueError(f"{name}: want a finite number, got {wire!r}")
        if not e.lo <= wire <= e.hi:
            raise ValueError(f"{name}: {wire:g} {e.unit} is outside [{e.lo:g}, {e.hi:g}]")
        changes[field] = float(wire) * _FACTORS.get(e.unit, 1.0)
    return g.replace(**changes)
