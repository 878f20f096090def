"""The vehicle's own navigation: DVL/compass dead reckoning in a 4-state Kalman filter.

State x = [north, east, c_north, c_east]: horizontal position (m, NED) and the water velocity
(m/s, NED), with covariance P. Attitude, rates and depth are the latest AHRS, compass and
depth readings (held between samples). Every plant step the position is dead-reckoned with
the best velocity available (the DVL ping is held until it goes stale):

* bottom track:  p_dot = R(phi, theta, psi_m) v_bt                      (c is not used)
* water track:   p_dot = R v_wt + c                                      (c from the filter)
* no DVL:        p_dot = R [k_rpm n, 0, 0] + c   (speed through water from propeller rpm)

and P grows by F P F^T + Q, F coupling position to current when the current is used. Q is
the white part of the sensor errors: ``sd_v^2 T_v`` (m^2/s) for the velocity noise held over a
ping of period T_v, ``(U sd_psi)^2 T_psi`` for heading noise at speed U, and a random walk of
the current. Updates, each a linear Kalman update:

* GPS fix: z = p + e, R = sd_gps^2 I;
* USBL fix (late): the innovation is formed against the estimate saved when the vehicle was
  pinged, and the correction is applied now (the dead-reckoned displacement since the ping is
  unaffected by a position error, so this is exact for the position states);
* current: when a DVL ping has both bottom and water track, z = R (v_bt - v_wt) measures c.

A Kalman filter rather than a plain reset: fixes of different quality (GPS, USBL) are weighted
by their accuracy, the current is estimated for water-track and rpm dead reckoning, and P
gives the EKF_STATUS_REPORT variances. The systematic errors (heading bias and deviation,
DVL scale factor) grow with distance, not as a random walk, so they are not in Q: their
variance ``sys2 d^2 / 2`` per axis (d = distance since the last fix) is added to P before each
fix and to the reported uncertainty, matching ``sitl.ocean.prediction``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.jit import kernel
from sitl.ocean.fields import Field, read_numbers
from sitl.ocean.frames import rotation
from sitl.ocean.layout import (
    Q_DT,
    Q_NAV_C0,
    Q_NAV_P0,
    Q_NAV_Q_C,
    Q_NAV_SYS2,
    W_NAV_DIST,
    W_NAV_P,
    W_NAV_X,
)

_SCHEMA = {
    "rpm_speed_sd_m_s": Field(unit="m/s", default=0.1, low=0.0),
    "current_sd_m_s": Field(unit="m/s", default=0.3, low=0.0),
    "current_tau_s": Field(unit="s", default=1800.0, positive=True),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class NavSpec:
    """Filter tuning beyond the sensor specs (SI).

    Attributes:
        rpm_speed_sd: Error of the speed-through-water estimate from propeller rpm (m/s).
        current_sd: Prior sd of each current component (m/s).
        current_tau: Time over which the current changes by about ``current_sd`` (s); the
            current's random walk is ``2 current_sd^2 / current_tau`` (m^2/s^3).
    """

    rpm_speed_sd: float = 0.1
    current_sd: float = 0.3
    current_tau: float = 1800.0


def parse_navigation(table: Mapping[str, Any], *, path: str = "navigation") -> NavSpec:
    """Read ``[navigation]`` (all keys optional)."""
    v = read_numbers(table, _SCHEMA, path=path, other=frozenset())
    return NavSpec(
        rpm_speed_sd=v["rpm_speed_sd_m_s"], current_sd=v["current_sd_m_s"],
        current_tau=v["current_tau_s"],
    )  # fmt: skip


@kernel
def nav_reset(ps, world, north, east):  # type: ignore[no-untyped-def]
    """Start the filter at a position (m) with the prior covariance."""
    for i in range(16):
        world[W_NAV_P + i] = 0.0
    world[W_NAV_X], world[W_NAV_X + 1], world[W_NAV_X + 2], world[W_NAV_X + 3] = (
        north,
        east,
        0.0,
        0.0,
    )
    p0, c0 = ps[Q_NAV_P0], ps[Q_NAV_C0]
    world[W_NAV_P], world[W_NAV_P + 5] = p0, p0
    world[W_NAV_P + 10], world[W_NAV_P + 15] = c0, c0
    world[W_NAV_DIST] = 0.0


@kernel
def nav_predict(ps, world, v_ned, q_pos, uses_current):  # type: ignore[no-untyped-def]
    """Dead-reckon one step: x += v dt (+ c dt), P = F P F^T + Q.

    Args:
        ps: Parameters.
        world: Ocean state (the filter is advanced in place).
        v_ned: Horizontal velocity (north, east) over ground from the measurements, without
            the current term (m/s).
        q_pos: Position process noise of the velocity source (m^2/s).
        uses_current: Add the estimated current to the velocity (water track, rpm).
    """
    dt = ps[Q_DT]
    x, b = W_NAV_X, W_NAV_P
    vn, ve = v_ned[0], v_ned[1]
    if uses_current:
        vn += world[x + 2]
        ve += world[x + 3]
        # F = [[I, dt I], [0, I]]: P <- F P F^T, done in place on the 4x4 row-major block.
        for i in range(2):  # rows: F P
            for j in range(4):
                world[b + 4 * i + j] += dt * world[b + 4 * (i + 2) + j]
        for j in range(2):  # columns: (F P) F^T
            for i in range(4):
                world[b + 4 * i + j] += dt * world[b + 4 * i + j + 2]
    world[x] += vn * dt
    world[x + 1] += ve * dt
    world[b] += q_pos * dt
    world[b + 5] += q_pos * dt
    world[b + 10] += ps[Q_NAV_Q_C] * dt
    world[b + 15] += ps[Q_NAV_Q_C] * dt
    world[W_NAV_DIST] += math.sqrt(vn * vn + ve * ve) * dt


@kernel
def systematic_var(ps, world):  # type: ignore[no-untyped-def]
    """Per-axis variance of the distance-proportional errors since the last fix (m^2)."""
    d = world[W_NAV_DIST]
    return 0.5 * ps[Q_NAV_SYS2] * d * d


@kernel
def nav_update(world, i0, y0, y1, r):  # type: ignore[no-untyped-def]
    """Kalman update with H selecting states i0, i0 + 1, innovation (y0, y1), R = r I.

    Args:
        world: Ocean state (filter in place).
        i0: 0 for a position measurement, 2 for a current measurement.
        y0: First innovation component (measurement minus prediction).
        y1: Second innovation component.
        r: Measurement variance per axis.
    """
    x, b = W_NAV_X, W_NAV_P
    s00 = world[b + 5 * i0] + r
    s01 = world[b + 4 * i0 + i0 + 1]
    s11 = world[b + 5 * (i0 + 1)] + r
    det = s00 * s11 - s01 * s01
    if not det > 0.0:
        return
    i00, i01, i11 = s11 / det, -s01 / det, s00 / det
    # K = P H^T S^-1 (4 x 2); columns of P H^T are columns i0, i0 + 1 of P.
    k0 = [0.0] * 4
    k1 = [0.0] * 4
    for i in range(4):
        a, c = world[b + 4 * i + i0], world[b + 4 * i + i0 + 1]
        k0[i], k1[i] = a * i00 + c * i01, a * i01 + c * i11
    rows0 = [world[b + 4 * i0 + j] for j in range(4)]
    rows1 = [world[b + 4 * (i0 + 1) + j] for j in range(4)]
    for i in range(4):
        world[x + i] += k0[i] * y0 + k1[i] * y1
        for j in range(4):
            world[b + 4 * i + j] -= k0[i] * rows0[j] + k1[i] * rows1[j]


@kernel
def nav_fix(ps, world, y0, y1, r):  # type: ignore[no-untyped-def]
    """A position fix: fold the systematic errors into P, update, restart the distance."""
    extra = systematic_var(ps, world)
    world[W_NAV_P] += extra
    world[W_NAV_P + 5] += extra
    nav_update(world, 0, y0, y1, r)
    world[W_NAV_DIST] = 0.0


@kernel
def ned_velocity(phi, theta, psi, v):  # type: ignore[no-untyped-def]
    """Horizontal NED velocity (north, east) of a body velocity v (3 floats) at an attitude."""
    r = rotation(phi, theta, psi)
    return (r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2])
