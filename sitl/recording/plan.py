"""Mission, fence and seafloor as plain arrays for the ``Recorder``'s drawings (pure)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionPath:
    """Where a mission goes, in flying order.

    Attributes:
        points_ned: n x 3 NED points (m): north, east, depth (home at depth 0).
        labels: n labels: "H" for home, else the item's sequence number.
    """

    points_ned: npt.NDArray[np.float64]
    labels: tuple[str, ...]


def mission_path(items: Sequence[Any]) -> MissionPath:
    """The places of typed mission items: home, then each waypoint and loiter centre.

    Args:
        items: ``autopilot.mission_items`` in sequence order: item 0 ``Home`` (``position``),
            ``Waypoint`` (``position``, ``depth``), ``Loiter`` (``center``, ``depth``);
            items that are not places (speed, heading, surface) are skipped.

    Returns:
        The path (empty when no item is a place).
    """
    points, labels = [], []
    for seq, item in enumerate(items):
        where = getattr(item, "position", None) or getattr(item, "center", None)
        if where is None:
            continue
        points.append((float(where.north), float(where.east), float(getattr(item, "depth", 0.0))))
        labels.append("H" if seq == 0 else str(seq))
    return MissionPath(
        points_ned=np.array(points, dtype=np.float64).reshape(-1, 3), labels=tuple(labels)
    )


#: Segments of a drawn fence circle (a 300 m circle: 26 m chords, within 1.1 m of the arc).
FENCE_CIRCLE_SEGMENTS = 72


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceOutlines:
    """A geofence's zones as closed outlines at the surface, for ``Recorder.fence``.

    Attributes:
        strips: One closed n x 3 NED line (m, depth 0) per zone, in the zones' order.
        inclusion: For each, whether the vehicle must stay inside it (else outside).
    """

    strips: tuple[npt.NDArray[np.float64], ...]
    inclusion: tuple[bool, ...]


def fence_outlines(zones: Sequence[Any]) -> FenceOutlines:
    """The outlines of fence zones (``sitl.vehicle.fence.Zone``: a polygon or a circle).

    Args:
        zones: Each with ``inclusion``, and ``vertices`` (points with ``north``/``east``, m)
            or ``center`` and ``radius_m``.

    Returns:
        The outlines (none for no zones): a polygon closed on its first vertex, a circle as
        ``FENCE_CIRCLE_SEGMENTS`` chords.
    """
    strips, inclusion = [], []
    for z in zones:
        if z.center is not None:
            a = np.linspace(0.0, 2.0 * np.pi, FENCE_CIRCLE_SEGMENTS + 1)
            north = z.center.north + z.radius_m * np.cos(a)
            east = z.center.east + z.radius_m * np.sin(a)
        else:
            ring = [*z.vertices, z.vertices[0]]
            north = np.array([v.north for v in ring], dtype=np.float64)
            east = np.array([v.east for v in ring], dtype=np.float64)
        strips.append(np.stack([north, east, np.zeros_like(north)], axis=1))
        inclusion.append(bool(z.inclusion))
    return FenceOutlines(strips=tuple(strips), inclusion=tuple(inclusion))


#: The most grid nodes drawn along a side: a finer survey grid is sampled down (every k-th
#: node), so that the mesh stays a few hundred kB in the file whatever the grid file holds.
MAX_SEAFLOOR_NODES = 200


def seafloor_arrays(spec: Any) -> Any:
    """A ``sitl.ocean`` seafloor as ``Recorder.environment(seafloor=...)`` takes it.

    Args:
        spec: ``SeafloorSpec`` (``depth`` m; or ``grid`` rows north x columns east with
            ``origin_north``, ``origin_east``, ``spacing`` m), or None.

    Returns:
        None (no seafloor: bottomless water), the flat depth (m), or the grid
        ``(north_m[n], east_m[m], depth_m[n x m])`` with at most ``MAX_SEAFLOOR_NODES`` a side.
    """
    if spec is None:
        return None
    if spec.grid is None:
        return float(spec.depth) if np.isfinite(spec.depth) else None
    grid = np.asarray(spec.grid, dtype=np.float64)
    k = max(1, -(-max(grid.shape) // MAX_SEAFLOOR_NODES))  # ceil: the stride that fits
    rows, cols = np.arange(0, grid.shape[0], k), np.arange(0, grid.shape[1], k)
    north = spec.origin_north + spec.spacing * rows
    east = spec.origin_east + spec.spacing * cols
    return north, east, grid[np.ix_(rows, cols)]


Vec = npt.NDArray[np.float64]


def check_seafloor(seafloor: Any) -> float | tuple[Vec, Vec, Vec]:
    """A seafloor as ``Recorder.environment`` takes it, checked: flat depth or grid arrays.

    Raises:
        ValueError: a depth <= 0, a grid whose shapes do not match, or non-finite values.
    """
    if not isinstance(seafloor, tuple | list):
        depth_m = float(seafloor)
        if not np.isfinite(depth_m) or depth_m <= 0:
            raise ValueError(f"seafloor depth must be finite and > 0 m, got {depth_m!r}")
        return depth_m
    north, east, depth = (np.asarray(a, dtype=np.float64) for a in seafloor)
    if depth.shape != (len(north), len(east)) or len(north) < 2 or len(east) < 2:
        raise ValueError(
            f"seafloor grid: want depth of shape ({len(north)}, {len(east)}) "
            f"with >= 2 x 2 points, got {depth.shape}"
        )
    if not (np.isfinite(north).all() and np.isfinite(east).all() and np.isfinite(depth).all()):
        raise ValueError("seafloor grid: non-finite values")
    return north, east, depth


def check_current(current: Any) -> Vec | tuple[Vec, Vec]:
    """A current as ``Recorder.environment`` takes it, checked: (3,) NED m/s or a field.

    Raises:
        ValueError: wrong shapes or non-finite values.
    """
    if not (isinstance(current, tuple | list) and len(current) == 2 and np.ndim(current[0]) == 2):
        v = np.asarray(current, dtype=np.float64)
        if v.shape != (3,) or not np.isfinite(v).all():
            raise ValueError(f"current: want a finite NED velocity (3,) m/s, got {current!r}")
        return v
    origins, vel = (np.asarray(a, dtype=np.float64) for a in current)
    if origins.ndim != 2 or origins.shape[1] != 3 or vel.shape != origins.shape:
        raise ValueError(
            f"current field: want k x 3 points and k x 3 velocities, got "
            f"{origins.shape} and {vel.shape}"
        )
    if not (np.isfinite(origins).all() and np.isfinite(vel).all()):
        raise ValueError("current field: non-finite values")
    return origins, vel


def check_environment(*, seafloor: Any, current: Any) -> None:
    """Raise ``ValueError`` now for what ``Recorder.environment`` would refuse to draw."""
    if seafloor is not None:
        check_seafloor(seafloor)
    if current is not None:
        check_current(current)
