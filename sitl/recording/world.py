"""The planned mission and the environment in the 3D scene (NED, m; plain arrays in).

* ``/world/mission/path`` (line) and ``/world/mission/waypoints`` (labelled points): logged
  when a mission upload completes; a later upload replaces them from its time on.
* ``/world/fence``: the uploaded geofence's zones as closed outlines at the surface (an
  inclusion zone green, an exclusion zone red); a later upload replaces them, an empty one
  clears them.
* ``/world/follow/seafloor`` (+ ``_grid``): a flat seafloor (a patch with world-fixed grid lines
  under the vehicle at the given depth), or ``/world/seafloor`` (+ ``/grid``): a gridded one (a
  mesh shaded by depth, with lines along the grid).
* ``/world/vehicle/current``: a uniform current as arrows around the vehicle, or
  ``/world/current``: a current field as arrows at its points. An arrow is the distance the
  water moves in ``CURRENT_ARROW_S`` seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr

from sitl.recording.columns import ns
from sitl.recording.outlet import Sink
from sitl.recording.plan import check_current, check_seafloor
from sitl.recording.scene import GRID_M

Vec = npt.NDArray[np.float64]

#: An arrow of the current is the drift of the water in this time (s): 0.2 m/s -> 6 m.
CURRENT_ARROW_S = 30.0
SEAFLOOR_HALF_M = 40.0  # m, half-size of a flat seafloor patch around the vehicle
_NEAR_ARROWS_M = np.array([-6.0, 0.0, 6.0])  # m, grid of uniform-current arrows around the vehicle
_PATH_RGB = [255, 80, 200]
_SEAFLOOR_RGB = np.array([120, 100, 70])
_CURRENT_RGB = [80, 230, 230]
_FENCE_IN_RGB, _FENCE_OUT_RGB = [60, 220, 90], [240, 60, 50]


def _times(t: float | None) -> list[Any]:
    """Index columns for one row at sim time t, or none (static) when t is None."""
    return [] if t is None else [rr.TimeColumn("sim_time", duration=ns(np.array([t])))]


def send_mission(out: Sink, t: float, points_ned: Vec, labels: Sequence[str]) -> None:
    """The planned path (line through the points, in order) and its labelled waypoints.

    Args:
        out: Where to send.
        t: Simulated time the mission became the vehicle's (s).
        points_ned: n x 3 NED points (m): north, east, depth.
        labels: n labels.
    """
    pts = np.asarray(points_ned, dtype=np.float64).reshape(-1, 3)
    width = rr.Radius.ui_points([1.5])
    out.send_row(
        "/world/mission/path", _times(t), rr.LineStrips3D([pts], colors=[_PATH_RGB], radii=width)
    )
    out.send_row(
        "/world/mission/waypoints",
        _times(t),
        rr.Points3D(
            pts,
            labels=list(labels),
            colors=[_PATH_RGB] * len(pts),
            radii=rr.Radius.ui_points([5.0] * len(pts)),
            show_labels=True,
        ),
    )


def send_fence(out: Sink, t: float, strips: Sequence[Vec], inclusion: Sequence[bool]) -> None:
    """The fence's zones (``plan.fence_outlines``) from simulated time t on (none: cleared).

    Args:
        out: Where to send.
        t: Simulated time the fence became the vehicle's (s).
        strips: One closed n x 3 NED outline (m) per zone.
        inclusion: For each, an inclusion zone (else an exclusion zone).
    """
    colors = [_FENCE_IN_RGB if keep_in else _FENCE_OUT_RGB for keep_in in inclusion]
    out.send_row(
        "/world/fence",
        _times(t),
        rr.LineStrips3D(list(strips), colors=colors, radii=rr.Radius.ui_points([2.0])),
    )


def send_seafloor(out: Sink, t: float | None, seafloor: Any) -> None:
    """A flat seafloor (depth, m) or a grid ``(north_m[n], east_m[m], depth_m[n x m])``.

    Raises:
        ValueError: a depth <= 0, a grid whose shapes do not match, or non-finite values.
    """
    checked = check_seafloor(seafloor)
    if isinstance(checked, tuple):
        _grid_seafloor(out, t, checked)
    else:
        _flat_seafloor(out, t, checked)


def _flat_seafloor(out: Sink, t: float | None, depth_m: float) -> None:
    """A patch with world-fixed grid lines at the depth, under the vehicle (``/world/follow``)."""
    h = SEAFLOOR_HALF_M
    out.send_row(
        "/world/follow/seafloor",
        _times(t),
        rr.Boxes3D(
            centers=[[0.0, 0.0, depth_m]],
            half_sizes=[[h, h, 0.0]],
            colors=[_SEAFLOOR_RGB],
            fill_mode="Solid",
        ),
    )
    g = np.arange(-h, h + 1e-9, 2.0 * GRID_M)
    lines = [[[x, -h, depth_m], [x, h, depth_m]] for x in g]
    lines += [[[-h, y, depth_m], [h, y, depth_m]] for y in g]
    out.send_row(
        "/world/follow/seafloor_grid",
        _times(t),
        rr.LineStrips3D(lines, colors=[_SEAFLOOR_RGB * 1.5], radii=rr.Radius.ui_points([1.0])),
    )


def _grid_seafloor(out: Sink, t: float | None, grid: tuple[Vec, Vec, Vec]) -> None:
    """A mesh through the grid depths, darker where deeper (``/world/seafloor``)."""
    north, east, depth = grid
    nn, ee = np.meshgrid(north, east, indexing="ij")
    verts = np.stack([nn.ravel(), ee.ravel(), depth.ravel()], axis=1)
    m = len(east)
    i = (np.arange(len(north) - 1)[:, None] * m + np.arange(m - 1)[None, :]).ravel()
    tris = np.concatenate(
        [np.stack([i, i + m, i + 1], -1), np.stack([i + 1, i + m, i + m + 1], -1)]
    )
    span = max(float(np.ptp(depth)), 1e-9)
    shade = 1.15 - 0.45 * (depth.ravel() - depth.min()) / span  # deeper is darker
    colors = np.clip(shade[:, None] * _SEAFLOOR_RGB, 0, 255).astype(np.uint8)
    out.send_row(
        "/world/seafloor",
        _times(t),
        rr.Mesh3D(
            vertex_positions=verts, triangle_indices=tris.astype(np.uint32), vertex_colors=colors
        ),
    )
    # Lines along the grid, just above the mesh: the distance and slope read at a glance.
    lifted = np.stack([nn, ee, depth - 0.05], axis=-1)
    lines = [*lifted, *lifted.transpose(1, 0, 2)]
    out.send_row(
        "/world/seafloor/grid",
        _times(t),
        rr.LineStrips3D(lines, colors=[_SEAFLOOR_RGB * 1.5], radii=rr.Radius.ui_points([1.0])),
    )


def send_current(out: Sink, t: float | None, current: Any) -> None:
    """A uniform NED current (3,) m/s, or a field ``(points_ned[k x 3], velocity_ned[k x 3])``.

    Raises:
        ValueError: wrong shapes or non-finite values.
    """
    checked = check_current(current)
    if isinstance(checked, tuple):
        origins, vel = checked
        vectors, entity = vel * CURRENT_ARROW_S, "/world/current"
    else:
        g = _NEAR_ARROWS_M
        origins = np.array([[n, e, 0.0] for n in g for e in g if n or e])  # not through the hull
        vectors = np.tile(checked * CURRENT_ARROW_S, (len(origins), 1))
        entity = "/world/vehicle/current"
    out.send_row(
        entity,
        _times(t),
        rr.Arrows3D(
            origins=origins,
            vectors=vectors,
            colors=[_CURRENT_RGB] * len(origins),
            radii=[0.04] * len(origins),
        ),
    )
