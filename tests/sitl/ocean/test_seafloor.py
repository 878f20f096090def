"""The seafloor: flat, bilinear on a grid (CSV or .npy), edges held, bad grids rejected."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.ocean import EnvironmentFileError
from sitl.ocean.seafloor import SeafloorSpec, pack_seafloor, seafloor_depth, seafloor_slope
from tests.sitl.ocean.harness import environment

DEPTH_TOL_M = 1e-9
#: A plane plus a bilinear term: bilinear interpolation reproduces it exactly.
GRID = np.array([[20.0 + 0.5 * i + 0.25 * j + 0.01 * i * j for j in range(4)] for i in range(3)])


def exact(north: float, east: float) -> float:
    i, j = (north + 100.0) / 50.0, (east - 10.0) / 50.0
    return 20.0 + 0.5 * i + 0.25 * j + 0.01 * i * j


def grid_toml(tmp_path, name: str) -> str:
    return (f'[seafloor]\ngrid = "{name}"\norigin_north_m = -100.0\norigin_east_m = 10.0\n'
            "spacing_m = 50.0\n")  # fmt: skip


def test_flat_and_bottomless():
    assert seafloor_depth(pack_seafloor(SeafloorSpec(depth=25.0)), 1e6, -3.0) == 25.0
    assert seafloor_depth(pack_seafloor(None), 0.0, 0.0) == math.inf


@pytest.mark.parametrize("suffix", [".csv", ".npy"])
def test_grid_is_bilinear_between_nodes_and_held_outside(tmp_path, suffix):
    name = f"shelf{suffix}"
    if suffix == ".npy":
        np.save(tmp_path / name, GRID)
    else:
        np.savetxt(tmp_path / name, GRID, delimiter=",", header="depths (m), rows north")
    floor = environment(tmp_path, grid_toml(tmp_path, name)).seafloor
    assert floor is not None
    for n, e in [(-100.0, 10.0), (-61.0, 47.5), (0.0, 160.0), (-12.3, 99.9)]:
        assert floor.depth_at(n, e) == pytest.approx(exact(n, e), abs=DEPTH_TOL_M), f"at {n}, {e}"
    assert floor.depth_at(-500.0, -500.0) == pytest.approx(GRID[0, 0]), "want the corner held"
    assert floor.depth_at(1e4, 35.0) == pytest.approx(exact(0.0, 35.0)), "want the edge held"
    dn, de = seafloor_slope(pack_seafloor(floor), -75.0, 60.0)
    h = 1e-4
    want_dn = (exact(-75.0 + h, 60.0) - exact(-75.0 - h, 60.0)) / (2 * h)
    want_de = (exact(-75.0, 60.0 + h) - exact(-75.0, 60.0 - h)) / (2 * h)
    assert (dn, de) == pytest.approx((want_dn, want_de), rel=1e-6)


def test_bad_grids_are_named(tmp_path):
    bad = GRID.copy()
    bad[1, 2] = np.nan
    np.save(tmp_path / "bad.npy", bad)
    with pytest.raises(EnvironmentFileError, match="row 1 column 2 is not finite"):
        environment(tmp_path, grid_toml(tmp_path, "bad.npy"))
    (tmp_path / "one.csv").write_text("1,2,3\n", encoding="utf-8")
    with pytest.raises(EnvironmentFileError, match="at least 2 x 2"):
        environment(tmp_path, grid_toml(tmp_path, "one.csv"))
    with pytest.raises(EnvironmentFileError, match=r"seafloor\.grid: cannot read"):
        environment(tmp_path, grid_toml(tmp_path, "missing.csv"))
