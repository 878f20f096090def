"""sitl/core/simulation.py: the headless core, and its equality with the MAVLink process.

The same timed commands, given once as core calls and once as a ``--script`` of MAVLink
messages to a real ``python -m sitl`` process over UDP, give bit-identical recordings.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable

import numpy as np
import pytest

from autopilot.guidance import Point
from autopilot.mission_executor import Surface, Waypoint
from autopilot.state import I_PSI, I_THETA, I_X, I_Y, I_Z
from sitl.core import (
    HomeMoved,
    ItemReached,
    Mode,
    Notice,
    SetpointInput,
    Severity,
    Simulation,
    simulation,
)
from sitl.core.reactions import VELOCITY_TIMEOUT_S
from sitl.geo import DEFAULT_HOME, geo_of
from sitl.recording import SERIES, Recorder
from sitl.vehicle.guided import GotoTarget
from tests.sitl.rrd_read import read_scalars
from tests.sitl.sitl_client import REPO

DT_S = 0.01
DEPTH_TOL_M = 0.2
HEADING_TOL_DEG = 1.0


@pytest.fixture
def sim() -> Simulation:
    return simulation()


def test_guided_depth_and_heading_without_mavlink(sim):
    assert sim.arm().ok
    assert sim.set_mode("GUIDED").ok
    assert sim.set_rpm(1500.0).ok
    assert sim.set_depth(8.0) == []
    assert sim.set_heading(math.radians(90.0)).ok
    sim.step(round(90.0 / DT_S))
    depth, heading = float(sim.state[I_Z]), math.degrees(sim.state[I_PSI]) % 360.0
    assert abs(depth - 8.0) <= DEPTH_TOL_M, f"want 8 (± {DEPTH_TOL_M}) m got {depth:.3f} at t=90"
    assert abs(heading - 90.0) <= HEADING_TOL_DEG, f"want 90 deg got {heading:.2f} at t=90"
    assert sim.t == pytest.approx(90.0)


def test_refusals_are_outcomes_and_notices_with_reasons(sim):
    out = sim.set_mode(1)  # ACRO: an ArduSub mode this AUV does not fly
    assert not out.ok
    assert "ACRO" in out.text
    assert not sim.set_mode("AUTO").ok, "want AUTO refused without a mission"
    notes = sim.set_depth(5.0)  # MANUAL: setpoints are ignored, with a reason
    assert notes
    assert "ignored in MANUAL" in notes[0]
    events = sim.step()
    texts = [e.text for e in events if isinstance(e, Notice)]
    assert texts == notes
    assert all(e.severity is Severity.WARNING for e in events if isinstance(e, Notice))


def test_keyed_notices_repeat_at_most_every_two_simulated_seconds(sim):
    first: list[object] = []
    for _ in range(50):  # a client re-sending an ignored setpoint at 50 Hz for 1 s
        sim.set_depth(5.0)
        first += [e for e in sim.step(2) if isinstance(e, Notice)]
    sim.step(round(1.5 / DT_S))
    sim.set_depth(5.0)  # t = 2.5 s: more than 2 s after the first
    again = [e for e in sim.take_events() if isinstance(e, Notice)]
    assert len(first) == 1, f"want one notice in the first second got {len(first)}"
    assert len(again) == 1, "want the notice again after 2 s of simulated time"


def test_a_mission_is_flown_headless_and_reports_items(sim):
    items = (Waypoint(position=_point(20.0, 0.0), depth=2.0), Surface())
    sim.set_mission(items)
    assert not sim.start_mission().ok, "want MISSION_START refused while disarmed"
    sim.arm()
    assert sim.start_mission().ok
    assert sim.mode is Mode.AUTO
    reached: list[int] = []
    for _ in range(120):
        reached += [e.seq for e in sim.step(100) if isinstance(e, ItemReached)]
    assert reached == [1, 2], f"want items 1, 2 reached in order got {reached} at t={sim.t:.0f}"
    assert sim.mission.is_complete


def test_set_home_moves_home_not_the_origin(sim):
    g = geo_of(_point(100.0, -50.0), origin=sim.origin)
    assert sim.set_home(g.lat_deg, g.lon_deg).ok
    assert sim.home_ned() == pytest.approx((100.0, -50.0), abs=1e-6)
    assert sim.origin == DEFAULT_HOME
    assert any(isinstance(e, HomeMoved) for e in sim.take_events())
    far = geo_of(_point(60_000.0, 0.0), origin=sim.origin)
    assert not sim.set_home(far.lat_deg, far.lon_deg).ok


def _point(north: float, east: float):
    from autopilot.guidance import Point

    return Point(north=north, east=east)


# ---------------------------------------------------------------- headless == UDP process
#: (time s, MAVLink script entry, the same command as a core call). Values are exactly
#: representable in float32, as they travel on the wire.
COMMANDS: list[tuple[float, dict[str, object], Callable[[Simulation], object]]] = [
    (0.5, {"type": "COMMAND_LONG", "command": 400, "param1": 1}, lambda s: s.arm()),
    (0.7, {"type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4},
     lambda s: s.set_mode(4)),
    (1.0, {"type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": -1, "param3": 25},
     lambda s: s.set_rpm(1500.0)),
    (1.2, {"type": "SET_POSITION_TARGET_GLOBAL_INT", "coordinate_frame": 6, "type_mask": 0x0DFB,
           "alt": -6.0}, lambda s: s.set_depth(6.0)),
    (2.0, {"type": "COMMAND_LONG", "command": 115, "param1": 90}, lambda s: s.set_heading(
        math.radians(90.0))),
    (12.0, {"type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": 1.25},
     lambda s: s.set_speed(1.25)),
    (16.0, {"type": "SET_POSITION_TARGET_LOCAL_NED", "coordinate_frame": 1, "type_mask": 0x05FF,
            "yaw_rate": 0.0625}, lambda s: s.set_yaw_rate(0.0625)),
]  # fmt: skip
RUN_S = 25.0


@pytest.mark.integration
def test_headless_core_and_udp_process_record_bit_identical_trajectories(tmp_path):
    script = tmp_path / "commands.json"
    script.write_text(json.dumps([{"t": t, **entry} for t, entry, _ in COMMANDS]))
    process_rrd, headless_rrd = tmp_path / "process.rrd", tmp_path / "headless.rrd"
    subprocess.run(
        [sys.executable, "-m", "sitl", "--no-params", "--speedup", "max", "--duration", str(RUN_S),
         "--script", str(script), "--record", str(process_rrd), "--out", "udpin:127.0.0.1:0"],
        cwd=REPO, check=True, capture_output=True, timeout=300,
    )  # fmt: skip
    sim = simulation(recorder=Recorder.open(headless_rrd, metadata={}))
    due = {round(t / DT_S): call for t, _, call in COMMANDS}
    for k in range(round(RUN_S / DT_S)):
        if k in due:
            due[k](sim)
        sim.step()
    sim.close()
    for entity in SERIES:
        t_p, v_p = read_scalars(process_rrd, entity)
        t_h, v_h = read_scalars(headless_rrd, entity)
        rows = round(RUN_S / DT_S) + 1  # t = 0, then one row after each step
        assert len(t_p) == len(t_h) == rows, f"{entity}: want {rows} rows got {len(t_p)} {len(t_h)}"
        assert np.array_equal(t_p, t_h), f"{entity}: sample times differ"
        same = (v_p == v_h) | (np.isnan(v_p) & np.isnan(v_h))
        if not same.all():
            i = int(np.argwhere(~same.all(axis=1))[0, 0])
            pytest.fail(f"{entity}: want bit-identical got {v_h[i]} vs {v_p[i]} at t={t_p[i]:.2f}")
    depth = read_scalars(process_rrd, "/control/depth_m")[1][-1, -1]
    assert depth > 3.0, f"want the run to dive got depth {depth:.2f} m at t={RUN_S:g}"


def test_targets_show_a_setpoint_before_the_next_step(sim):
    """A requested echo between steps (lock-step, paused) confirms what was just accepted."""
    sim.arm()
    sim.set_mode("GUIDED")
    sim.step()
    assert sim.set_depth(7.5) == []
    assert sim.targets().depth == 7.5, "want the accepted depth before any step"
    assert sim.setpoint.depth != 7.5, "the last step used the old setpoint"
    sim.step()
    assert sim.setpoint.depth == 7.5


def test_the_autopilot_inverts_its_own_model_not_the_truth():
    """A model-error study: the plant is dispersed, the autopilot keeps the nominal model."""
    import autopilot as ap
    from sitl.core import SimConfig
    from sitl.plant import VehicleModel, load_params, load_vehicle

    nominal = load_vehicle()
    p = load_params()
    heavy = VehicleModel(p.replace(hydro={k: v * 1.2 for k, v in p.hydro.items()}))
    runs = {}
    for name, truth in (("exact", nominal), ("dispersed", heavy)):
        sim = Simulation(SimConfig(home=DEFAULT_HOME), model=truth, gains=ap.load_gains(),
                         inversion_model=nominal)  # fmt: skip
        assert sim.inversion_model is nominal
        sim.arm()
        sim.set_mode("GUIDED")
        sim.set_rpm(1500.0)
        sim.set_depth(5.0)
        sim.step(round(60.0 / DT_S))
        runs[name] = float(sim.state[I_Z])
    assert runs["exact"] != runs["dispersed"], "want the dispersed plant to fly differently"
    for name, depth in runs.items():
        assert abs(depth - 5.0) <= DEPTH_TOL_M, f"{name}: want 5 (± {DEPTH_TOL_M}) got {depth:.3f}"


def test_set_actuators_drive_the_plant_and_survive_the_pilot_hand_over():
    """Direct fin and rpm commands in MANUAL hold over the 10 Hz pilot check after arming."""
    sim = simulation(initial_state=_under_way(depth_m=10.0))
    sim.arm()  # arming hands the pilot's (neutral) channels over again at the next check
    out = sim.set_actuators(0.1, -0.05, 1500.0)
    assert out.ok, out.text
    sim.step(300)  # 3 s: past several pilot checks
    cmd = sim.command
    assert (cmd.delta_s, cmd.delta_r, cmd.n) == (0.1, -0.05, 1500.0), f"got {cmd} at t={sim.t}"
    assert sim.state[I_Z] > 10.0 + DIVE_MIN_M, (
        f"want a dive (+delta_s) beyond {10.0 + DIVE_MIN_M} m got {sim.state[I_Z]:.3f} m"
    )
    sim.set_mode("GUIDED")
    assert not sim.set_actuators(0.0, 0.0, 0.0).ok


DIVE_MIN_M = 0.2  # a 0.1 rad stern plane for 3 s at 1.5 m/s dives this much (it floats up without)


def _under_way(*, depth_m: float) -> np.ndarray:
    from sitl.plant import load_vehicle

    return load_vehicle().initial_state(depth_m=depth_m, u_m_s=1.5, heading_rad=0.3)


def test_initial_state_starts_the_run_there_and_bad_states_are_refused():
    s0 = _under_way(depth_m=7.0)
    sim = simulation(initial_state=s0)
    assert np.array_equal(sim.state, s0), f"want {s0} got {sim.state}"
    assert np.array_equal(sim.measurement, s0), "the perfect measurement starts there too"
    wet = simulation(initial_state=s0, environment="coastal_survey", seed=3)
    nav = wet.estimate()
    assert abs(nav.depth - 7.0) < NAV_START_TOL_M, f"want depth 7 m got {nav.depth} at t=0"
    bad = s0.copy()
    bad[I_THETA] = math.radians(85.0)  # beyond the pitch guard
    with pytest.raises(ValueError, match="pitch"):
        simulation(initial_state=bad)
    with pytest.raises(ValueError, match="15 finite"):
        simulation(initial_state=s0[:12])


NAV_START_TOL_M = 0.5  # the depth sensor's bias and noise (0.10 + 3 x 0.03 m)


GOAL_TOL_M = 1e-9


def _guided_at(sim, *, north, east, heading_deg):
    """Armed GUIDED with the vehicle placed at a position and heading (its estimate too)."""
    sim.s = sim.s.copy()
    sim.s[I_X], sim.s[I_Y], sim.s[I_PSI] = north, east, math.radians(heading_deg)
    assert sim.arm().ok
    assert sim.set_mode("GUIDED").ok


@pytest.mark.parametrize(("frame", "goal", "want"), [
    ("ned", (40.0, -10.0), (40.0, -10.0)),
    ("offset", (40.0, -10.0), (140.0, 40.0)),
    ("body", (40.0, -10.0), (110.0, 90.0)),  # heading 90 deg: forward is east, right south
])  # fmt: skip
def test_a_goal_setpoint_starts_a_goto_to_the_point_in_its_frame(sim, frame, goal, want):
    _guided_at(sim, north=100.0, east=50.0, heading_deg=90.0)
    notes = sim.apply_setpoint(SetpointInput(source="test", goal=goal, goal_frame=frame,
                                             depth=4.0))  # fmt: skip
    assert notes == []
    target = sim.guided.target
    assert target is not None, f"want a goto for a {frame} goal"
    got = (target.position.north, target.position.east)
    assert got == pytest.approx(want, abs=GOAL_TOL_M), f"{frame}: want {want} got {got}"
    assert target.depth == 4.0
    ref = sim.auto_reference()
    assert ref is not None, "want the goal as the reference"
    assert ref.target == target.position


def test_a_goal_without_depth_keeps_the_depth_target_and_yaw_is_not_used(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    assert sim.set_depth(6.0) == []
    notes = sim.apply_setpoint(SetpointInput(source="test", goal=(30.0, 0.0), heading=1.0))
    assert notes == [], "want a position's yaw unused without a word, as ArduSub"
    target = sim.guided.target
    assert target is not None
    assert target.depth == 6.0, f"want the 6 m target kept got {target.depth}"
    assert sim.guided.is_active, "want the goal's yaw not to end its own goto"


def test_the_same_goal_again_leaves_the_goto_flying(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    goal = SetpointInput(source="test", goal=(60.0, 0.0), depth=3.0)
    sim.apply_setpoint(goal)
    sim.step(round(20.0 / DT_S))
    progress = sim.guided._state
    sim.apply_setpoint(goal)  # a client streaming its setpoint
    assert sim.guided._state is progress, "want the goto not restarted by the same goal"
    sim.apply_setpoint(SetpointInput(source="test", goal=(60.0, 5.0), depth=3.0))
    assert sim.guided._state is not progress, "want a new goal to start a new goto"


def test_a_goal_outside_guided_is_noted_and_the_rest_applies(sim):
    assert sim.arm().ok
    assert sim.set_mode("ALT_HOLD").ok
    notes = sim.apply_setpoint(SetpointInput(source="test", goal=(30.0, 0.0), depth=5.0))
    assert notes == ["test: position ignored in ALT_HOLD (GUIDED only)"]
    assert not sim.guided.is_active
    assert sim.targets().depth == 5.0, "want the depth applied in ALT_HOLD"


def test_a_goal_the_goto_refuses_says_why(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    notes = sim.apply_setpoint(SetpointInput(source="test", goal=(9e4, 0.0), depth=5.0))
    assert notes == ["test: Goto refused: more than 50 km away"], notes
    assert not sim.guided.is_active


def test_held_depth_keeps_a_surface_target(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    sim.s = sim.s.copy()
    sim.s[I_Z] = 3.0
    assert sim.set_depth(0.0) == []
    assert sim.held_depth() == 0.0, "want the 0 m target kept, not the depth now"


def _velocity(vn, ve, **kw):
    return SetpointInput(source="test", velocity=(vn, ve), **kw)


def test_a_velocity_is_a_course_and_speed_and_ends_a_goto(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    assert sim.goto(GotoTarget(position=Point(north=50.0, east=0.0), depth=2.0)).ok
    notes = sim.apply_setpoint(_velocity(0.0, 1.2, heading=0.3))
    assert notes == ["test: yaw ignored (the velocity steers)"], "want a yaw off course noted"
    t = sim.targets()
    assert t.heading == pytest.approx(math.pi / 2), f"want east (90 deg) got {t.heading} rad"
    assert t.speed == pytest.approx(1.2)
    assert not sim.guided.is_active, "want the velocity to end the goto"


def test_a_velocity_not_renewed_stops_the_propeller_after_its_timeout(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    for _ in range(10):  # renewed every simulated second: it holds
        sim.apply_setpoint(_velocity(1.0, 0.0))
        sim.step(100)
    assert sim.targets().speed == pytest.approx(1.0), f"want 1 m/s held at t={sim.t:.1f} s"
    sim.apply_setpoint(_velocity(1.0, 0.0))  # the last one
    events = sim.step(round((VELOCITY_TIMEOUT_S - 0.1) / DT_S))
    assert sim.targets().speed == pytest.approx(1.0), f"want 1 m/s still at t={sim.t:.1f} s"
    events = sim.step(20)
    texts = [e.text for e in events if isinstance(e, Notice)]
    assert "Velocity setpoint timed out (3 s): propeller stopped" in texts, texts
    assert sim.targets().speed is None
    assert sim.rpm_command == 0.0, f"want the propeller stopped got {sim.rpm_command} rpm"


def test_a_speed_command_after_a_velocity_is_not_timed_out(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    sim.apply_setpoint(_velocity(1.0, 0.0))
    assert sim.set_speed(1.0).ok
    sim.step(round(2 * VELOCITY_TIMEOUT_S / DT_S))
    assert sim.targets().speed == pytest.approx(1.0), f"want 1 m/s kept at t={sim.t:.1f} s"


def test_a_velocity_is_limited_and_zero_stops(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    limit = sim.logic.limits.speed_max
    notes = sim.apply_setpoint(_velocity(10.0, 0.0))
    assert notes == [f"test: speed 10.00 m/s limited to {limit:.2f}"]
    assert sim.targets().speed == pytest.approx(limit)
    assert sim.apply_setpoint(_velocity(0.0, 0.0, depth=4.0)) == []
    assert sim.targets().speed is None
    assert sim.rpm_command == 0.0
    assert sim.targets().depth == 4.0, "want the depth of a stopping velocity applied"


def test_a_velocity_outside_guided_is_noted(sim):
    assert sim.arm().ok
    assert sim.set_mode("ALT_HOLD").ok
    notes = sim.apply_setpoint(_velocity(1.0, 0.0, depth=5.0))
    assert notes == ["test: velocity ignored in ALT_HOLD (GUIDED only)"]
    assert sim.targets().depth == 5.0


def test_a_velocity_yaw_on_its_course_is_not_noted(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    assert sim.apply_setpoint(_velocity(0.0, 1.2, heading=math.radians(95.0))) == []
    assert sim.apply_setpoint(_velocity(-1.0, 0.0, heading=math.radians(-178.0))) == []
    assert abs(sim.targets().heading) == pytest.approx(math.pi), "want the course, not the yaw"


def test_a_depth_setpoint_during_a_velocity_keeps_its_timeout(sim):
    _guided_at(sim, north=0.0, east=0.0, heading_deg=0.0)
    sim.apply_setpoint(_velocity(1.0, 0.0))
    assert sim.set_depth(3.0) == []
    sim.step(round((VELOCITY_TIMEOUT_S + 0.2) / DT_S))
    assert sim.targets().speed is None, f"want the velocity timed out at t={sim.t:.1f} s"
    assert sim.targets().depth == 3.0
