"""Angle wrapping: the one definition of the smallest signed angle in the project."""

from __future__ import annotations

import math

from autopilot.jit import jitable


@jitable
def ssa(angle: float) -> float:
    """Smallest signed angle (Fossen's ``ssa``): wrap an angle (rad) into [-pi, pi).

    Used where errors of angles are formed (``e_psi = ssa(psi - psi_d)``), never on the
    state itself. Plain Python from Python; compiled inside the control law.

    Args:
        angle: Angle or angle difference (rad).

    Returns:
        The equivalent angle in [-pi, pi) (rad).
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
