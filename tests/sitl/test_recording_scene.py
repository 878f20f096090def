"""The 3D scene (sitl/recording/scene.py, hull.py, world.py, plan.py), read back from the file.

A short open-loop run with stern-plane and rudder steps, a mission, a flat seafloor and a
uniform current; then the hull at another size, a gridded seafloor, a current field, bad input,
and the Sim drawing an uploaded mission.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import rerun.blueprint as rrb
from pymavlink.dialects.v20 import ardupilotmega as mavlink

import autopilot as ap
from autopilot import ActuatorCommand, PitchMode, Setpoint, YawMode
from autopilot.guidance import Point
from autopilot.mission_items import ChangeSpeed, Home, Loiter, Surface, Waypoint
from autopilot.state import I_DR, I_DS, I_PSI, I_Z
from sitl.core import SimConfig, Simulation
from sitl.ocean import load_environment
from sitl.plant import load_vehicle
from sitl.recording import Recorder, RecorderConfig, fence_outlines, mission_path
from sitl.recording.blueprint import blueprint
from sitl.recording.hull import fins, hull_mesh, myring_radius
from sitl.recording.plan import FENCE_CIRCLE_SEGMENTS
from sitl.recording.scene import fin_quats, quat_zyx
from sitl.recording.world import CURRENT_ARROW_S
from sitl.vehicle.fence import Zone
from tests.sitl.rrd_read import entities, read_rows, read_static
from tests.sitl.sim_harness import HOME, Harness
from tests.sitl.vehicle.test_auto import SQUARE, upload

DT_S = 0.01
DURATION_S = 6.0
STEP_T_S = 2.0
FIN_STEP_RAD = math.radians(8.0)
DEPTH_SP_M = 4.0
SIZE_TOL_M = 1e-3  # mesh extents vs the vehicle file (float32 vertices, 48 stations)
VOLUME_TOL = 0.02  # 24-sided polygon sections and 48 stations vs the smooth profile
ANGLE_TOL_RAD = 1e-6  # float32 quaternions
OFFSET_TOL_M = 1e-4
SEAFLOOR_M = 30.0
CURRENT_TOL_M_S = 1e-6  # float32 arrow vectors
CURRENT_NED_M_S = (0.2, -0.1, 0.0)
MISSION = [[0.0, 0.0, 0.0], [50.0, 0.0, 5.0], [50.0, 30.0, 8.0]]
#: View contents only a gridded seafloor, a current field or an uploaded fence fill (this run
#: has a flat seafloor, a uniform current and no fence).
_OPTIONAL = {"/world/seafloor", "/world/current", "/world/fence"}


@dataclass
class Run:
    path: Path
    t: np.ndarray
    states: np.ndarray
    commands: np.ndarray  # n x 2: delta_s, delta_r commanded (rad)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    path = tmp_path_factory.mktemp("scene") / "scene.rrd"
    model = load_vehicle()
    config = RecorderConfig(
        hull_length_m=model.params.length, hull_diameter_m=model.params.diameter
    )
    rec = Recorder.open(path, metadata={"test": "scene"}, config=config)
    rec.environment(seafloor=SEAFLOOR_M, current=CURRENT_NED_M_S)
    rec.mission(1.0, MISSION, ["H", "1", "2"])
    rec.event(STEP_T_S, "fin step")
    s = model.initial_state(depth_m=3.0, u_m_s=1.5)
    rest = ap.initial_state(s)
    ts, states, cmds = [], [], []
    for k in range(round(DURATION_S / DT_S)):
        after = k * DT_S >= STEP_T_S
        cmd = ActuatorCommand(
            delta_s=FIN_STEP_RAD if after else 0.0,
            delta_r=-FIN_STEP_RAD if after else 0.0,
            n=1500.0,
        )
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
        t = (k + 1) * DT_S
        sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, depth=DEPTH_SP_M)
        rec.record(t, state=s, command=cmd, setpoint=sp, ap_state=rest, mode="GUIDED")
        ts.append(t)
        states.append(s)
        cmds.append((cmd.delta_s, cmd.delta_r))
    rec.close()
    return Run(path=path, t=np.array(ts), states=np.array(states), commands=np.array(cmds))


def _at(run: Run, t: np.ndarray) -> np.ndarray:
    """Indices of the recorded steps at times t."""
    return np.searchsorted(run.t, t - 1e-9)


def test_the_scene_entities_are_there(run: Run) -> None:
    want = {
        "/world", "/world/vehicle", "/world/vehicle/body", "/world/vehicle/body/hull",
        "/world/vehicle/body/fins", "/world/vehicle/chase", "/world/vehicle/depth_setpoint",
        "/world/vehicle/marker", "/world/vehicle/current", "/world/follow",
        "/world/follow/surface", "/world/follow/surface_grid", "/world/follow/seafloor",
        "/world/follow/seafloor_grid", "/world/trajectory", "/world/mission/path",
        "/world/mission/waypoints",
    }  # fmt: skip
    missing = want - entities(run.path)
    assert not missing, f"want the scene entities, missing {sorted(missing)}"


def test_hull_is_the_vehicle_file_size_with_nose_and_tail_cone(run: Run) -> None:
    p = load_vehicle().params
    v = np.array(read_static(run.path, "/world/vehicle/body/hull", "Mesh3D:vertex_positions"))
    length = v[:, 0].max() - v[:, 0].min()
    radius = np.hypot(v[:, 1], v[:, 2])
    assert abs(length - p.length) < SIZE_TOL_M, f"want length {p.length} m got {length:.4f}"
    assert abs(2 * radius.max() - p.diameter) < SIZE_TOL_M, (
        f"want diameter {p.diameter} m got {2 * radius.max():.4f}"
    )
    nose, tail = radius[v[:, 0] > v[:, 0].max() - 0.01], radius[v[:, 0] < v[:, 0].min() + 0.01]
    assert nose.max() < 0.5 * p.diameter / 2, f"want a nose narrower than the body: {nose.max()}"
    assert tail.max() < 0.3 * p.diameter / 2, f"want a tail cone: end radius {tail.max()}"


def test_hull_scales_with_the_vehicle_file_and_faces_outward() -> None:
    mesh = hull_mesh(2.0, 0.3)
    v, tri = mesh.vertices, mesh.triangles
    assert abs(np.ptp(v[:, 0]) - 2.0) < SIZE_TOL_M, f"want 2.0 m got {np.ptp(v[:, 0])}"
    assert abs(2 * np.hypot(v[:, 1], v[:, 2]).max() - 0.3) < SIZE_TOL_M
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    normal = np.cross(b - a, c - a)
    # The Myring body is convex: seen from the middle of its axis every face points away.
    mid = np.array([(v[:, 0].max() + v[:, 0].min()) / 2.0, 0.0, 0.0])
    facing = np.einsum("ij,ij->i", normal, (a + b + c) / 3.0 - mid)
    assert (facing > 0).all(), f"want every triangle facing outward, {int((facing <= 0).sum())} not"
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # closed: divergence theorem
    x = np.linspace(v[:, 0].min(), v[:, 0].max(), 2001)
    x_nose = 0.611 * 2.0 / 1.3327 - x  # back to stations aft of the nose, Prestero's scale
    want = np.pi * np.trapezoid((myring_radius(x_nose * 1.3327 / 2.0) * 0.3 / 0.191) ** 2, x)
    assert abs(volume / want - 1.0) < VOLUME_TOL, f"want closed volume {want:.4f} got {volume:.4f}"


def test_fins_sit_on_the_tail_and_reach_the_prestero_tip_radius() -> None:
    f = fins(1.3327, 0.191)
    tip = np.abs(f.centers[:, 1:]).max(axis=1) + f.half_sizes[:, 1:].max(axis=1)
    root = np.abs(f.centers[:, 1:]).max(axis=1) - f.half_sizes[:, 1:].max(axis=1)
    hull_r = float(myring_radius(np.array([0.611 + 0.638]))[0])
    assert np.allclose(f.centers[:, 0], -0.638), f"want the fin post at x=-0.638 m: {f.centers}"
    assert np.allclose(tip, 0.131, atol=1e-6), f"want fin tips 0.131 m from the axis: {tip}"
    assert np.allclose(root, hull_r, atol=1e-6), f"want fin roots on the hull ({hull_r}): {root}"


def test_fins_turn_with_the_applied_fin_states_not_the_commands(run: Run) -> None:
    t, rows = read_rows(run.path, "/world/vehicle/body/fins", "Boxes3D:quaternions")
    q = np.array(rows)  # m x 4 fins x 4
    i = _at(run, t)
    want = fin_quats(run.states[i, I_DS], run.states[i, I_DR])
    err = np.abs(q - want).max(axis=(1, 2))
    j = int(err.argmax())
    assert err[j] < ANGLE_TOL_RAD, f"want fins at the applied angles got {q[j]} at t={t[j]:.2f}"
    lagging = (t > STEP_T_S) & (np.abs(run.states[i, I_DS] - run.commands[i, 0]) > 0.01)
    assert lagging.any(), "the servo lag should leave applied != command for a while"
    angle = 2 * np.arctan2(q[lagging, 0, 1], q[lagging, 0, 3])
    assert np.all(np.abs(angle - FIN_STEP_RAD) > 0.005), "fins drawn at the command, not applied"


def test_chase_frame_is_the_heading_only(run: Run) -> None:
    t, rows = read_rows(run.path, "/world/vehicle/chase", "Transform3D:quaternion")
    q = np.array([r[0] for r in rows])
    i = _at(run, t)
    want = quat_zyx(0.0 * t, 0.0 * t, run.states[i, I_PSI])
    assert np.abs(q - want).max() < ANGLE_TOL_RAD, "want the chase frame at the heading only"
    assert np.abs(run.states[i, 9:11]).max() > 1e-3, "want some roll/pitch to tell them apart"


def test_depth_square_sits_at_the_setpoint_relative_to_the_vehicle(run: Run) -> None:
    t, rows = read_rows(run.path, "/world/vehicle/depth_setpoint", "Boxes3D:centers")
    z = np.array([r[0][2] for r in rows])
    want = DEPTH_SP_M - run.states[_at(run, t), I_Z]
    assert np.abs(z - want).max() < OFFSET_TOL_M, f"want square at sp - depth got {z[:3]}"


def test_mission_path_and_labelled_waypoints(run: Run) -> None:
    t, strips = read_rows(run.path, "/world/mission/path", "LineStrips3D:strips")
    assert list(t) == [1.0], f"want the path from t=1 s got {t}"
    np.testing.assert_allclose(np.array(strips[0][0]), MISSION, atol=1e-6)
    _, labels = read_rows(run.path, "/world/mission/waypoints", "Points3D:labels")
    assert labels[0] == ["H", "1", "2"], f"got {labels}"


def test_flat_seafloor_and_uniform_current(run: Run) -> None:
    centers = read_static(run.path, "/world/follow/seafloor", "Boxes3D:centers")
    assert centers[0][2] == SEAFLOOR_M, f"want the seafloor at {SEAFLOOR_M} m got {centers}"
    vectors = np.array(read_static(run.path, "/world/vehicle/current", "Arrows3D:vectors"))
    want = np.array(CURRENT_NED_M_S) * CURRENT_ARROW_S
    assert np.allclose(vectors, want, atol=1e-5), f"want arrows {want} got {vectors[:2]}"


def test_grid_seafloor_field_current_and_bad_input(tmp_path: Path) -> None:
    path = tmp_path / "env.rrd"
    rec = Recorder.open(path, metadata={})
    north, east = np.array([0.0, 10.0, 20.0]), np.array([0.0, 10.0])
    depth = np.array([[20.0, 21.0], [22.0, 23.0], [24.0, 25.0]])
    rec.environment(seafloor=(north, east, depth))
    points = np.array([[0.0, 0.0, 5.0], [10.0, 0.0, 5.0]])
    velocity = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]])
    rec.environment(7.5, current=(points, velocity))
    with pytest.raises(ValueError, match="want depth of shape"):
        rec.environment(seafloor=(north, east, depth.T))
    with pytest.raises(ValueError, match="finite and > 0"):
        rec.environment(seafloor=-3.0)
    with pytest.raises(ValueError, match="k x 3 points"):
        rec.environment(current=(points, velocity[:1]))
    with pytest.raises(ValueError, match="NED velocity"):
        rec.environment(current=[0.1, 0.2])
    rec.close()
    verts = np.array(read_static(path, "/world/seafloor", "Mesh3D:vertex_positions"))
    assert verts.shape == (6, 3), f"want a 3 x 2 grid of vertices got {verts.shape}"
    assert verts[-1].tolist() == [20.0, 10.0, 25.0], f"want the last at N 20, E 10, 25 m: {verts}"
    t, vec = read_rows(path, "/world/current", "Arrows3D:vectors")
    assert list(t) == [7.5], f"want the field from t=7.5 s got {t}"
    np.testing.assert_allclose(vec[0], velocity * CURRENT_ARROW_S, atol=1e-6)


def test_mission_path_of_typed_items() -> None:
    items = [
        Home(position=Point(north=0.0, east=0.0)),
        ChangeSpeed(speed_m_s=1.2),
        Waypoint(position=Point(north=40.0, east=0.0), depth=5.0),
        Loiter(center=Point(north=40.0, east=20.0), depth=8.0, turns=1.0),
        Surface(),
    ]
    path = mission_path(items)
    np.testing.assert_array_equal(path.points_ned, [[0, 0, 0], [40, 0, 5], [40, 20, 8]])
    assert path.labels == ("H", "2", "3"), f"want labels by sequence number got {path.labels}"


def test_sim_draws_each_uploaded_mission_at_the_step_it_completes(tmp_path: Path) -> None:
    path = tmp_path / "sim.rrd"
    h = Harness()
    h.core.recorder = Recorder.open(path, metadata={})
    h.run(0.5)
    assert upload(h, SQUARE) == mavlink.MAV_MISSION_ACCEPTED
    t_upload = h.sim.t
    h.run(0.5)
    h.sim.close()
    t, pts = read_rows(path, "/world/mission/waypoints", "Points3D:positions")
    assert len(t) == 1, f"want one mission drawn got {len(t)}"
    assert abs(t[0] - t_upload) < 1e-9, f"want it at the upload's step {t_upload} got {t[0]}"
    ned = np.array(pts[0])
    assert ned.shape == (3, 3), f"want home and two waypoints got {ned}"
    assert np.allclose(ned[1:, :2], [[30.0, 0.0], [30.0, 30.0]], atol=0.05), f"got {ned}"
    assert np.allclose(ned[1:, 2], 2.0), f"want the waypoints at 2 m depth got {ned[:, 2]}"


def _views(node: object) -> list[object]:
    """Every view of a blueprint container tree."""
    if isinstance(node, rrb.View):
        return [node]
    return [v for child in getattr(node, "contents", []) for v in _views(child)]


def test_every_view_looks_at_entities_the_recording_has(run: Run) -> None:
    logged = entities(run.path)
    views = _views(blueprint().root_container)
    assert len(views) >= 13, f"want the 3D views, 9 plots, events and run: {len(views)}"
    for view in views:
        origin = str(view.origin)  # type: ignore[attr-defined]
        assert origin == "/" or any(e == origin or e.startswith(origin + "/") for e in logged), (
            f"view {view.name!r}: origin {origin} has no data"  # type: ignore[attr-defined]
        )
        rules = view.contents  # type: ignore[attr-defined]
        for rule in [rules] if isinstance(rules, str) else list(rules or []):
            path = str(rule).removeprefix("+ ").removeprefix("- ").removesuffix("/**")
            assert (
                path in {"/", "$origin"}
                or any(e.startswith(path) for e in logged)
                or (path in _OPTIONAL)
            ), f"view {view.name!r}: {rule} matches nothing"  # type: ignore[attr-defined]


def _core_run(path: Path, environment: str, seconds: float) -> Simulation:
    """A still vehicle in a shipped environment for ``seconds``, recorded to ``path``."""
    sim = Simulation(SimConfig(home=HOME), model=load_vehicle(), gains=ap.load_gains(),
                     recorder=Recorder.open(path, metadata={}),
                     environment=load_environment(environment))  # fmt: skip
    sim.step(round(seconds / sim.dt))
    sim.close()
    return sim


def test_the_simulation_draws_its_seafloor_and_current(tmp_path: Path) -> None:
    path = tmp_path / "coastal.rrd"
    sim = _core_run(path, "coastal_survey", 2.01)  # ends on the third arrow row
    centers = read_static(path, "/world/follow/seafloor", "Boxes3D:centers")
    want_floor = sim.environment.seafloor.depth  # type: ignore[union-attr]
    assert centers[0][2] == want_floor, f"want the 25 m shelf at {want_floor} m got {centers}"
    t, vectors = read_rows(path, "/world/vehicle/current", "Arrows3D:vectors")
    np.testing.assert_allclose(t, [0.01, 1.01, 2.01], atol=1e-9, err_msg="want arrows at 1 Hz")
    got = np.array(vectors[-1][0]) / CURRENT_ARROW_S
    want = sim.current_ned  # the water velocity for the next plant step: drawn at t = 2.01 s
    assert np.allclose(got, want, atol=CURRENT_TOL_M_S), f"want {want} m/s got {got} at t=2.01"
    assert np.linalg.norm(want) > 0.1, f"want the tide flowing got {want} m/s"


def test_a_charted_seafloor_is_drawn_from_its_grid(tmp_path: Path) -> None:
    path = tmp_path / "shelf.rrd"
    sim = _core_run(path, "shelf_edge", 0.05)
    floor = sim.environment.seafloor
    assert floor is not None, "want the shelf edge's seafloor"
    assert floor.grid is not None, "want the shelf edge gridded"
    verts = np.array(read_static(path, "/world/seafloor", "Mesh3D:vertex_positions"))
    assert len(verts) == floor.grid.size, f"want a vertex per node got {len(verts)}"
    for n, e, d in verts[:: max(1, len(verts) // 7)]:
        want = floor.depth_at(float(n), float(e))
        assert abs(d - want) < OFFSET_TOL_M, f"want depth {want} m at ({n}, {e}) got {d}"


def test_fence_outlines_close_polygons_and_draw_circles() -> None:
    square = Zone(inclusion=True, vertices=(Point(north=0.0, east=0.0),
                                            Point(north=100.0, east=0.0),
                                            Point(north=100.0, east=100.0)))  # fmt: skip
    circle = Zone(inclusion=False, center=Point(north=50.0, east=-20.0), radius_m=30.0)
    drawn = fence_outlines([square, circle])
    assert drawn.inclusion == (True, False), f"got {drawn.inclusion}"
    tri = drawn.strips[0]
    np.testing.assert_array_equal(tri[:, :2], [[0, 0], [100, 0], [100, 100], [0, 0]])
    ring = drawn.strips[1]
    r = np.hypot(ring[:, 0] - 50.0, ring[:, 1] + 20.0)
    assert len(ring) == FENCE_CIRCLE_SEGMENTS + 1, f"want a closed ring got {len(ring)} points"
    assert np.allclose(r, 30.0, atol=1e-9), f"want every point on the 30 m circle got {r.min()}"
    assert np.allclose(ring[0], ring[-1]), "want the circle closed"
    assert not np.any(tri[:, 2]), f"want the polygon at the surface got depths {tri[:, 2]}"
    assert not np.any(ring[:, 2]), "want the circle at the surface"
    assert fence_outlines([]).strips == (), "no zones, nothing drawn"


def test_sim_draws_each_uploaded_fence_and_clears_it(tmp_path: Path) -> None:
    path = tmp_path / "fence.rrd"
    h = Harness()
    h.core.recorder = Recorder.open(path, metadata={})
    h.run(0.5)
    keep_in = Zone(inclusion=True, center=Point(north=0.0, east=0.0), radius_m=200.0)
    keep_out = Zone(inclusion=False, vertices=(Point(north=40.0, east=-10.0),
                                               Point(north=60.0, east=-10.0),
                                               Point(north=60.0, east=10.0)))  # fmt: skip
    h.core.set_fence([keep_in, keep_out])
    t_upload = h.core.t
    h.run(0.5)
    h.core.set_fence([])
    t_clear = h.core.t
    h.run(0.5)
    h.sim.close()
    t, strips = read_rows(path, "/world/fence", "LineStrips3D:strips")
    assert list(t) == pytest.approx([t_upload, t_clear], abs=1e-9), (
        f"want the fence drawn at {t_upload} s and cleared at {t_clear} s got {list(t)}"
    )
    assert len(strips[0]) == 2, f"want two zones drawn got {len(strips[0])}"
    tri = np.array(strips[0][1])
    np.testing.assert_allclose(tri[:, :2], [[40, -10], [60, -10], [60, 10], [40, -10]], atol=1e-6)
    assert len(strips[1]) == 0, f"want the drawing cleared got {len(strips[1])} zones"
    _, colors = read_rows(path, "/world/fence", "LineStrips3D:colors")
    assert len(set(colors[0])) == 2, f"want inclusion and exclusion drawn apart got {colors[0]}"


def test_the_circle_fence_about_home_is_drawn_while_the_vehicle_checks_it(tmp_path: Path):
    """Drawn from arming (the fence is checked armed only), redrawn resized, gone when off."""
    from dataclasses import replace

    from sitl.vehicle.fence import CIRCLE, FenceSettings

    path = tmp_path / "circle.rrd"
    sim = Simulation(SimConfig(home=HOME), model=load_vehicle(), gains=ap.load_gains())
    sim.recorder = Recorder.open(path, metadata={})
    sim.set_settings(replace(sim.settings, fence=FenceSettings(enabled=True, types=CIRCLE,
                                                               radius_m=40.0)))  # fmt: skip
    sim.step(50)  # disarmed: not checked, not drawn
    sim.arm()
    sim.step(20)
    t_on = sim.t
    sim.set_settings(replace(sim.settings, fence=replace(sim.settings.fence, radius_m=80.0)))
    sim.step(20)
    t_big = sim.t
    sim.enable_fence(False)
    sim.step(20)
    sim.close()
    t, strips = read_rows(path, "/world/fence", "LineStrips3D:strips")
    assert len(t) == 3, f"want drawn, redrawn and cleared got {len(t)} rows at {list(t)}"
    assert t_on - 0.2 < t[0] <= t_on, f"want it drawn at the first check after arming got {t[0]}"
    assert t_big - 0.2 < t[1] <= t_big, f"want it redrawn after the resize got {t[1]}"
    for row, radius in ((0, 40.0), (1, 80.0)):
        ring = np.array(strips[row][0])
        r = np.hypot(ring[:, 0], ring[:, 1])
        assert np.allclose(r, radius, atol=1e-3), f"want a {radius} m circle about home got {r}"
    assert len(strips[2]) == 0, f"want the drawing cleared with the fence off got {strips[2]}"
