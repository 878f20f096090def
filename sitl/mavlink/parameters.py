"""The parameter table: autopilot gains plus the ArduSub names clients look for.

Values are kept in their wire units (the unit in ``Param.unit``). A set is validated, applied
live through the parameter's ``apply`` hook and echoed as PARAM_VALUE; a rejected set leaves the
old value (which is echoed) and returns the reason for a STATUSTEXT.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

REAL32, INT8, INT16, INT32 = 9, 2, 4, 6
#: Largest float32 that every integer below is exactly representable as (2**24).
_INT_EXACT = 16777216


@dataclass(frozen=True, slots=True, kw_only=True)
class Param:
    """One parameter.

    Attributes:
        name: MAVLink name (<= 16 characters).
        ptype: MAV_PARAM_TYPE (REAL32, INT8, INT16, INT32).
        default: Initial value (wire units).
        lo, hi: Accepted range (inclusive, wire units).
        unit: Wire unit, for the parameter table in docs/mavlink.md.
        doc: One-line meaning.
        apply: Hook called with the new value; returns an error text to refuse, else None.
        read_only: Sets are refused.
        live: Reads the current value from the running vehicle (counters); implies read-only.
        persist: Whether a set value is kept in the parameter file between runs.
        family: Parameters of one numbered family (BTN0..31_FUNCTION) share one row of the
            documented table.
    """

    name: str
    ptype: int
    default: float
    lo: float
    hi: float
    unit: str = ""
    doc: str = ""
    apply: Callable[[float], str | None] | None = None
    read_only: bool = False
    live: Callable[[], float] | None = None
    persist: bool = True
    family: str = ""


@dataclass(frozen=True, slots=True)
class SetResult:
    """Outcome of a PARAM_SET: the value now in force and, if refused, why."""

    value: float
    error: str | None = None


class ParamTable:
    """Ordered parameters with values; lookup by name or index."""

    def __init__(self, params: Iterable[Param]) -> None:
        self._params = list(params)
        self._index = {p.name: i for i, p in enumerate(self._params)}
        if len(self._index) != len(self._params):
            raise ValueError("duplicate parameter names")
        for p in self._params:
            if len(p.name) > 16:
                raise ValueError(f"parameter name {p.name!r} longer than 16 characters")
        self._values = [float(p.default) for p in self._params]
        #: Names set through ``set`` (or loaded from the parameter file) whose value is kept.
        self.stored: set[str] = set()

    def __len__(self) -> int:
        return len(self._params)

    def index(self, name: str) -> int | None:
        """Index of a name, or None."""
        return self._index.get(name)

    def get(self, name: str) -> float:
        """Current value (wire units); KeyError for an unknown name."""
        return self.entry(self._index[name])[1]

    def entry(self, index: int) -> tuple[Param, float]:
        """Parameter and current value at an index."""
        p = self._params[index]
        return p, float(p.live()) if p.live is not None else self._values[index]

    def set_quiet(self, name: str, value: float) -> None:
        """Update a value without running its hook (mirrors of live state)."""
        self._values[self._index[name]] = float(value)

    def set(self, name: str, value: float) -> SetResult:
        """Validate and apply a new value (runs the hook).

        Returns:
            The value in force afterwards and an error text if the set was refused.
        """
        i = self._index.get(name)
        if i is None:
            return SetResult(math.nan, f"unknown parameter {name}")
        p, old = self._params[i], self._values[i]
        err = _check(p, value)
        if err is None and p.apply is not None:
            err = p.apply(float(value))
        if err is not None:
            return SetResult(old, f"{name}: {err}")
        self._values[i] = float(round(value) if p.ptype != REAL32 else value)
        if p.persist:
            self.stored.add(name)
        return SetResult(self._values[i])

    def stored_values(self) -> dict[str, float]:
        """The values to keep in the parameter file (those set and persisted), by name."""
        return {name: self.get(name) for name in sorted(self.stored)}


def _check(p: Param, value: float) -> str | None:
    if p.read_only or p.live is not None:
        return "read-only"
    if not math.isfinite(value):
        return f"value {value} is not finite"
    if p.ptype != REAL32 and (value != round(value) or abs(value) > _INT_EXACT):
        return f"value {value:g} is not an integer"
    if not p.lo <= value <= p.hi:
        return f"value {value:g} outside [{p.lo:g}, {p.hi:g}] {p.unit}".rstrip()
    return None
