"""Path-following guidance for a torpedo AUV: lookahead-based LOS and loiter circles. Pure code.

Everything is in the NED tangent plane: ``north``/``east`` in m, headings in rad from north,
clockwise. Depth is not steered here: the executor hands the target depth to the depth loop.

Straight legs use Fossen's lookahead-based line-of-sight steering law (T. I. Fossen, *Handbook of
Marine Craft Hydrodynamics and Motion Control*, 2011, ch. 10, "lookahead-based steering")::

    alpha_k = atan2(east_{k+1} - east_k, north_{k+1} - north_k)          # path tangent
    s   =  (north - north_k) cos(alpha_k) + (east - east_k) sin(alpha_k)  # along-track
    e   = -(north - north_k) sin(alpha_k) + (east - east_k) cos(alpha_k)  # cross-track
    psi_d = alpha_k + atan(-e / Delta)                                    # Delta = lookahead

Sign convention: ``e > 0`` when the vehicle is to starboard (right) of the path as seen
travelling along it; the law then steers to port. A smaller ``Delta`` converges faster but
overshoots more; ``Delta`` of a few vehicle lengths suits a 1.6 m torpedo at 1.5 m/s.

In a cross-current the plain law settles with the vehicle off the path, where its heading
error ``atan(-e / Delta)`` is the crab angle the current needs. Integral LOS (Borhaug, Pavlov &
Pettersen 2008, "Integral LOS control for path following of underactuated marine surface
vessels in the presence of constant ocean currents", CDC; Fossen 2021, ch. 12) adds an
integral state y_int of the cross-track error::

    psi_d     = alpha_k + atan(-(e + kappa y_int) / Delta)
    y_int_dot = Delta e / (Delta^2 + (e + kappa y_int)^2)

so that at rest e = 0 and ``atan(-kappa y_int / Delta)`` is the crab angle. The integrand
shrinks when the error is large, which limits wind-up in turns. kappa = 0 is the plain law.
On a new leg the integral is carried over as the current it stands for: the crab angle beta
belongs to the cross-current component along the old leg's normal, and the new leg sees that
component projected on its own normal, ``sin(beta_new) = sin(beta_old) cos(alpha_new -
alpha_old)`` (a reversed survey line flips it, a 90-degree turn clears it).

Loiter circles use the same law on the circle (the path tangent at the closest point plus a
correction from the radial error): far away the heading points at the centre, on the circle it is
the tangent.

Waypoint rule (a torpedo cannot hover): a waypoint is reached when the horizontal distance to it
is within the acceptance radius (``Arrival.CAPTURED``), or when the vehicle crosses the plane
through the waypoint perpendicular to the leg (``s >= leg length``, ``Arrival.PASSED``) without
having been captured. ``PASSED`` still advances the mission (as ArduPilot Plane does), so a missed
waypoint never sends the vehicle away on an endless straight line; the executor reports the miss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from autopilot.angles import ssa


@dataclass(frozen=True, slots=True, kw_only=True)
class Point:
    """A horizontal position in the NED tangent plane.

    Attributes:
        north: North coordinate (m, NED).
        east: East coordinate (m, NED).
    """

    north: float
    east: float


@dataclass(frozen=True, slots=True, kw_only=True)
class LosResult:
    """Output of the LOS law on one straight leg.

    Attributes:
        heading: Desired heading psi_d (rad, NED, in [-pi, pi)).
        cross_track: Cross-track error e (m), positive to starboard of the path.
        along_track: Along-track distance s from the leg start (m).
        leg_length: Leg length (m).
        path_angle: Path tangent alpha_k (rad, NED).
    """

    heading: float
    cross_track: float
    along_track: float
    leg_length: float
    path_angle: float


@dataclass(frozen=True, slots=True, kw_only=True)
class CircleResult:
    """Output of the circle-following law.

    Attributes:
        heading: Desired heading psi_d (rad, NED, in [-pi, pi)).
        radial_error: Distance from the centre minus the radius (m), positive outside.
        angle: Bearing of the vehicle seen from the centre (rad, NED).
    """

    heading: float
    radial_error: float
    angle: float


class Arrival(Enum):
    """How a waypoint was reached (see the module docstring)."""

    CAPTURED = "captured"
    PASSED = "passed"


def distance(a: Point, b: Point) -> float:
    """Horizontal distance between two points (m)."""
    return math.hypot(b.north - a.north, b.east - a.east)


def bearing(a: Point, b: Point) -> float:
    """Bearing from ``a`` to ``b`` (rad, NED, clockwise from north)."""
    return math.atan2(b.east - a.east, b.north - a.north)


def los_heading(
    start: Point, end: Point, position: Point, *, lookahead_m: float, kappa: float = 0.0,
    y_int: float = 0.0,
) -> LosResult:  # fmt: skip
    """Lookahead-based LOS heading on the leg ``start`` -> ``end`` (Fossen 2011, ch. 10).

    Args:
        start: Leg start (NED, m).
        end: Leg end, the target waypoint (NED, m).
        position: Vehicle position (NED, m).
        lookahead_m: Lookahead distance Delta (m), > 0.
        kappa: Integral gain of integral LOS (dimensionless, >= 0); 0 is plain LOS.
        y_int: Integral state of integral LOS (m); see ``ilos_integral``.

    Returns:
        The desired heading and the along/cross-track geometry. A degenerate leg (start == end)
        points straight at ``end`` with zero cross-track error.
    """
    if lookahead_m <= 0.0:
        raise ValueError(f"lookahead must be > 0 m, got {lookahead_m}")
    leg_length = distance(start, end)
    if leg_length < 1e-6:
        heading = bearing(position, end)
        return LosResult(
            heading=ssa(heading),
            cross_track=0.0,
            along_track=0.0,
            leg_length=0.0,
            path_angle=heading,
        )
    alpha = bearing(start, end)
    dn = position.north - start.north
    de = position.east - start.east
    s = dn * math.cos(alpha) + de * math.sin(alpha)
    e = -dn * math.sin(alpha) + de * math.cos(alpha)
    heading = ssa(alpha + math.atan(-(e + kappa * y_int) / lookahead_m))
    return LosResult(
        heading=heading,
        cross_track=e,
        along_track=s,
        leg_length=leg_length,
        path_angle=alpha,
    )


def ilos_integral(
    y_int: float, *, cross_track_m: float, lookahead_m: float, kappa: float, dt: float,
    max_crab_rad: float,
) -> float:  # fmt: skip
    """One Euler step of the integral-LOS state (Borhaug et al. 2008; module docstring).

    Args:
        y_int: Integral state (m).
        cross_track_m: Cross-track error e (m, + starboard).
        lookahead_m: Lookahead Delta (m), > 0.
        kappa: Integral gain (>= 0); 0 leaves the state at 0.
        dt: Time since the previous guidance step (s, >= 0).
        max_crab_rad: Anti-windup limit of the crab angle atan(kappa y_int / Delta) (rad).

    Returns:
        The next integral state (m).
    """
    if kappa <= 0.0:
        return 0.0
    e = cross_track_m
    total = e + kappa * y_int
    y = y_int + dt * lookahead_m * e / (lookahead_m * lookahead_m + total * total)
    limit = lookahead_m * math.tan(max_crab_rad) / kappa
    return max(-limit, min(limit, y))


def carry_integral(
    y_int: float, *, from_angle: float, to_angle: float, lookahead_m: float, kappa: float
) -> float:
    """The integral-LOS state for a new leg, keeping the cross-current it stands for.

    Args:
        y_int: Integral state on the old leg (m).
        from_angle: Path angle of the old leg (rad, NED).
        to_angle: Path angle of the new leg (rad, NED).
        lookahead_m: Lookahead Delta (m), > 0.
        kappa: Integral gain; 0 gives 0.

    Returns:
        The state whose crab angle on the new leg compensates the same current component
        (module docstring).
    """
    if kappa <= 0.0:
        return 0.0
    beta = math.atan(kappa * y_int / lookahead_m)
    beta_new = math.asin(math.sin(beta) * math.cos(to_angle - from_angle))
    return lookahead_m * math.tan(beta_new) / kappa


def circle_heading(
    center: Point, position: Point, *, radius_m: float, clockwise: bool, lookahead_m: float
) -> CircleResult:
    """LOS heading that converges to and follows a circle (loiter).

    Args:
        center: Circle centre (NED, m).
        position: Vehicle position (NED, m).
        radius_m: Circle radius (m), > 0.
        clockwise: True to circle clockwise seen from above (heading increasing).
        lookahead_m: Lookahead distance Delta (m), > 0.

    Returns:
        The desired heading, the radial error and the vehicle's angle around the centre.
    """
    if radius_m <= 0.0 or lookahead_m <= 0.0:
        raise ValueError(f"radius and lookahead must be > 0 m, got {radius_m}, {lookahead_m}")
    angle = bearing(center, position)
    radial_error = distance(center, position) - radius_m
    # Clockwise: the tangent is angle + pi/2 and the centre lies to starboard, so being outside
    # (radial_error > 0) is a port-side cross-track error of the tangent path (e = -radial_error).
    if clockwise:
        heading = angle + 0.5 * math.pi + math.atan(radial_error / lookahead_m)
    else:
        heading = angle - 0.5 * math.pi - math.atan(radial_error / lookahead_m)
    return CircleResult(heading=ssa(heading), radial_error=radial_error, angle=angle)


def waypoint_arrival(los: LosResult, *, distance_m: float, acceptance_m: float) -> Arrival | None:
    """Apply the waypoint rule of the module docstring.

    Args:
        los: LOS geometry of the current leg.
        distance_m: Horizontal distance from the vehicle to the waypoint (m).
        acceptance_m: Acceptance radius (m).

    Returns:
        ``CAPTURED`` within the acceptance radius, ``PASSED`` past the perpendicular plane at the
        waypoint, otherwise None.
    """
    if distance_m <= acceptance_m:
        return Arrival.CAPTURED
    if los.leg_length > 0.0 and los.along_track >= los.leg_length:
        return Arrival.PASSED
    return None
