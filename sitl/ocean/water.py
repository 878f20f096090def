"""Water density, and the vehicle model it implies.

``[water] kind = "salt"`` (1025 kg/m^3) or ``"fresh"`` (998.2 kg/m^3), or an explicit
``density_kg_m3``. Without ``[water]`` the vehicle file's own ``rho`` holds and nothing changes.

A different density is applied by building the plant from adjusted parameters, never in the
kernel. Every term the water makes scales with its density; the vehicle's mass does not:

* buoyancy ``B = rho g V`` scales with rho (the hull volume V is fixed);
* every hydrodynamic coefficient, added mass and damping alike: Prestero (2001, ch. 4) forms
  each one as rho times a geometric or empirical factor (e.g. ``X_uu = -rho c_d A_f / 2``, the
  added masses from slender-body strip theory with rho), so they all scale with rho;
* propeller thrust and torque, ``T = rho D^4 K_T(J) n |n|`` (Fossen 2011, sec. 9.1), scale
  with rho at a given rpm; the steady speed at a given rpm is therefore unchanged.

So the REMUS 100, trimmed for 1030 kg/m^3 (B = 306 N > W = 299 N), weighs more than it
displaces in fresh water (B = 296.5 N) and sinks unless re-ballasted, as the real one does.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sitl.ocean.fields import EnvironmentFileError, Field, read_numbers, read_string
from sitl.plant.params import VehicleParams

#: Preset densities (kg/m^3) and their sources.
PRESETS: Mapping[str, tuple[float, str]] = {
    "fresh": (998.2, "pure water at 20 C (Tanaka et al. 2001, Metrologia 38)"),
    "salt": (1025.0, "surface seawater, S = 35 g/kg, about 18 C (UNESCO EOS-80)"),
}
_DENSITY = {"density_kg_m3": Field(unit="kg/m^3", low=900.0, high=1100.0)}


@dataclass(frozen=True, slots=True, kw_only=True)
class WaterSpec:
    """The water: density (kg/m^3) and where the number comes from."""

    density: float
    source: str = ""


def parse_water(table: Mapping[str, Any], *, path: str = "water") -> WaterSpec:
    """Read ``[water]``: a ``kind`` preset or ``density_kg_m3`` (900-1100), not both.

    Raises:
        EnvironmentFileError: a bad key or value.
    """
    kind = read_string(table, "kind", path=path)
    if kind is None:
        rho = read_numbers(table, _DENSITY, path=path, other=frozenset())["density_kg_m3"]
        return WaterSpec(density=rho, source="environment file")
    if "density_kg_m3" in table:
        raise EnvironmentFileError(f"{path}: give either kind or density_kg_m3, not both")
    read_numbers(table, {}, path=path, other=frozenset({"kind"}))
    if kind not in PRESETS:
        want = " or ".join(f'"{k}"' for k in PRESETS)
        raise EnvironmentFileError(f"{path}.kind: expected {want}, got {kind!r}")
    rho, source = PRESETS[kind]
    return WaterSpec(density=rho, source=source)


def vehicle_in_water(params: VehicleParams, water: WaterSpec | None) -> VehicleParams:
    """The vehicle's parameters in another water (see the module docstring).

    Args:
        params: The vehicle as its file describes it (in its own ``rho``).
        water: The water, or None for the vehicle's own density.

    Returns:
        ``params`` itself when the density is the vehicle's, else a scaled copy with
        ``rho`` set: B, every hydrodynamic coefficient, and the propeller thrust and torque
        scaled by ``water.density / params.rho``.
    """
    if water is None or water.density == params.rho:
        return params
    k = water.density / params.rho
    return params.replace(
        rho=water.density,
        B=params.B * k,
        hydro={name: c * k for name, c in params.hydro.items()},
        thrust_ref=params.thrust_ref * k,
        torque_ref=params.torque_ref * k,
        source=f"{params.source} in water of {water.density:g} kg/m^3",
    )
