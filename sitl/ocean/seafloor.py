"""The seafloor: flat, or a bathymetry grid in NED with bilinear interpolation. Depths in m, down.

``[seafloor] depth_m = 25`` is a flat floor. A gridded floor names a file of depths::

    [seafloor]
    grid = "shelf.csv"          # relative to the environment file
    origin_north_m = -200.0     # NED position of grid node [0, 0] (m)
    origin_east_m = -200.0
    spacing_m = 50.0            # node spacing, north and east (m)

The grid file is a CSV (comma-separated, ``#`` comments) or a NumPy ``.npy`` array of
seafloor depths (m, positive down): row i is north = origin_north + i * spacing, column j
is east = origin_east + j * spacing. Between nodes the depth is bilinear; outside the grid the
nearest edge value holds (the grid should cover the operating area). No ``[seafloor]`` at all
is bottomless water (depth +inf), today's behaviour.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import kernel
from sitl.ocean.fields import EnvironmentFileError, Field, read_numbers, read_string

Vec: TypeAlias = npt.NDArray[np.float64]

#: Packed layout: kind (0 bottomless, 1 flat, 2 grid), flat depth, origin n/e, spacing, rows, cols.
P_KIND, P_DEPTH, P_N0, P_E0, P_DX, P_ROWS, P_COLS = range(7)
P_GRID = 7
KIND_NONE, KIND_FLAT, KIND_GRID = 0, 1, 2

_FLAT = {"depth_m": Field(unit="m")}
_GRID = {
    "origin_north_m": Field(unit="m"),
    "origin_east_m": Field(unit="m"),
    "spacing_m": Field(unit="m", positive=True),
}


@dataclass(frozen=True, eq=False)
class SeafloorSpec:
    """A flat or gridded seafloor (depths m, positive down, NED).

    Attributes:
        depth: Flat-floor depth (m); ignored when ``grid`` is given.
        grid: Depths at the nodes (rows north, columns east), read-only, or None.
        origin_north, origin_east: NED position of node [0, 0] (m).
        spacing: Node spacing (m).
        source: The grid file, for messages.
    """

    depth: float = math.inf
    grid: Vec | None = field(default=None, repr=False)
    origin_north: float = 0.0
    origin_east: float = 0.0
    spacing: float = 1.0
    source: str = ""

    def depth_at(self, north: float, east: float) -> float:
        """Seafloor depth (m, down) under a NED position (m)."""
        return float(seafloor_depth(pack_seafloor(self), north, east))


def parse_seafloor(table: Mapping[str, Any], *, base: Path, path: str = "seafloor") -> SeafloorSpec:
    """Read ``[seafloor]``: ``depth_m`` (flat) or ``grid`` with its origin and spacing.

    Args:
        table: The section.
        base: Folder of the environment file (grid paths are relative to it).
        path: Key path, for messages.

    Raises:
        EnvironmentFileError: a bad key, value or grid file.
    """
    grid_name = read_string(table, "grid", path=path)
    if grid_name is None:
        flat = read_numbers(table, _FLAT, path=path, other=frozenset())
        return SeafloorSpec(depth=flat["depth_m"])
    if "depth_m" in table:
        raise EnvironmentFileError(f"{path}: give either depth_m or grid, not both")
    g = read_numbers(table, _GRID, path=path, other=frozenset({"grid"}))
    grid_path = base / grid_name
    grid = load_grid(grid_path, key=f"{path}.grid")
    return SeafloorSpec(
        grid=grid, origin_north=g["origin_north_m"], origin_east=g["origin_east_m"],
        spacing=g["spacing_m"], source=str(grid_path),
    )  # fmt: skip


def load_grid(path: Path, *, key: str) -> Vec:
    """Read a bathymetry grid (CSV or .npy) of finite depths, at least 2 x 2.

    Raises:
        EnvironmentFileError: unreadable, not numeric, wrong shape or non-finite.
    """
    try:
        if path.suffix == ".npy":
            grid = np.load(path, allow_pickle=False)
        else:
            grid = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    except (OSError, ValueError) as exc:
        raise EnvironmentFileError(f"{key}: cannot read {path}: {exc}") from exc
    grid = np.asarray(grid, dtype=np.float64)
    if grid.ndim != 2 or grid.shape[0] < 2 or grid.shape[1] < 2:
        raise EnvironmentFileError(f"{key}: {path} must be a 2-D grid of at least 2 x 2 depths")
    bad = np.argwhere(~np.isfinite(grid))
    if bad.size:
        i, j = bad[0]
        raise EnvironmentFileError(f"{key}: {path} row {i} column {j} is not finite")
    grid.setflags(write=False)
    return grid


def pack_seafloor(spec: SeafloorSpec | None) -> Vec:
    """The parameter vector of ``seafloor_depth`` (layout ``P_*``); None = bottomless."""
    if spec is None:
        p = np.zeros(P_GRID)
        p[P_KIND], p[P_DEPTH] = KIND_NONE, math.inf
        return p
    if spec.grid is None:
        p = np.zeros(P_GRID)
        p[P_KIND], p[P_DEPTH] = KIND_FLAT, spec.depth
        return p
    rows, cols = spec.grid.shape
    p = np.zeros(P_GRID + rows * cols)
    p[P_KIND], p[P_N0], p[P_E0], p[P_DX] = (
        KIND_GRID,
        spec.origin_north,
        spec.origin_east,
        spec.spacing,
    )
    p[P_ROWS], p[P_COLS] = rows, cols
    p[P_GRID:] = spec.grid.ravel()
    return p


@kernel
def _cell(x, n):  # type: ignore[no-untyped-def]
    """Cell index and fraction of grid coordinate x on n nodes (edge value held outside)."""
    if x <= 0.0:
        return 0, 0.0
    if x >= n - 1:
        return n - 2, 1.0
    i = int(x)
    return i, x - i


@kernel
def seafloor_depth(p, north, east):  # type: ignore[no-untyped-def]
    """Seafloor depth (m, down) under a NED position: flat, bilinear on the grid, or inf."""
    kind = int(p[P_KIND])
    if kind != KIND_GRID:
        return p[P_DEPTH]
    rows, cols = int(p[P_ROWS]), int(p[P_COLS])
    i, fi = _cell((north - p[P_N0]) / p[P_DX], rows)
    j, fj = _cell((east - p[P_E0]) / p[P_DX], cols)
    b = P_GRID + i * cols + j
    d00, d01 = p[b], p[b + 1]
    d10, d11 = p[b + cols], p[b + cols + 1]
    return (1.0 - fi) * ((1.0 - fj) * d00 + fj * d01) + fi * ((1.0 - fj) * d10 + fj * d11)


@kernel
def seafloor_slope(p, north, east):  # type: ignore[no-untyped-def]
    """Gradient (d depth / d north, d depth / d east) of the floor under a NED position."""
    if int(p[P_KIND]) != KIND_GRID:
        return 0.0, 0.0
    rows, cols, dx = int(p[P_ROWS]), int(p[P_COLS]), p[P_DX]
    i, fi = _cell((north - p[P_N0]) / dx, rows)
    j, fj = _cell((east - p[P_E0]) / dx, cols)
    b = P_GRID + i * cols + j
    d00, d01 = p[b], p[b + 1]
    d10, d11 = p[b + cols], p[b + cols + 1]
    dn = ((1.0 - fj) * (d10 - d00) + fj * (d11 - d01)) / dx
    de = ((1.0 - fi) * (d01 - d00) + fi * (d11 - d10)) / dx
    return dn, de
