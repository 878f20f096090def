"""The NED 3D scene (z down): vehicle pose, hull, fins, trail, water surface, depth plane."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr

from sitl.recording.columns import ns

_HULL_HALF = (1.33 / 2, 0.191 / 2, 0.191 / 2)  # m: REMUS 100 length 1.33 m, diameter 0.191 m
_FIN_X = -0.58  # m, fin root position aft of the CB
_FIN_CENTERS = [
    [_FIN_X, 0.125, 0.0],
    [_FIN_X, -0.125, 0.0],
    [_FIN_X, 0.0, 0.125],
    [_FIN_X, 0.0, -0.125],
]  # stern planes, then rudders
_FIN_HALF = [[0.04, 0.03, 0.004], [0.04, 0.03, 0.004], [0.04, 0.004, 0.03], [0.04, 0.004, 0.03]]
_SURFACE_HALF = (6.0, 6.0, 0.005)  # m, water-surface patch that follows the vehicle
_PLANE_HALF = (2.5, 2.5, 0.005)  # m, depth-setpoint plane under/over the vehicle
_TRAIL_RADIUS = rr.Radius.ui_points(2.0)  # visible at any zoom (negative = UI points)


def quat_zyx(phi: Any, theta: Any, psi: Any) -> npt.NDArray[np.float64]:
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


def fin_quats(delta_s: Any, delta_r: Any) -> npt.NDArray[np.float64]:
    """Fin rotations (m x 4 x 4, xyzw): stern planes about body y, rudders about body z."""
    m = len(delta_s)
    q = np.zeros((m, 4, 4))
    q[:, :2, 1] = np.sin(delta_s / 2)[:, None]
    q[:, :2, 3] = np.cos(delta_s / 2)[:, None]
    q[:, 2:, 2] = np.sin(delta_r / 2)[:, None]
    q[:, 2:, 3] = np.cos(delta_r / 2)[:, None]
    return q


def send_scene(
    rec: rr.RecordingStream,
    state: npt.NDArray[np.float64],
    *,
    t: npt.NDArray[np.float64],
    wall: Any,
    depth_sp: npt.NDArray[np.float64],
) -> None:
    """Send the decimated 3D rows: pose, fins, trail, surface patch, depth-setpoint plane.

    Args:
        rec: The recording stream.
        state: m x 15 plant states (SI, NED, rad) of the decimated rows.
        t: Their simulated times (s).
        wall: Their wall times (``datetime64[ns]``).
        depth_sp: Their depth setpoints (m, NaN when the depth channel is inactive).
    """
    times = [rr.TimeColumn("sim_time", duration=ns(t)), rr.TimeColumn("wall_time", timestamp=wall)]
    m, pos = len(t), state[:, 6:9]
    rec.send_columns(
        "/world/vehicle",
        indexes=times,
        columns=rr.Transform3D.columns(
            translation=pos, quaternion=quat_zyx(state[:, 9], state[:, 10], state[:, 11])
        ),
    )
    fins = fin_quats(state[:, 12], state[:, 13]).reshape(-1, 4)
    rec.send_columns(
        "/world/vehicle/fins",
        indexes=times,
        columns=rr.Boxes3D.columns(quaternions=fins).partition([4] * m),
    )
    rec.send_columns("/world/trajectory", indexes=times, columns=rr.Points3D.columns(positions=pos))
    surface = pos.copy()
    surface[:, 2] = 0.0
    rec.send_columns("/world/surface", indexes=times, columns=rr.Boxes3D.columns(centers=surface))
    active = np.isfinite(depth_sp)
    plane = pos.copy()
    plane[:, 2] = np.where(active, depth_sp, 0.0)
    half = np.where(active[:, None], np.array(_PLANE_HALF), 0.0)
    rec.send_columns(
        "/world/depth_setpoint",
        indexes=times,
        columns=rr.Boxes3D.columns(centers=plane, half_sizes=half),
    )


def log_world_static(rec: rr.RecordingStream) -> None:
    """Static scene content: NED coordinates, hull, fins, surface, depth plane, trail style."""
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
    rec.log(
        "/world/vehicle/hull",
        rr.Ellipsoids3D(half_sizes=[_HULL_HALF], colors=[[255, 200, 0]], fill_mode="Solid"),
        static=True,
    )
    rec.log(
        "/world/vehicle/fins",
        rr.Boxes3D(
            centers=_FIN_CENTERS, half_sizes=_FIN_HALF, colors=[[60, 60, 60]] * 4, fill_mode="Solid"
        ),
        static=True,
    )
    rec.log(
        "/world/surface",
        rr.Boxes3D(half_sizes=[_SURFACE_HALF], colors=[[40, 110, 200, 60]], fill_mode="Solid"),
        static=True,
    )
    rec.log(
        "/world/depth_setpoint",
        rr.Boxes3D.from_fields(colors=[[255, 150, 0, 90]], fill_mode="Solid"),
        static=True,
    )
    rec.log(
        "/world/trajectory",
        rr.Points3D.from_fields(radii=[_TRAIL_RADIUS], colors=[[0, 120, 255]]),
        static=True,
    )
