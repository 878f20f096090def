"""The NED 3D scene (z down): vehicle pose, hull mesh, moving fins, trail, water surface.

Frames (all world frames are NED, m); the scene rows are on the ``sim_time`` timeline only:

* ``/world/vehicle``: the vehicle's position (translation only). Children:
  ``body`` (the attitude: the body frame FRD, origin at the CB) with ``body/hull`` (mesh, true
  size) and ``body/fins`` (boxes rotated by the applied fin angles, the plant's fin states, not
  the commands); ``chase`` (heading only: the origin of the close-up view, so the camera stays
  behind the vehicle and its pitch and roll show); ``depth_setpoint`` (a square at the target
  depth around the vehicle: above or below it while off depth); ``marker`` (the overview's dot);
  ``current`` (arrows of a uniform current).
* ``/world/follow``: the surface-grid cell (``GRID_M``) nearest the vehicle, at z = 0: the
  water surface (a patch with grid lines fixed in the world) and a flat seafloor stay in view
  wherever the vehicle goes.
* ``/world/trajectory``: the track, one point per scene row.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr

from autopilot.state import I_DR, I_DS, I_PHI, I_PSI, I_THETA, I_X, I_Z
from sitl.recording.columns import ns
from sitl.recording.hull import FIN_RGB, HULL_RGB, fins, hull_mesh
from sitl.recording.outlet import Sink

Vec = npt.NDArray[np.float64]

#: Spacing of the surface grid (m); ``/world/follow`` moves in whole cells, so its grid lines
#: stay fixed in the world and show the vehicle's motion under the following camera.
GRID_M = 5.0
SURFACE_HALF_M = 20.0  # m, half-size of the water-surface patch around the vehicle
_SETPOINT_HALF_M = 1.2  # m, half-size of the depth-setpoint outline around the vehicle
_SURFACE_RGBA = [70, 150, 230, 60]
_GRID_RGBA = [120, 190, 255, 110]
_SETPOINT_RGBA = [255, 150, 0, 255]
_TRAIL_RGB = [40, 200, 255]
_TRAIL_RADIUS = rr.Radius.ui_points([2.5])  # visible at any zoom (UI points, not metres)


def quat_zyx(phi: Any, theta: Any, psi: Any) -> Vec:
    """Quaternions (x, y, z, w) of zyx Euler angles (rad), body to NED."""
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cy, sy = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )


def fin_quats(delta_s: Any, delta_r: Any) -> Vec:
    """Fin rotations (m x 4 x 4, xyzw) in the body frame: stern planes about +y, rudders about +z.

    +delta_s turns the trailing edge (aft, -x) down (+z): nose-down moment; +delta_r turns it
    to port (-y): the plant's signs (``sitl/plant/data/remus100.toml``).
    """
    m = len(delta_s)
    q = np.zeros((m, 4, 4))
    q[:, :2, 1] = np.sin(delta_s / 2)[:, None]
    q[:, :2, 3] = np.cos(delta_s / 2)[:, None]
    q[:, 2:, 2] = np.sin(delta_r / 2)[:, None]
    q[:, 2:, 3] = np.cos(delta_r / 2)[:, None]
    return q


@dataclass(slots=True)
class SceneMemo:
    """What the scene rows sent last, so that slowly changing entities are sent on change only.

    Attributes:
        cell: North/east (m) of the surface-grid cell ``/world/follow`` is at (None: unsent).
        depth_active: Whether the depth-setpoint square was shown (None: unsent).
    """

    cell: tuple[float, float] | None = None
    depth_active: bool | None = None


def _changed(values: Vec, last: Any) -> npt.NDArray[np.bool_]:
    """Rows (m x k) that differ from the row before (the first from ``last``; None: always)."""
    prev = np.vstack((values[:1] + np.nan if last is None else [last], values[:-1]))
    return np.asarray((prev != values).any(axis=1))


def send_scene(out: Sink, state: Vec, *, t: Vec, depth_sp: Vec, memo: SceneMemo) -> None:
    """Send the 3D rows: pose, fins, trail, the camera frame, surface cell and depth square.

    Args:
        out: Where to send.
        state: m x 15 plant states (SI, NED, rad) of the scene rows.
        t: Their simulated times (s).
        depth_sp: Their depth setpoints (m, NaN when the depth channel is inactive).
        memo: What was sent last; updated.
    """
    times = [rr.TimeColumn("sim_time", duration=ns(t))]
    pos, psi = state[:, I_X : I_Z + 1], state[:, I_PSI]
    out.send("/world/vehicle", times, rr.Transform3D.columns(translation=pos))
    q = quat_zyx(state[:, I_PHI], state[:, I_THETA], psi)
    out.send("/world/vehicle/body", times, rr.Transform3D.columns(quaternion=q))
    fin_q = fin_quats(state[:, I_DS], state[:, I_DR]).reshape(-1, 4)
    out.send(
        "/world/vehicle/body/fins",
        times,
        rr.Boxes3D.columns(quaternions=fin_q).partition([4] * len(t)),
    )
    zero = np.zeros_like(psi)
    out.send(
        "/world/vehicle/chase", times, rr.Transform3D.columns(quaternion=quat_zyx(zero, zero, psi))
    )
    out.send("/world/trajectory", times, rr.Points3D.columns(positions=pos))
    cell = np.round(pos[:, :2] / GRID_M) * GRID_M
    sel = _changed(cell, memo.cell)
    if sel.any():
        corner = np.column_stack((cell[sel], np.zeros(int(sel.sum()))))
        out.send(
            "/world/follow",
            [rr.TimeColumn("sim_time", duration=ns(t[sel]))],
            rr.Transform3D.columns(translation=corner),
        )
    memo.cell = (float(cell[-1, 0]), float(cell[-1, 1]))
    _send_depth_square(out, times, t=t, offset=depth_sp - pos[:, 2], memo=memo)


def _send_depth_square(out: Sink, times: Any, *, t: Vec, offset: Vec, memo: SceneMemo) -> None:
    """The square's height relative to the vehicle every row; its size when it (de)activates."""
    active = np.isfinite(offset)
    centers = np.zeros((len(t), 3))
    centers[:, 2] = np.where(active, offset, 0.0)
    out.send("/world/vehicle/depth_setpoint", times, rr.Boxes3D.columns(centers=centers))
    sel = _changed(active[:, None].astype(np.float64), memo.depth_active)
    if sel.any():
        half = np.where(active[sel, None], [_SETPOINT_HALF_M, _SETPOINT_HALF_M, 0.0], 0.0)
        out.send(
            "/world/vehicle/depth_setpoint",
            [rr.TimeColumn("sim_time", duration=ns(t[sel]))],
            rr.Boxes3D.columns(half_sizes=half),
        )
    memo.depth_active = bool(active[-1])


def log_world_static(rec: rr.RecordingStream, *, length_m: float, diameter_m: float) -> None:
    """Static scene content: NED coordinates, hull mesh, fins, water surface, trail style.

    Args:
        rec: The recording stream.
        length_m: Hull length (m), from the vehicle file.
        diameter_m: Hull diameter (m), from the vehicle file.
    """
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
    mesh = hull_mesh(length_m, diameter_m)
    rec.log(
        "/world/vehicle/body/hull",
        rr.Mesh3D(
            vertex_positions=mesh.vertices,
            vertex_normals=mesh.normals,
            vertex_colors=mesh.colors,
            triangle_indices=mesh.triangles,
        ),
        static=True,
    )
    f = fins(length_m, diameter_m)
    rec.log(
        "/world/vehicle/body/fins",
        rr.Boxes3D(
            centers=f.centers, half_sizes=f.half_sizes, colors=[FIN_RGB] * 4, fill_mode="Solid"
        ),
        static=True,
    )
    rec.log(
        "/world/follow/surface",
        rr.Boxes3D(
            half_sizes=[[SURFACE_HALF_M, SURFACE_HALF_M, 0.0]],
            colors=[_SURFACE_RGBA],
            fill_mode="Solid",
        ),
        static=True,
    )
    g = np.arange(-SURFACE_HALF_M, SURFACE_HALF_M + 1e-9, GRID_M)
    h = SURFACE_HALF_M
    lines = [[[x, -h, 0.0], [x, h, 0.0]] for x in g] + [[[-h, y, 0.0], [h, y, 0.0]] for y in g]
    rec.log(
        "/world/follow/surface_grid",
        rr.LineStrips3D(lines, colors=[_GRID_RGBA], radii=rr.Radius.ui_points([1.0])),
        static=True,
    )
    rec.log(
        "/world/vehicle/depth_setpoint",
        rr.Boxes3D.from_fields(
            colors=[_SETPOINT_RGBA], fill_mode="MajorWireframe", radii=rr.Radius.ui_points([1.5])
        ),
        static=True,
    )
    rec.log(
        "/world/vehicle/marker",
        rr.Points3D([[0.0, 0.0, 0.0]], radii=rr.Radius.ui_points([5.0]), colors=[HULL_RGB]),
        static=True,
    )
    rec.log(
        "/world/trajectory",
        rr.Points3D.from_fields(radii=_TRAIL_RADIUS, colors=[_TRAIL_RGB]),
        static=True,
    )
