"""How a parameter set reaches the vehicle: hooks that rebuild the typed settings (immutably).

``setting(sim, ("battery_failsafe", "low_volt_v"), float)`` is the hook of a parameter that
sets one field of ``sitl.vehicle.Settings`` (nested frozen dataclasses are rebuilt with
``dataclasses.replace``); the simulation takes the new settings at the next step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

from sitl.core import Simulation

Hook = Callable[[float], str | None]


def replaced(obj: Any, path: tuple[str, ...], value: Any) -> Any:
    """A copy of frozen dataclass ``obj`` with the field at ``path`` set to ``value``."""
    head, *rest = path
    new = replaced(getattr(obj, head), tuple(rest), value) if rest else value
    return replace(obj, **{head: new})


def setting(sim: Simulation, path: tuple[str, ...], convert: Callable[[float], Any]) -> Hook:
    """The hook of a parameter that sets ``Settings`` field ``path`` to ``convert(value)``."""

    def apply(value: float) -> str | None:
        try:
            new = convert(value)
        except ValueError as exc:
            return str(exc)
        sim.set_settings(replaced(sim.settings, path, new))
        return None

    return apply


def checked(hook: Hook, check: Callable[[float], str | None]) -> Hook:
    """``hook`` run only when ``check(value)`` finds nothing wrong (else its reason)."""

    def apply(value: float) -> str | None:
        why = check(value)
        return why if why is not None else hook(value)

    return apply
