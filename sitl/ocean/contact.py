"""Bottom contact: stop the hull at the seafloor, and what the vehicle does about it.

After each plant step the state is checked against the seafloor under the vehicle. The hull is
a cylinder of radius r and length L centred on the CB (REMUS 100: r = 0.0955 m, L = 1.33 m);
its lowest point is at depth ``z + r cos(theta) + (L / 2) |sin(theta)|`` (exact for a
cylinder at any roll). When that point is below the floor the state is projected:

* the CB is raised by the penetration, so the hull rests on the floor (no tunnelling, however
  fast the vehicle hits it, because the check follows every step);
* the NED velocity component into the floor, along the floor's normal
  ``n = (-dd/dN, -dd/dE, 1) / |.|`` (d the floor depth), is removed and the rest is turned back
  into the body frame. No spring or impulse is added, so nothing can blow up; the hull slides
  along the floor with the plant's own damping.

The response follows ``AbortSettings.on_bottom_contact``. Like a real REMUS, whose default
mission aborts on bottom contact, the default is ``ContactAction.SURFACE``. The numbers match
ArduSub's FS_*_ENABLE convention (0 disabled, 1 warn only, 4 surface) so that phase 2 can
expose the setting as a MAVLink parameter next to FS_GCS_ENABLE.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from autopilot.state import I_THETA, I_U, I_V, I_W, I_Z
from sitl.ocean.frames import body_to_ned, ned_to_body
from sitl.plant.params import VehicleParams

Vec: TypeAlias = npt.NDArray[np.float64]


class ContactAction(enum.IntEnum):
    """What the vehicle does when its hull touches the seafloor (ArduSub FS_* numbering)."""

    DISABLED = 0  # the contact is recorded as an event, nothing else
    WARN = 1  # event and a STATUSTEXT warning
    SURFACE = 4  # event, STATUSTEXT, and abort to the surface (the REMUS default)


@dataclass(frozen=True, slots=True, kw_only=True)
class AbortSettings:
    """The vehicle's reactions to the environment.

    Attributes:
        on_bottom_contact: Response to hull contact with the seafloor.
    """

    on_bottom_contact: ContactAction = ContactAction.SURFACE


@dataclass(frozen=True, slots=True, kw_only=True)
class Hull:
    """The hull cylinder used for contact: radius and half length (m)."""

    radius_m: float
    half_length_m: float

    @classmethod
    def of(cls, params: VehicleParams) -> Hull:
        """The hull of a vehicle: half its diameter and half its length."""
        return cls(radius_m=params.diameter / 2.0, half_length_m=params.length / 2.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Contact:
    """Result of the contact check.

    Attributes:
        state: The state stopped at the floor (a new array; equal to the input without contact).
        is_contact: True when the hull reached the floor during the step.
        penetration_m: How far the hull was below the floor before projection (m, >= 0).
    """

    state: Vec
    is_contact: bool
    penetration_m: float


def bottom_contact(
    s: Vec, *, floor_depth_m: float, hull: Hull, slope: tuple[float, float] = (0.0, 0.0)
) -> Contact:
    """Stop a state at the seafloor (see the module docstring).

    Args:
        s: Full 15-entry state after a plant step (layout ``autopilot.state``); not modified.
        floor_depth_m: Seafloor depth under the vehicle (m, down; inf when bottomless).
        hull: The hull cylinder.
        slope: Floor gradient (d depth / d north, d depth / d east), dimensionless.

    Returns:
        The projected state, whether contact happened and the penetration.
    """
    out = np.array(s, dtype=np.float64)
    pen = project_on_floor(
        out, floor_depth_m, slope[0], slope[1], hull.radius_m, hull.half_length_m
    )
    return Contact(state=out, is_contact=bool(pen > 0.0), penetration_m=max(0.0, float(pen)))


def response(settings: AbortSettings, contact: Contact) -> ContactAction | None:
    """The vehicle's response to a contact check: None without contact, else the action."""
    return settings.on_bottom_contact if contact.is_contact else None


@kernel
def lowest_hull_depth(s, radius, half_length):  # type: ignore[no-untyped-def]
    """Depth (m, down) of the lowest point of the hull cylinder."""
    theta = s[I_THETA]
    return s[I_Z] + radius * math.cos(theta) + half_length * abs(math.sin(theta))


@kernel
def project_on_floor(s, floor, dn, de, radius, half_length):  # type: ignore[no-untyped-def]
    """Project a state onto the floor in place; returns the penetration (m, <= 0 if none).

    Args:
        s: Full state (at least 12 entries), modified in place on contact.
        floor: Floor depth under the vehicle (m).
        dn: d depth / d north of the floor.
        de: d depth / d east of the floor.
        radius: Hull radius (m).
        half_length: Half the hull length (m).
    """
    pen = lowest_hull_depth(s, radius, half_length) - floor
    if not pen > 0.0:  # also false for a bottomless (inf) floor
        return pen
    s[I_Z] -= pen
    vn, ve, vd = body_to_ned(s, s[I_U], s[I_V], s[I_W])
    norm = math.sqrt(dn * dn + de * de + 1.0)
    nn, ne, nd = -dn / norm, -de / norm, 1.0 / norm  # into the floor
    into = vn * nn + ve * ne + vd * nd
    if into > 0.0:
        s[I_U], s[I_V], s[I_W] = ned_to_body(s, vn - into * nn, ve - into * ne, vd - into * nd)
    return pen
