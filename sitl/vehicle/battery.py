"""The vehicle's battery: data from the vehicle file and its discharge in simulated time (pure).

The ``[battery]`` section of the vehicle file (REMUS 100: about 1 kWh of Li-ion) gives the
pack: cells in series, the open-circuit voltage of one cell against state of charge, the
internal resistance, the nominal voltage (the capacity in Ah is energy / nominal voltage),
the hotel load (computers, sensors, modem: drawn whenever the vehicle is powered) and the
propulsion efficiency (battery to the water, motor x gearbox x propeller). Each step the
electrical power is

    P = P_hotel + |T * u_r| / eta_prop

with T the propeller thrust (N, the plant's law at the propeller's speed) and u_r the surge
speed through the water (m/s). The pack delivers P at its terminals, V = OCV(soc) - I * R, so

    I = (OCV - sqrt(OCV^2 - 4 R P)) / (2 R)

(the smaller root: the one a real pack runs on). Charge and energy are integrated over the
step; the state of charge is 1 - used / capacity. An empty pack delivers nothing.

Limitation, stated: thrust x speed is the power the propeller puts into the water, so a
propeller turning against a vehicle at rest (bollard pull) costs no propulsion power here.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autopilot.jit import jitable
from sitl.plant import VehicleFileError, read_document, section_table, section_value

SECTION = "battery"
#: Key -> expected unit of the scalar entries of ``[battery]``.
SCALARS: Mapping[str, str] = {
    "energy": "W*h", "cells_series": "1", "nominal_cell_voltage": "V",
    "internal_resistance": "ohm", "hotel_power": "W", "propulsion_efficiency": "1",
}  # fmt: skip
#: The open-circuit curve: state of charge (0..1, rising) and cell voltage (V) at each.
CURVE = {"ocv_soc": "1", "ocv_cell_voltage": "V"}
#: The nominal voltage may differ this much (fraction) from the curve's mean.
NOMINAL_TOLERANCE = 0.05
#: Time constant of the current filter behind the remaining-time estimate (s).
CURRENT_FILTER_S = 10.0


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryParams:
    """One pack (SI).

    Attributes:
        energy_wh: Rated energy (W*h).
        cells: Cells in series.
        nominal_v: Nominal pack voltage (V).
        resistance_ohm: Internal resistance of the pack (ohm).
        hotel_w: Hotel load (W).
        efficiency: Propulsion efficiency, battery to water (0..1].
        soc: State-of-charge points of the open-circuit curve (0..1, rising).
        ocv_v: Pack open-circuit voltage at each point (V).
        source: Where the data came from.
    """

    energy_wh: float
    cells: int
    nominal_v: float
    resistance_ohm: float
    hotel_w: float
    efficiency: float
    soc: tuple[float, ...]
    ocv_v: tuple[float, ...]
    source: str = ""

    @property
    def capacity_ah(self) -> float:
        """Rated capacity (A*h) = energy / nominal voltage."""
        return self.energy_wh / self.nominal_v

    def ocv(self, soc: float) -> float:
        """Pack open-circuit voltage (V) at a state of charge (0..1, clamped)."""
        return ocv_at(soc, self.soc, self.ocv_v)


@jitable
def ocv_at(soc: float, xs: Any, ys: Any) -> float:
    """The open-circuit curve (points xs rising from 0 to 1, values ys) at soc, clamped.

    Linear between points; the same arithmetic from Python (tuples) and inside compiled
    code (arrays: the core's 10 Hz tick, ``sitl.vehicle.energy.quiet_tick``).
    """
    if soc <= 0.0:
        return float(ys[0])
    n = len(xs)
    if soc >= 1.0:
        return float(ys[n - 1])
    i = 0  # the last point at or below soc: xs[0] = 0 <= soc < 1 = xs[-1]
    while i + 2 < n and xs[i + 1] <= soc:
        i += 1
    return float(ys[i] + (soc - xs[i]) / (xs[i + 1] - xs[i]) * (ys[i + 1] - ys[i]))


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryState:
    """The pack now.

    Attributes:
        used_ah: Charge drawn since full (A*h).
        used_wh: Energy delivered at the terminals since full (W*h).
        voltage_v: Terminal voltage (V).
        current_a: Current drawn (A, + discharging).
        power_w: Power drawn (W).
        current_filtered_a: Low-passed current for the remaining-time estimate (A).
    """

    used_ah: float = 0.0
    used_wh: float = 0.0
    voltage_v: float = 0.0
    current_a: float = 0.0
    power_w: float = 0.0
    current_filtered_a: float = 0.0

    def soc(self, params: BatteryParams) -> float:
        """State of charge (0..1)."""
        return soc_of(self.used_ah, params.capacity_ah)

    def remaining_ah(self, params: BatteryParams) -> float:
        """Charge left (A*h)."""
        return max(0.0, params.capacity_ah - self.used_ah)

    def time_remaining_s(self, params: BatteryParams) -> float | None:
        """Time to empty at the filtered current (s), or None while no current flows."""
        left = time_left_s(self.used_ah, params.capacity_ah, self.current_filtered_a)
        return None if math.isnan(left) else left


@jitable
def soc_of(used_ah: float, capacity_ah: float) -> float:
    """State of charge (0..1) of a pack of that capacity with that charge drawn (A*h)."""
    return max(0.0, 1.0 - used_ah / capacity_ah)


@jitable
def time_left_s(used_ah: float, capacity_ah: float, filtered_a: float) -> float:
    """Time to empty at the filtered current (s); NaN while no current flows."""
    if filtered_a <= 1e-6:
        return math.nan
    return max(0.0, capacity_ah - used_ah) / filtered_a * 3600.0


def full(params: BatteryParams, *, soc: float = 1.0) -> BatteryState:
    """A pack at rest at a state of charge (0..1), no load."""
    used = (1.0 - min(max(soc, 0.0), 1.0)) * params.capacity_ah
    return BatteryState(used_ah=used, voltage_v=params.ocv(soc))


@jitable
def propulsion_power(thrust_n: float, speed_m_s: float, efficiency: float) -> float:
    """Electrical power the propeller draws (W): |thrust (N) x speed through water (m/s)| / eta."""
    return abs(thrust_n * speed_m_s) / efficiency


@jitable
def terminal_current(ocv_v: float, power_w: float, resistance_ohm: float) -> float:
    """Current (A) at which a pack of open-circuit voltage ocv_v delivers power_w at its terminals.

    Beyond the pack's maximum power (OCV^2 / 4R) the current at maximum power is returned.
    """
    if power_w <= 0.0 or ocv_v <= 0.0:
        return 0.0
    if resistance_ohm <= 0.0:
        return power_w / ocv_v
    disc = ocv_v * ocv_v - 4.0 * resistance_ohm * power_w
    return (ocv_v - math.sqrt(max(disc, 0.0))) / (2.0 * resistance_ohm)


def discharge(
    state: BatteryState, *, power_w: float, params: BatteryParams, dt: float
) -> BatteryState:
    """The pack after delivering ``power_w`` (W) for ``dt`` (s); an empty pack delivers nothing."""
    used_ah, used_wh, volts, current, power, filt = discharge_values(
        state.used_ah, state.used_wh, state.current_filtered_a, power_w, dt, params.capacity_ah,
        params.resistance_ohm, params.soc, params.ocv_v,
    )  # fmt: skip
    return BatteryState(used_ah=used_ah, used_wh=used_wh, voltage_v=volts, current_a=current,
                        power_w=power, current_filtered_a=filt)  # fmt: skip


@jitable
def discharge_values(
    used_ah: float, used_wh: float, filtered_a: float, power_w: float, dt: float,
    capacity_ah: float, resistance_ohm: float, soc_pts: Any, ocv_pts: Any,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """``discharge`` in numbers: (used A*h, used W*h, volts, current A, power W, filtered A).

    From the pack's used charge and energy and its filtered current, the power asked (W)
    over dt (s), and the pack's capacity, resistance and open-circuit curve (``ocv_at``).
    """
    soc = 1.0 - used_ah / capacity_ah
    ocv = ocv_at(soc, soc_pts, ocv_pts)
    current = terminal_current(ocv, power_w, resistance_ohm) if soc > 0.0 else 0.0
    volts = ocv - current * resistance_ohm
    alpha = min(1.0, dt / CURRENT_FILTER_S)
    prev = filtered_a if filtered_a > 0.0 else current  # seeded
    filt = prev + alpha * (current - prev)
    used_ah_now = min(capacity_ah, used_ah + current * dt / 3600.0)
    used_wh_now = used_wh + volts * current * dt / 3600.0
    return used_ah_now, used_wh_now, volts, current, volts * current, filt


def endurance_h(params: BatteryParams, power_w: float) -> float:
    """Hours a full pack lasts at a constant terminal power (W), integrating the curve."""
    state, dt, t = full(params), 60.0, 0.0
    while state.soc(params) > 0.0 and t < 1e7:
        state = discharge(state, power_w=power_w, params=params, dt=dt)
        t += dt
    return t / 3600.0


# ----------------------------------------------------------------------------- loading
def load_battery(path: str | Path | None = None) -> BatteryParams | None:
    """The ``[battery]`` section of a vehicle file (None: the shipped REMUS 100).

    Returns:
        The pack, or None when the file has no ``[battery]`` section (no battery model).

    Raises:
        VehicleFileError: a malformed section (the message names the file and the key path).
    """
    p, doc = read_document(path)
    if SECTION not in doc:
        return None
    try:
        return _from_section(doc, source=str(p))
    except VehicleFileError as exc:
        raise VehicleFileError(f"{p}: {exc}") from None


def _from_section(doc: Mapping[str, Any], *, source: str) -> BatteryParams:
    table = section_table(doc, SECTION)
    for key in table:
        if key not in SCALARS and key not in CURVE:
            raise VehicleFileError(f"unknown key '{SECTION}.{key}'")
    v = {key: section_value(doc, SECTION, key, unit) for key, unit in SCALARS.items()}
    for key in SCALARS:
        if not v[key] > 0.0:
            raise VehicleFileError(f"{SECTION}.{key}: must be positive, got {v[key]}")
    cells = v["cells_series"]
    if cells != int(cells):
        raise VehicleFileError(f"{SECTION}.cells_series: must be a whole number, got {cells}")
    eta = v["propulsion_efficiency"]
    if eta > 1.0:
        raise VehicleFileError(f"{SECTION}.propulsion_efficiency: at most 1, got {eta}")
    soc = _curve(table, "ocv_soc")
    cell_v = _curve(table, "ocv_cell_voltage")
    _check_curve(soc, cell_v)
    params = BatteryParams(
        energy_wh=v["energy"], cells=int(cells), nominal_v=v["nominal_cell_voltage"] * cells,
        resistance_ohm=v["internal_resistance"], hotel_w=v["hotel_power"],
        efficiency=v["propulsion_efficiency"], soc=soc,
        ocv_v=tuple(c * cells for c in cell_v), source=source,
    )  # fmt: skip
    mean = _curve_mean(params)
    if abs(mean - params.nominal_v) > NOMINAL_TOLERANCE * mean:
        raise VehicleFileError(
            f"{SECTION}.nominal_cell_voltage: {params.nominal_v / cells:.3f} V is more than "
            f"{NOMINAL_TOLERANCE:.0%} off the curve's mean {mean / cells:.3f} V"
        )
    return params


def _curve(table: Mapping[str, Any], key: str) -> tuple[float, ...]:
    path = f"{SECTION}.{key}"
    item = table.get(key)
    if item is None:
        raise VehicleFileError(f"missing key '{path}'")
    if not isinstance(item, Mapping):
        raise VehicleFileError(f'{path}: expected {{ value = [...], unit = "{CURVE[key]}" }}')
    for field in item:
        if field not in ("value", "unit", "source", "note"):
            raise VehicleFileError(f"unknown field '{path}.{field}'")
    if item.get("unit") != CURVE[key]:
        raise VehicleFileError(f'{path}.unit: expected "{CURVE[key]}", got {item.get("unit")!r}')
    raw = item.get("value")
    if not isinstance(raw, Sequence) or isinstance(raw, str) or len(raw) < 2:
        raise VehicleFileError(f"{path}.value: expected a list of at least 2 numbers")
    out = []
    for i, x in enumerate(raw):
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise VehicleFileError(f"{path}.value[{i}]: expected a finite number, got {x!r}")
        out.append(float(x))
    return tuple(out)


def _check_curve(soc: tuple[float, ...], volts: tuple[float, ...]) -> None:
    if len(soc) != len(volts):
        raise VehicleFileError(
            f"{SECTION}.ocv_cell_voltage: {len(volts)} points for {len(soc)} ocv_soc points"
        )
    if soc[0] != 0.0 or soc[-1] != 1.0 or any(b <= a for a, b in itertools.pairwise(soc)):
        raise VehicleFileError(f"{SECTION}.ocv_soc: must rise strictly from 0 to 1")
    if any(b < a for a, b in itertools.pairwise(volts)) or volts[0] <= 0.0:
        raise VehicleFileError(f"{SECTION}.ocv_cell_voltage: must be positive and never fall")


def _curve_mean(params: BatteryParams) -> float:
    """Mean open-circuit voltage over the charge (V): trapezoids of the curve."""
    xs, ys = params.soc, params.ocv_v
    return sum((xs[i + 1] - xs[i]) * (ys[i] + ys[i + 1]) / 2.0 for i in range(len(xs) - 1))
