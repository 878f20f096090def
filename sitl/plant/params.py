"""Vehicle data files: load, check and convert once.

A vehicle file is TOML. Every number is an inline table ``{ value, unit, source, note }``;
the loader checks each unit against the one this module expects, converts degrees to
radians, and rejects unknown, missing or non-finite keys with the key path in the message
(JSBSim's load-time conversion, made strict). Derived quantities (the mass matrix and its
inverse) are computed by the model from these values, never stored in the file.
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
from typing import Any

DEFAULT_VEHICLE = "remus100.toml"

_ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
_RATE_UNITS = {"deg/s": math.pi / 180.0, "rad/s": 1.0}

#: Expected unit of every hydrodynamic coefficient (Prestero's notation).
HYDRO_UNITS: Mapping[str, str] = MappingProxyType(
    {
        "X_uu": "kg/m", "X_udot": "kg", "X_wq": "kg/rad", "X_qq": "kg*m/rad",
        "X_vr": "kg/rad", "X_rr": "kg*m/rad",
        "Y_vv": "kg/m", "Y_rr": "kg*m/rad^2", "Y_uv": "kg/m", "Y_vdot": "kg",
        "Y_rdot": "kg*m/rad", "Y_ur": "kg/rad", "Y_wp": "kg/rad", "Y_pq": "kg*m/rad",
        "Y_uudr": "kg/(m*rad)",
        "Z_ww": "kg/m", "Z_qq": "kg*m/rad^2", "Z_uw": "kg/m", "Z_wdot": "kg",
        "Z_qdot": "kg*m/rad", "Z_uq": "kg/rad", "Z_vp": "kg/rad", "Z_rp": "kg/rad",
        "Z_uuds": "kg/(m*rad)",
        "K_pp": "kg*m^2/rad^2", "K_pdot": "kg*m^2/rad",
        "M_ww": "kg", "M_qq": "kg*m^2/rad^2", "M_uw": "kg", "M_wdot": "kg*m",
        "M_qdot": "kg*m^2/rad", "M_uq": "kg*m/rad", "M_vp": "kg*m/rad",
        "M_rp": "kg*m^2/rad^2", "M_uuds": "kg/rad",
        "N_vv": "kg", "N_rr": "kg*m^2/rad^2", "N_uv": "kg", "N_vdot": "kg*m",
        "N_rdot": "kg*m^2/rad", "N_ur": "kg*m/rad", "N_wp": "kg*m/rad",
        "N_pq": "kg*m^2/rad^2", "N_uudr": "kg/rad",
    }
)  # fmt: skip

#: The added-mass coefficients (the hydrodynamic part of the combined mass matrix).
ADDED_MASS = frozenset(
    {
        "X_udot",
        "Y_vdot",
        "Y_rdot",
        "Z_wdot",
        "Z_qdot",
        "K_pdot",
        "M_wdot",
        "M_qdot",
        "N_vdot",
        "N_rdot",
    }
)

# section -> key -> expected unit ("angle"/"rate" accept deg or rad and convert to rad).
_SCHEMA: dict[str, dict[str, str]] = {
    "environment": {"g": "m/s^2", "rho": "kg/m^3"},
    "mass": {"W": "N", "B": "N", "Ixx": "kg*m^2", "Iyy": "kg*m^2", "Izz": "kg*m^2"},
    "geometry": {
        "length": "m", "diameter": "m", "x_g": "m", "y_g": "m", "z_g": "m",
        "x_b": "m", "y_b": "m", "z_b": "m", "max_depth": "m",
    },
    "hydrodynamics": dict(HYDRO_UNITS),
    "fins": {"max_angle": "angle", "max_rate": "rate", "time_constant": "s"},
    "propeller": {
        "thrust_ref": "N", "torque_ref": "N*m", "rpm_ref": "rpm", "max_rpm": "rpm",
        "torque_enabled": "bool",
    },
    "engine": {"time_constant": "s"},
}  # fmt: skip
_TEXT_SECTIONS = ("meta", "sources")
#: Sections of the vehicle file that other loaders read and check (``sitl.vehicle.battery``).
OTHER_SECTIONS = frozenset({"battery"})
_VALUE_FIELDS = {"value", "unit", "source", "note"}
_CHOICE_FIELDS = {"key", "chosen", "why"}
_POSITIVE = {
    "environment.g", "environment.rho", "mass.W", "mass.B", "mass.Ixx", "mass.Iyy",
    "mass.Izz", "geometry.length", "geometry.diameter", "geometry.max_depth",
    "fins.max_angle", "fins.max_rate", "fins.time_constant", "propeller.rpm_ref",
    "propeller.max_rpm", "engine.time_constant",
}  # fmt: skip


class VehicleFileError(ValueError):
    """A vehicle file is malformed; the message names the file and the key path."""


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleParams:
    """Every number of one vehicle, SI units and radians.

    Attributes:
        name: Human-readable vehicle name.
        g: Gravity (m/s^2). rho: Water density (kg/m^3).
        W: Weight (N). B: Buoyancy when fully submerged (N).
        Ixx, Iyy, Izz: Moments of inertia about the CB (kg*m^2), products zero.
        length, diameter: Hull length and maximum diameter (m).
        r_g, r_b: CG and CB relative to the body origin (the CB), body FRD (m).
        max_depth: Rated depth (m).
        hydro: Prestero's combined hydrodynamic coefficients (SI, see HYDRO_UNITS).
        fin_max: Stern-plane and rudder deflection limit (rad).
        fin_rate_max: Fin slew-rate limit (rad/s). fin_time_constant: Servo lag (s).
        thrust_ref, torque_ref: Propeller thrust (N) and roll torque (N*m) at rpm_ref.
        rpm_ref: Reference propeller speed of the thrust law (rpm).
        max_rpm: Engine command limit (rpm).
        torque_enabled: Whether the propeller roll torque is applied.
        engine_time_constant: First-order rpm lag (s).
        source: Where the parameters came from (file path or "scaled ...").
        mass_scale: Factor on the mass implied by W (1 for a real vehicle; see scaled()).
    """

    name: str
    g: float
    rho: float
    W: float
    B: float
    Ixx: float
    Iyy: float
    Izz: float
    length: float
    diameter: float
    r_g: tuple[float, float, float]
    r_b: tuple[float, float, float]
    max_depth: float
    hydro: Mapping[str, float]
    fin_max: float
    fin_rate_max: float
    fin_time_constant: float
    thrust_ref: float
    torque_ref: float
    rpm_ref: float
    max_rpm: float
    torque_enabled: bool
    engine_time_constant: float
    source: str = ""
    mass_scale: float = 1.0

    @property
    def m(self) -> float:
        """Mass m = mass_scale * W / g (kg); mass_scale is 1 except in deliberately wrong models."""
        return self.mass_scale * self.W / self.g

    def replace(self, **changes: Any) -> VehicleParams:
        """Return a copy with some fields changed (hydro given as a plain mapping is frozen)."""
        if "hydro" in changes:
            changes["hydro"] = MappingProxyType(dict(changes["hydro"]))
        return dataclasses.replace(self, **changes)

    def scaled(self, *, hydro: float = 1.0, mass: float = 1.0) -> VehicleParams:
        """A deliberately wrong copy for robustness studies.

        Args:
            hydro: Factor on every hydrodynamic coefficient, added mass included.
            mass: Factor on the whole combined mass matrix: rigid-body mass and inertias and
                the added-mass terms (weight and buoyancy are kept).

        Returns:
            The scaled parameters.
        """
        coeffs = {k: v * hydro * (mass if k in ADDED_MASS else 1.0) for k, v in self.hydro.items()}
        return self.replace(
            hydro=coeffs,
            mass_scale=self.mass_scale * mass,
            Ixx=self.Ixx * mass,
            Iyy=self.Iyy * mass,
            Izz=self.Izz * mass,
            source=f"{self.source} scaled hydro x{hydro} mass x{mass}",
        )


def default_vehicle_path() -> Path:
    """Path of the REMUS 100 data file shipped with the package."""
    return Path(str(resources.files("sitl.plant") / "data" / DEFAULT_VEHICLE))


def load_params(path: str | Path | None = None) -> VehicleParams:
    """Read and check a vehicle file.

    Args:
        path: TOML vehicle file; None for the shipped REMUS 100.

    Returns:
        The parameters in SI units and radians.

    Raises:
        VehicleFileError: unreadable file, bad TOML, unknown/missing/non-finite key or a
            unit other than the one expected. The message names the file and the key path.
    """
    p, doc = read_document(path)
    try:
        return _from_document(doc, source=str(p))
    except VehicleFileError as exc:
        raise VehicleFileError(f"{p}: {exc}") from None


def read_document(path: str | Path | None = None) -> tuple[Path, Mapping[str, Any]]:
    """The parsed TOML of a vehicle file (None: the shipped REMUS 100), unchecked.

    Raises:
        VehicleFileError: the file cannot be read or is not valid TOML.
    """
    p = Path(path) if path is not None else default_vehicle_path()
    try:
        with p.open("rb") as fh:
            return p, tomllib.load(fh)
    except OSError as exc:
        raise VehicleFileError(f"{p}: cannot read vehicle file: {exc.strerror or exc}") from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise VehicleFileError(f"{p}: not valid TOML: {exc}") from exc


def _from_document(doc: Mapping[str, Any], *, source: str) -> VehicleParams:
    known = set(_SCHEMA) | set(_TEXT_SECTIONS) | {"choices"} | OTHER_SECTIONS
    for section in doc:
        if section not in known:
            raise VehicleFileError(f"unknown section '{section}'")
    for section in _TEXT_SECTIONS:
        for key, text in _table(doc, section).items():
            if not isinstance(text, str):
                raise VehicleFileError(f"{section}.{key}: expected a string")
    _check_choices(doc.get("choices", []))
    for section, keys in _SCHEMA.items():
        for key in _table(doc, section):
            if key not in keys:
                raise VehicleFileError(f"unknown key '{section}.{key}'")
    v = {
        f"{s}.{k}": _value(doc, s, k, unit)
        for s, keys in _SCHEMA.items()
        for k, unit in keys.items()
    }
    for key in _POSITIVE:
        if not v[key] > 0.0:
            raise VehicleFileError(f"{key}: must be positive, got {v[key]}")
    meta = _table(doc, "meta")
    geo = "geometry."
    return VehicleParams(
        name=str(meta.get("name", source)),
        g=v["environment.g"],
        rho=v["environment.rho"],
        W=v["mass.W"],
        B=v["mass.B"],
        Ixx=v["mass.Ixx"],
        Iyy=v["mass.Iyy"],
        Izz=v["mass.Izz"],
        length=v[geo + "length"],
        diameter=v[geo + "diameter"],
        r_g=(v[geo + "x_g"], v[geo + "y_g"], v[geo + "z_g"]),
        r_b=(v[geo + "x_b"], v[geo + "y_b"], v[geo + "z_b"]),
        max_depth=v[geo + "max_depth"],
        hydro=MappingProxyType({k: v[f"hydrodynamics.{k}"] for k in HYDRO_UNITS}),
        fin_max=v["fins.max_angle"],
        fin_rate_max=v["fins.max_rate"],
        fin_time_constant=v["fins.time_constant"],
        thrust_ref=v["propeller.thrust_ref"],
        torque_ref=v["propeller.torque_ref"],
        rpm_ref=v["propeller.rpm_ref"],
        max_rpm=v["propeller.max_rpm"],
        torque_enabled=bool(v["propeller.torque_enabled"]),
        engine_time_constant=v["engine.time_constant"],
        source=source,
    )


def section_table(doc: Mapping[str, Any], section: str) -> Mapping[str, Any]:
    """One section of a vehicle document ({} when absent); VehicleFileError if not a table."""
    return _table(doc, section)


def section_value(doc: Mapping[str, Any], section: str, key: str, unit: str) -> float:
    """One ``{ value, unit, source }`` number of a section, checked and converted to SI.

    ``unit`` is the expected unit ("angle"/"rate" accept deg or rad, "bool" a TOML boolean).

    Raises:
        VehicleFileError: missing key, unknown field, non-finite value or wrong unit (the
            message names the key path).
    """
    return _value(doc, section, key, unit)


def _table(doc: Mapping[str, Any], section: str) -> Mapping[str, Any]:
    table = doc.get(section, {})
    if not isinstance(table, Mapping):
        raise VehicleFileError(f"'{section}' must be a table")
    return table


def _value(doc: Mapping[str, Any], section: str, key: str, unit: str) -> float:
    path = f"{section}.{key}"
    table = _table(doc, section)
    if key not in table:
        raise VehicleFileError(f"missing key '{path}'")
    item = table[key]
    if unit == "bool":
        if not isinstance(item, bool):
            raise VehicleFileError(f"{path}: expected true or false, got {item!r}")
        return float(item)
    if not isinstance(item, Mapping):
        raise VehicleFileError(f'{path}: expected {{ value = ..., unit = "{unit}" }}')
    for field in item:
        if field not in _VALUE_FIELDS:
            raise VehicleFileError(f"unknown field '{path}.{field}'")
    raw = item.get("value")
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise VehicleFileError(f"{path}.value: expected a number, got {raw!r}")
    if not math.isfinite(raw):
        raise VehicleFileError(f"{path}.value: must be finite, got {raw}")
    given = item.get("unit")
    factors = {"angle": _ANGLE_UNITS, "rate": _RATE_UNITS}.get(unit, {unit: 1.0})
    if given not in factors:
        want = " or ".join(f'"{u}"' for u in factors)
        raise VehicleFileError(f"{path}.unit: expected {want}, got {given!r}")
    return float(raw) * factors[given]


def _check_choices(choices: Any) -> None:
    if not isinstance(choices, list):
        raise VehicleFileError("'choices' must be an array of tables ([[choices]])")
    for i, choice in enumerate(choices):
        if not isinstance(choice, Mapping) or set(choice) != _CHOICE_FIELDS:
            raise VehicleFileError(f"choices[{i}]: needs exactly the keys key, chosen, why")
