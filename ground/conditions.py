"""Wait conditions on telemetry fields that explain themselves ("want X (± tol) got Y").

A condition is a small object with ``holds(value) -> bool`` and ``want() -> str``;
``Vehicle.wait_until(depth_m=Near(10, tol=0.2), timeout_s=60)`` checks ``Telemetry.depth_m``
against it. Plain values (``mode="GUIDED"``, ``armed=True``) mean :class:`Equals`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from ground.telemetry import Telemetry

#: Telemetry fields that come from HEARTBEAT.
_MODE_FIELDS = frozenset({"armed", "mode", "custom_mode"})


class Condition(Protocol):
    """What ``wait_until`` needs from a field condition."""

    def holds(self, value: Any) -> bool:
        """Return True when ``value`` satisfies the condition."""
        ...

    def want(self) -> str:
        """Describe the wanted value, e.g. ``10 (± 0.2)``."""
        ...


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.3f}".rstrip("0").rstrip(".") if math.isfinite(value) else str(value)
    return str(value)


@dataclass(frozen=True, slots=True)
class Near:
    """Within ``tol`` of ``target`` (same unit as the field)."""

    target: float
    tol: float

    def holds(self, value: Any) -> bool:
        """Return True when ``|value - target| <= tol``."""
        return value is not None and abs(float(value) - self.target) <= self.tol

    def want(self) -> str:
        """Describe the wanted value."""
        return f"{_fmt(self.target)} (± {_fmt(self.tol)})"


@dataclass(frozen=True, slots=True)
class NearAngle:
    """Within ``tol_deg`` of ``target_deg`` on the circle (350 is 20 deg from 10)."""

    target_deg: float
    tol_deg: float

    def holds(self, value: Any) -> bool:
        """Return True when the wrapped angular error is within tolerance."""
        if value is None:
            return False
        error = (float(value) - self.target_deg + 180.0) % 360.0 - 180.0
        return abs(error) <= self.tol_deg

    def want(self) -> str:
        """Describe the wanted value."""
        return f"{_fmt(self.target_deg)} (± {_fmt(self.tol_deg)}, wrapped)"


@dataclass(frozen=True, slots=True)
class Above:
    """Strictly greater than ``limit``."""

    limit: float

    def holds(self, value: Any) -> bool:
        """Return True when ``value > limit``."""
        return value is not None and float(value) > self.limit

    def want(self) -> str:
        """Describe the wanted value."""
        return f"> {_fmt(self.limit)}"


@dataclass(frozen=True, slots=True)
class Below:
    """Strictly less than ``limit``."""

    limit: float

    def holds(self, value: Any) -> bool:
        """Return True when ``value < limit``."""
        return value is not None and float(value) < self.limit

    def want(self) -> str:
        """Describe the wanted value."""
        return f"< {_fmt(self.limit)}"


@dataclass(frozen=True, slots=True)
class Equals:
    """Exactly ``expected`` (modes, armed flag)."""

    expected: Any

    def holds(self, value: Any) -> bool:
        """Return True when ``value == expected``."""
        return bool(value == self.expected)

    def want(self) -> str:
        """Describe the wanted value."""
        return _fmt(self.expected)


@dataclass(frozen=True, slots=True)
class Check:
    """A compiled wait: a predicate on Telemetry plus the text for want/got messages."""

    predicate: Callable[[Telemetry], bool]
    describe_want: Callable[[], str]
    describe_got: Callable[[Telemetry], str]
    reads_mode: bool = True  # it may read mode / armed (from HEARTBEAT)


def as_condition(value: Any) -> Condition:
    """Wrap plain values in :class:`Equals`; pass condition objects through."""
    if hasattr(value, "holds") and hasattr(value, "want"):
        return value  # type: ignore[no-any-return]
    return Equals(value)


def compile_check(
    predicate: Callable[[Telemetry], bool] | None,
    fields: Mapping[str, Any],
    *,
    want: str | None = None,
) -> Check:
    """Combine a callable and field conditions into one :class:`Check`.

    Args:
        predicate: optional ``f(telemetry) -> bool``.
        fields: Telemetry field name -> condition or plain value.
        want: text for the callable in failure messages (default: its name).

    Returns:
        The check.

    Raises:
        ValueError: a field name that Telemetry does not have, or nothing to wait for.
    """
    known = Telemetry.field_names()
    for name in fields:
        if name not in known:
            raise ValueError(f"unknown telemetry field {name!r} (known: {', '.join(known)})")
    if predicate is None and not fields:
        raise ValueError("wait_until needs a condition")
    conds = {name: as_condition(value) for name, value in fields.items()}
    label = str(want or getattr(predicate, "__name__", "condition"))

    def test(t: Telemetry) -> bool:
        if predicate is not None and not predicate(t):
            return False
        return all(c.holds(getattr(t, n)) for n, c in conds.items())

    def describe_want() -> str:
        parts = [f"{n} {c.want()}" for n, c in conds.items()]
        if predicate is not None:
            parts.insert(0, label)
        return ", ".join(parts)

    def describe_got(t: Telemetry) -> str:
        if not conds:
            return t.summary()
        if len(conds) == 1 and predicate is None:
            return _fmt(getattr(t, next(iter(conds))))
        return ", ".join(f"{n} {_fmt(getattr(t, n))}" for n in conds)

    reads_mode = predicate is not None or bool(set(conds) & _MODE_FIELDS)
    return Check(test, describe_want, describe_got, reads_mode)
