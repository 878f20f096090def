"""The AUTO executor on a kinematic vehicle: order of items, reached events, do-commands."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from autopilot.angles import ssa
from autopilot.guidance import Point, los_heading
from autopilot.mission_executor import (
    ChangeHeading,
    ChangeSpeed,
    Condition,
    Delay,
    ExecutorParams,
    GuidedEnable,
    GuidedLimits,
    Home,
    Jump,
    Loiter,
    NavInput,
    Reached,
    ReturnHome,
    SetHome,
    Surface,
    Waypoint,
    command_type,
    guided_limit_reached,
    guided_limits_text,
    nav_from_state,
    set_current,
    start,
    step,
)

DT_S = 0.1
R_MAX_RAD_S = math.radians(10.0)
DEPTH_RATE_M_S = 0.3
PARAMS = ExecutorParams()
SETTLED_XTRACK_M = 1.0
SETTLE_S = 25.0  # after a waypoint switch the turn is over by then
SPEED_TOL_M_S = 1e-9


def p(n: float, e: float) -> Point:
    return Point(north=n, east=e)


SURVEY = (
    Home(position=p(0, 0)),
    ChangeSpeed(speed_m_s=1.5),
    Waypoint(position=p(60, 0), depth=10.0),
    Waypoint(position=p(160, 0), depth=10.0, acceptance_m=5.0),
    Waypoint(position=p(160, 60), depth=15.0),
    Waypoint(position=p(60, 60), depth=15.0),
    Waypoint(position=p(60, 120), depth=20.0),
    Surface(),
)


@dataclass
class Kinematic:
    """Unicycle with heading-rate and depth-rate limits; speed follows its reference."""

    nav: NavInput
    speed: float = 0.0

    def advance(self, ref) -> None:
        n = self.nav
        r = max(-R_MAX_RAD_S, min(R_MAX_RAD_S, ssa(ref.heading - n.heading)))
        dz = max(-DEPTH_RATE_M_S, min(DEPTH_RATE_M_S, 0.5 * (ref.depth - n.depth)))
        psi = ssa(n.heading + r * DT_S)
        self.speed = ref.speed
        self.nav = NavInput(
            north=n.north + ref.speed * math.cos(psi) * DT_S,
            east=n.east + ref.speed * math.sin(psi) * DT_S,
            depth=n.depth + dz * DT_S, heading=psi,
        )  # fmt: skip


def run(items, *, t_end_s: float, nav: NavInput | None = None, steer=None):
    """Fly ``items`` on the kinematic vehicle; while the executor hands over (``is_external``)
    ``steer(t, ref)`` gives the references instead (an external controller)."""
    veh = Kinematic(nav or NavInput(north=0.0, east=0.0, depth=0.0, heading=0.0))
    state = start(items, nav=veh.nav, params=PARAMS)
    log = []
    for k in range(round(t_end_s / DT_S)):
        t = k * DT_S
        out = step(state, items=items, nav=veh.nav, t_s=t, params=PARAMS)
        log.append((t, veh.nav, out))
        state = out.state
        ref = out.reference
        veh.advance(steer(t, ref) if ref.is_external and steer is not None else ref)
        if state.is_complete and veh.speed == 0.0:
            break
    return log


def test_survey_items_reached_in_order_and_surfaces():
    log = run(SURVEY, t_end_s=400.0)
    events = [(t, nav, r) for t, nav, out in log for r in out.reached]
    assert [r.seq for _, _, r in events] == [1, 2, 3, 4, 5, 6, 7], "the speed item (1) too"
    assert events[0][0] == 0.0, "want the do-item reached as the mission starts"
    for t, nav, r in events[1:-1]:
        wp = SURVEY[r.seq]
        d = math.hypot(nav.north - wp.position.north, nav.east - wp.position.east)
        assert not r.is_missed, f"wp {r.seq} missed by {r.miss_m} m at t={t}"
        assert d <= PARAMS.default_acceptance_m, f"wp {r.seq}: want <= 5 m got {d} at t={t}"
    t_end, nav_end, out_end = log[-1]
    assert out_end.state.is_complete
    assert nav_end.depth <= PARAMS.surface_depth_m
    assert out_end.reference.speed == 0.0, f"want stopped at the surface at t={t_end}"


def test_survey_cross_track_settles_after_each_turn():
    log = run(SURVEY, t_end_s=400.0)
    switches = {}
    for t, _, out in log:
        for r in out.reached:
            switches[r.seq] = t
    for seq in (3, 4, 5, 6):  # legs that start at a waypoint
        prev, wp = SURVEY[seq - 1], SURVEY[seq]
        t0, t1 = switches[seq - 1] + SETTLE_S, switches[seq]
        worst = max(
            abs(los_heading(prev.position, wp.position, nav.position, lookahead_m=6.0).cross_track)
            for t, nav, _ in log if t0 <= t <= t1
        )  # fmt: skip
        assert worst <= SETTLED_XTRACK_M, f"leg to {seq}: want <= 1 m got {worst:.2f} m"


def test_reference_reports_target_distance_and_depth():
    log = run(SURVEY, t_end_s=5.0)
    _, nav, out = log[-1]
    ref = out.reference
    assert out.state.current == 2
    assert ref.target == p(60, 0)
    assert ref.depth == 10.0
    assert ref.wp_dist == pytest.approx(math.hypot(60 - nav.north, nav.east), abs=1e-9)
    assert ref.speed == pytest.approx(1.5, abs=SPEED_TOL_M_S)


def test_change_speed_set_keep_and_reset():
    items = (Home(position=p(0, 0)), ChangeSpeed(speed_m_s=2.0), ChangeSpeed(speed_m_s=None),
             Waypoint(position=p(100, 0), depth=5.0))  # fmt: skip
    nav = NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0)
    out = step(start(items, nav=nav, params=PARAMS), items=items, nav=nav, t_s=0.0, params=PARAMS)
    assert out.state.current == 3
    assert out.reference.speed == 2.0
    items = (*items[:2], ChangeSpeed(speed_m_s=None, is_reset=True), items[3])
    out = step(start(items, nav=nav, params=PARAMS), items=items, nav=nav, t_s=0.0, params=PARAMS)
    assert out.reference.speed == PARAMS.cruise_speed_m_s


def test_condition_yaw_turns_then_continues():
    items = (Home(position=p(0, 0)), ChangeHeading(heading=math.pi / 2, is_relative=True),
             Waypoint(position=p(0, 200), depth=5.0))  # fmt: skip
    log = run(items, t_end_s=20.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    first = log[0][2].reference
    assert first.heading == pytest.approx(math.pi / 2)
    assert first.depth == pytest.approx(5.0)
    t_done = next(t for t, _, out in log if out.state.current == 2)
    want = math.radians(85.0) / R_MAX_RAD_S  # turn to within the 5 deg tolerance
    assert t_done == pytest.approx(want, abs=0.5), f"want {want:.1f} s got {t_done} s"


def test_loiter_reached_at_capture_then_completes_after_turns():
    radius, turns = 20.0, 1.0
    items = (Home(position=p(0, 0)), Loiter(center=p(100, 0), depth=8.0, radius_m=radius,
                                            turns=turns), Surface())  # fmt: skip
    log = run(items, t_end_s=300.0)
    t_cap = next(t for t, _, out in log if any(r.seq == 1 for r in out.reached))
    t_done = next(t for t, _, out in log if out.state.current == 2)
    want = 2 * math.pi * radius * turns / 1.5
    assert t_done - t_cap == pytest.approx(want, rel=0.1), f"want {want:.0f} s on the circle"
    on_circle = [abs(math.hypot(nav.north - 100, nav.east) - radius)
                 for t, nav, _ in log if t_cap + 10 <= t <= t_done]  # fmt: skip
    assert max(on_circle) < 1.0


def test_loiter_time():
    items = (Home(position=p(0, 0)), Loiter(center=p(50, 0), depth=8.0, duration_s=30.0))
    log = run(items, t_end_s=200.0)
    t_cap = next(t for t, _, out in log if out.reached)
    t_done = next(t for t, _, out in log if out.state.is_complete)
    assert t_done - t_cap == pytest.approx(30.0, abs=DT_S + 1e-9)


def test_missed_waypoint_is_passed_not_chased():
    items = (Home(position=p(0, 0)), Waypoint(position=p(30, 0), depth=2.0, acceptance_m=1.0),
             Waypoint(position=p(200, 0), depth=2.0))  # fmt: skip
    state = start(items, nav=NavInput(north=0.0, east=0.0, depth=2.0, heading=0.0), params=PARAMS)
    # 1 m past the perpendicular plane and 3 m to the side: outside the 1 m acceptance radius
    nav = NavInput(north=31.0, east=3.0, depth=2.0, heading=0.0)
    out = step(state, items=items, nav=nav, t_s=0.0, params=PARAMS)
    (hit,) = out.reached
    assert hit.seq == 1
    assert hit.is_missed
    assert hit.miss_m == pytest.approx(math.hypot(1.0, 3.0))
    assert out.state.current == 2
    assert out.reference.target == p(200, 0)
    assert out.state.leg_start == p(30, 0), "want the next leg to start at the waypoint"


def test_set_current_restarts_leg_from_vehicle_and_home_only_mission_is_complete():
    nav = NavInput(north=10.0, east=10.0, depth=3.0, heading=0.0)
    state = set_current(start(SURVEY, nav=nav, params=PARAMS), 5, items=SURVEY, nav=nav)
    assert state.current == 5
    assert state.leg_start == p(10, 10)
    assert set_current(state, 0, items=SURVEY, nav=nav).current == 1
    only_home = (Home(position=p(0, 0)),)
    out = step(start(only_home, nav=nav, params=PARAMS), items=only_home, nav=nav, t_s=0.0,
               params=PARAMS)  # fmt: skip
    assert out.state.is_complete
    assert out.reference.depth == 0.0


def test_nav_from_state_takes_position_depth_heading():
    s = [0.0] * 15
    s[6], s[7], s[8], s[11] = 1.0, 2.0, 3.0, 0.5
    assert nav_from_state(s) == NavInput(north=1.0, east=2.0, depth=3.0, heading=0.5)


def reached_seqs(log) -> list[int]:
    return [r.seq for _, _, out in log for r in out.reached]


def test_loiter_unlimited_never_ends():
    items = (Home(position=p(0, 0)), Loiter(center=p(60, 0), depth=5.0, radius_m=15.0),
             Surface())  # fmt: skip
    log = run(items, t_end_s=400.0)
    assert reached_seqs(log) == [1], "reached once, at the circle"
    t_cap = next(t for t, _, out in log if out.reached)
    assert all(out.state.current == 1 for t, _, out in log if t >= t_cap)
    radial = [abs(math.hypot(nav.north - 60, nav.east) - 15.0) for t, nav, _ in log
              if t >= t_cap + 10]  # fmt: skip
    assert max(radial) < 1.0, f"want on the circle +- 1 m got {max(radial):.2f} m"
    assert log[-1][0] == pytest.approx(400.0 - DT_S), "want it still circling at the end"


def test_return_home_goes_to_home_where_it_is_submerged_then_surfaces():
    items = (Home(position=p(20, 40)), Waypoint(position=p(80, 0), depth=6.0), ReturnHome())
    log = run(items, t_end_s=400.0)
    assert reached_seqs(log) == [1, 2]
    t_home, nav = next((t, nav) for t, nav, out in log if any(r.seq == 2 for r in out.reached))
    d = math.hypot(nav.north - 20, nav.east - 40)
    assert d <= PARAMS.default_acceptance_m, f"want home within 5 m got {d:.1f} m at t={t_home}"
    leg = [out.reference for _, _, out in log if out.state.current == 2]
    assert {(r.target, r.depth) for r in leg} == {(p(20, 40), 6.0)}, "want the depth held"
    t_end, nav_end, out_end = log[-1]
    assert out_end.state.is_complete
    assert nav_end.depth <= PARAMS.surface_depth_m, f"want surfaced at t={t_end}"


def test_delay_circles_where_it_began_for_its_time():
    items = (Home(position=p(0, 0)), Waypoint(position=p(60, 0), depth=5.0), Delay(seconds=40.0),
             Waypoint(position=p(60, 200), depth=5.0))  # fmt: skip
    log = run(items, t_end_s=300.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    t1, at = next((t, nav) for t, nav, out in log if any(r.seq == 1 for r in out.reached))
    notes = [(t, n) for t, _, out in log for n in out.notes if not n.startswith("Mission: ")]
    assert notes == [(t1, "Delaying 40 s")], "want one note when the delay begins"
    begun = next(out.notes for t, _, out in log if t == t1)
    assert begun == ("Mission: 2 Delay", "Delaying 40 s"), "want it said after its start"
    t2 = next(t for t, _, out in log if any(r.seq == 2 for r in out.reached))
    assert t2 - t1 == pytest.approx(40.0 + DT_S, abs=1e-6), "want done the tick after 40 s"
    centre = log[next(i for i, (t, _, _) in enumerate(log) if t == t1)][2].state.delay_center
    want = p(at.north, at.east + PARAMS.default_loiter_radius_m)  # heading north: to starboard
    assert (centre.north, centre.east) == pytest.approx((want.north, want.east), abs=0.5)
    during = [nav for t, nav, _ in log if t1 <= t < t2]
    worst = max(abs(math.hypot(n.north - centre.north, n.east - centre.east) - 15.0)
                for n in during)  # fmt: skip
    assert worst < 2.0, f"want on the delay's circle +- 2 m got {worst:.2f} m"
    assert all(abs(n.depth - 5.0) < 1e-6 for n in during), "want the depth held"
    assert reached_seqs(log)[:3] == [1, 2, 3]


def test_condition_delay_holds_the_next_do_items_not_the_vehicle():
    items = (Home(position=p(0, 0)), Waypoint(position=p(50, 0), depth=5.0),
             Condition(seconds=10.0), ChangeSpeed(speed_m_s=1.0),
             Waypoint(position=p(400, 0), depth=5.0))  # fmt: skip
    log = run(items, t_end_s=120.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    t1 = next(t for t, _, out in log if any(r.seq == 1 for r in out.reached))
    after = [(t, out) for t, _, out in log if t >= t1]
    assert {out.state.current for _, out in after} == {4}, "want the next waypoint flown at once"
    slow = next(t for t, out in after if out.reference.speed == 1.0)
    assert slow - t1 == pytest.approx(10.0 + DT_S, abs=1e-6), f"want 10 s after t={t1} got {slow}"
    assert all(out.reference.speed == 1.5 for t, out in after if t < slow)
    assert all(out.reference.target == p(400, 0) for _, out in after)


def test_condition_items_are_skipped_when_their_nav_item_ends_first():
    items = (
        Home(position=p(0, 0)),
        Condition(seconds=1000.0),
        ChangeSpeed(speed_m_s=1.0),
        Waypoint(position=p(40, 0), depth=5.0),
        Waypoint(position=p(200, 0), depth=5.0),
    )
    log = run(items, t_end_s=80.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    assert 3 in reached_seqs(log)
    assert all(out.reference.speed == 1.5 for _, _, out in log), "want the speed never changed"
    assert all(out.state.gate is None for _, _, out in log if out.state.current == 4)


def test_condition_distance_opens_near_the_target():
    items = (Home(position=p(0, 0)), Condition(distance_m=30.0), ChangeSpeed(speed_m_s=1.0),
             Waypoint(position=p(150, 0), depth=5.0))  # fmt: skip
    log = run(items, t_end_s=120.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    first_slow = next(i for i, (_, _, out) in enumerate(log) if out.reference.speed == 1.0)
    _, _, out = log[first_slow]
    _, _, before = log[first_slow - 1]
    assert out.reference.wp_dist < 30.0 <= before.reference.wp_dist, (
        f"want the speed changed at the first wp_dist < 30 m, got {out.reference.wp_dist:.2f} m"
    )


def test_conditions_met_at_once_run_their_items_in_one_step():
    conds = [item for _ in range(4) for item in (Condition(distance_m=1000.0),
                                                   ChangeSpeed(speed_m_s=1.0))]  # fmt: skip
    items = (Home(position=p(0, 0)), *conds, ChangeSpeed(speed_m_s=1.2),
             Waypoint(position=p(100, 0), depth=5.0))  # fmt: skip
    nav = NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0)
    out = step(start(items, nav=nav, params=PARAMS), items=items, nav=nav, t_s=0.0, params=PARAMS)
    assert out.state.current == len(items) - 1
    assert out.reference.speed == 1.2, "want every waiting item run, in order"
    assert out.state.gate is None


def test_jump_repeats_then_goes_on_and_counts_restart_with_the_mission():
    items = (
        Home(position=p(0, 0)),
        Waypoint(position=p(50, 0), depth=5.0),
        Waypoint(position=p(50, 50), depth=5.0),
        Jump(target=1, repeat=2),
        Surface(),
    )
    log = run(items, t_end_s=900.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    assert reached_seqs(log) == [1, 2, 1, 2, 1, 2, 4]
    assert log[-1][2].state.jumps == ((3, 2),)
    again = start(items, nav=log[-1][1], params=PARAMS)
    assert again.jumps == (), "want the counts afresh when the mission starts again"


def test_jump_for_ever_and_a_loop_with_nothing_to_fly():
    items = (
        Home(position=p(0, 0)),
        Waypoint(position=p(50, 0), depth=5.0),
        Waypoint(position=p(50, 50), depth=5.0),
        Jump(target=1, repeat=-1),
    )
    log = run(items, t_end_s=900.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    seqs = reached_seqs(log)
    assert len(seqs) >= 8, f"want the square flown over and over, got {seqs}"
    assert seqs == [1, 2] * (len(seqs) // 2) + [1] * (len(seqs) % 2)
    assert not log[-1][2].state.is_complete
    idle = (Home(position=p(0, 0)), ChangeSpeed(speed_m_s=1.0), Jump(target=1, repeat=-1))
    nav = NavInput(north=5.0, east=0.0, depth=3.0, heading=0.5)
    out = step(start(idle, nav=nav, params=PARAMS), items=idle, nav=nav, t_s=0.0, params=PARAMS)
    assert not out.state.is_complete
    ref = out.reference
    assert (ref.heading, ref.depth, ref.speed) == (0.5, 3.0, 1.0), "want depth and heading held"


def test_any_mission_steps_without_raising_and_stays_in_range():
    """Seeded random missions of every item kind (jumps back over conditions included)."""
    import numpy as np

    rng = np.random.default_rng(np.random.SeedSequence(20261224))

    def item(n: int):
        kind = rng.integers(9)
        where = p(*rng.uniform(-80, 80, 2))
        if kind == 0:
            return Waypoint(position=where, depth=float(rng.uniform(0, 20)))
        if kind == 1:
            return Loiter(center=where, depth=5.0, turns=float(rng.uniform(0.1, 2)))
        if kind == 2:
            return Condition(seconds=float(rng.uniform(0, 5)))
        if kind == 3:
            return Condition(distance_m=float(rng.uniform(0, 300)))
        if kind == 4:
            return Jump(target=int(rng.integers(1, n)), repeat=int(rng.integers(-1, 3)))
        if kind == 5:
            return Delay(seconds=float(rng.uniform(0, 3)))
        if kind == 6:
            return ChangeSpeed(speed_m_s=float(rng.uniform(0.5, 2)))
        if kind == 7:
            return SetHome()
        return ReturnHome()

    for _ in range(150):
        n = int(rng.integers(2, 12))
        items = (Home(position=p(0, 0)), *(item(n) for _ in range(n - 1)))
        items = tuple(i if not isinstance(i, Jump) or i.target != k else Surface()
                      for k, i in enumerate(items))  # fmt: skip
        nav = NavInput(north=0.0, east=0.0, depth=3.0, heading=0.0)
        state = start(items, nav=nav, params=PARAMS)
        for k in range(60):
            nav = NavInput(north=float(rng.uniform(-80, 80)), east=float(rng.uniform(-80, 80)),
                           depth=3.0, heading=float(rng.uniform(-3, 3)))  # fmt: skip
            out = step(state, items=items, nav=nav, t_s=k * 0.5, params=PARAMS)
            state = out.state
            assert 1 <= state.current <= len(items), f"{items}: current {state.current}"
            assert math.isfinite(out.reference.heading)


def test_set_home_gives_the_new_home():
    nav = NavInput(north=7.0, east=-3.0, depth=4.0, heading=0.0)
    for item, want in ((SetHome(), p(7.0, -3.0)), (SetHome(location=p(100, 20)), p(100, 20))):
        items = (Home(position=p(0, 0)), item, Waypoint(position=p(200, 0), depth=5.0))
        out = step(start(items, nav=nav, params=PARAMS), items=items, nav=nav, t_s=0.0,
                   params=PARAMS)  # fmt: skip
        assert out.home == want
        assert out.state.current == 2
    items = (Home(position=p(0, 0)), Waypoint(position=p(200, 0), depth=5.0))
    out = step(start(items, nav=nav, params=PARAMS), items=items, nav=nav, t_s=0.0, params=PARAMS)
    assert out.home is None


# ----- closed loop: plant + NDI autopilot + executor flying ground/data/survey.waypoints -------

PHYSICS_DT_S = 0.01  # plant and autopilot at 100 Hz
GUIDANCE_EVERY = 10  # executor at 10 Hz
TURN_SETTLE_S = 20.0  # cross-track and depth are checked this long after each switch
DEPTH_TOL_M = 0.5
CLOSED_LOOP_T_MAX_S = 450.0


@pytest.fixture(scope="module")
def survey_flight():
    from pathlib import Path

    from pymavlink import mavwp

    from autopilot import PitchMode, Setpoint, SpeedMode, YawMode, initial_state, load_gains
    from autopilot import step as ap_step
    from sitl.geo import Home as GeoHome
    from sitl.mavlink.mission_items import WireItem, to_mission
    from sitl.plant import load_vehicle

    path = Path(__file__).resolve().parents[2] / "ground" / "data" / "survey.waypoints"
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    wires = [WireItem.from_message(loader.wp(i)) for i in range(loader.count())]
    home = GeoHome(lat_deg=wires[0].x * 1e-7, lon_deg=wires[0].y * 1e-7)
    items = (Home(position=Point(north=0.0, east=0.0)), *to_mission(wires, home=home, origin=home))
    model, gains = load_vehicle(), load_gains()
    s = model.initial_state(depth_m=None, heading_rad=0.0, u_m_s=0.0)
    ap, ex = initial_state(s), start(items, nav=nav_from_state(s), params=PARAMS)
    log, events, ref = [], [], None
    for k in range(round(CLOSED_LOOP_T_MAX_S / PHYSICS_DT_S)):
        t = k * PHYSICS_DT_S
        if k % GUIDANCE_EVERY == 0:
            nav = nav_from_state(s)
            out = step(ex, items=items, nav=nav, t_s=t, params=PARAMS)
            ex, ref = out.state, out.reference
            events += [(t, nav, r) for r in out.reached]
            log.append((t, nav, ex.current))
            if ex.is_complete and nav.depth <= PARAMS.surface_depth_m:
                break
        sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING,
                      speed_mode=SpeedMode.SPEED, depth=ref.depth, heading=ref.heading,
                      speed=ref.speed)  # fmt: skip
        cmd, ap = ap_step(ap, measurement=s, setpoint=sp, gains=gains, model=model,
                          dt=PHYSICS_DT_S)  # fmt: skip
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), PHYSICS_DT_S)
    return items, log, events, ex


def test_closed_loop_survey_reaches_every_waypoint_in_order(survey_flight):
    items, _, events, ex = survey_flight
    assert [r.seq for _, _, r in events] == list(range(1, len(items))), "every item, in order"
    for _t, nav, r in events:
        it = items[r.seq]
        if isinstance(it, Waypoint):
            d = math.hypot(nav.north - it.position.north, nav.east - it.position.east)
            radius = it.acceptance_m or PARAMS.default_acceptance_m
            assert not r.is_missed, f"wp {r.seq} missed by {r.miss_m:.2f} m"
            assert d <= radius, f"wp {r.seq}: want <= {radius} m got {d:.2f}"
    t_end, nav_end, _ = events[-1]
    assert ex.is_complete, f"want mission complete at t={t_end}"
    assert nav_end.depth <= PARAMS.surface_depth_m, f"want surfaced got {nav_end.depth} m"


def test_closed_loop_survey_cross_track_and_depth_on_legs(survey_flight):
    items, log, events, _ = survey_flight
    t_reached = {r.seq: t for t, _, r in events}
    first_wp = min(s for s, it in enumerate(items) if isinstance(it, Waypoint))
    for seq, it in enumerate(items):
        if not isinstance(it, Waypoint):
            continue
        if seq == first_wp:  # the descent from the surface, starting at rest: check arrival
            nav = next(nav for _, nav, r in events if r.seq == seq)
            assert abs(nav.depth - it.depth) <= DEPTH_TOL_M, f"wp {seq} reached at {nav.depth}"
            continue
        rows = [
            nav for t, nav, cur in log if cur == seq and t >= t_reached[seq - 1] + TURN_SETTLE_S
        ]
        assert rows, f"leg to {seq} too short to settle"
        worst_dz = max(abs(nav.depth - it.depth) for nav in rows)
        assert worst_dz <= DEPTH_TOL_M, f"leg to {seq}: want depth +- {DEPTH_TOL_M} got {worst_dz}"
        prev = items[seq - 1].position
        worst_e = max(abs(los_heading(prev, it.position, nav.position, lookahead_m=1.0).cross_track)
                      for nav in rows)  # fmt: skip
        assert worst_e <= SETTLED_XTRACK_M, f"leg to {seq}: want <= 1 m got {worst_e:.2f} m"


def fly_guided(items, *, t_end_s: float, steer):
    """``run`` from 5 m deep, ``steer`` flying the hand-overs."""
    return run(items, t_end_s=t_end_s, steer=steer,
               nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))  # fmt: skip


def east_at(depth: float):
    """An external controller: due east at ``depth``, 1 m/s."""
    return lambda t, ref: type(ref)(heading=math.pi / 2, depth=depth, speed=1.0)


GUIDED_MISSION = (
    Home(position=p(0, 0)),
    GuidedLimits(timeout_s=30.0),
    GuidedEnable(),
    Waypoint(position=p(100, 0), depth=5.0),
)


def test_guided_hands_over_holding_then_ends_at_its_timeout_and_the_mission_goes_on():
    log = fly_guided(GUIDED_MISSION, t_end_s=60.0, steer=east_at(5.0))
    first = log[0][2]
    assert first.reference.is_external, "want the hand-over at once (the limits come first)"
    assert (first.reference.heading, first.reference.depth) == (0.0, 5.0), "want it holding"
    assert first.notes == ("Mission: 1 GuidedLimits", "Mission: 2 GuidedEnable",
                           "Guided enabled: 30 s")  # fmt: skip
    t_done = next(t for t, _, out in log if any(r.seq == 2 for r in out.reached))
    assert t_done == pytest.approx(30.0, abs=1e-9), f"want reached at 30 s got t={t_done}"
    done = next(out for t, _, out in log if t == t_done)
    assert done.said == ("Guided limit reached: 30 s", Reached(seq=2), "Mission: 3 WP"), (
        "want ArduSub's order: the limit, MISSION_ITEM_REACHED, then the next item begins"
    )
    assert done.state.current == 3
    assert not done.reference.is_external
    at = next(nav for t, nav, _ in log if t == t_done)
    assert at.east > 20.0, f"want it where the controller took it (east) got {at}"
    assert at.heading == pytest.approx(math.pi / 2), f"want the controller's heading got {at}"
    assert done.state.leg_start == at.position, "want the next leg from where it is"
    assert done.reference.target == p(100, 0)


def test_guided_horizontal_limit_and_limits_after_an_item_are_for_the_next_hand_over():
    """As ArduPilot's mission library: a do-item after a navigation item runs once it is done."""
    items = (Home(position=p(0, 0)), GuidedLimits(horizontal_m=20.0), GuidedEnable(),
             GuidedLimits(timeout_s=5.0), GuidedEnable(), Surface())  # fmt: skip
    log = fly_guided(items, t_end_s=60.0, steer=east_at(5.0))
    t_done, nav = next((t, nav) for t, nav, out in log if any(r.seq == 2 for r in out.reached))
    away = math.hypot(nav.north, nav.east)
    assert 20.0 < away <= 20.0 + 1.0 * DT_S, f"want just beyond 20 m got {away:.3f} at t={t_done}"
    assert "Guided enabled: 20 m" in log[0][2].notes, "want the 5 s not applied to it"
    t_next = next(t for t, _, out in log if any(r.seq == 4 for r in out.reached))
    assert 5.0 - 1e-9 <= t_next - t_done <= 5.0 + DT_S, "want the second one's 5 s (ticks)"


@pytest.mark.parametrize(
    ("limits", "depth", "want"),
    [(GuidedLimits(max_depth_m=8.0), 10.0, "deeper than 8 m"),
     (GuidedLimits(min_depth_m=3.0), 1.0, "shallower than 3 m")],
)  # fmt: skip
def test_guided_depth_limits(limits, depth, want):
    items = (Home(position=p(0, 0)), limits, GuidedEnable(), Surface())
    log = fly_guided(items, t_end_s=60.0, steer=east_at(depth))
    t, nav, out = next((t, nav, out) for t, nav, out in log
                       if any(r.seq == 2 for r in out.reached))  # fmt: skip
    assert f"Guided limit reached: {want}" in out.notes, f"at t={t}"
    bound = limits.max_depth_m if limits.max_depth_m is not None else limits.min_depth_m
    assert nav.depth == pytest.approx(bound, abs=0.05), f"want ended at {bound} m got {nav.depth}"


def test_guided_without_limits_never_ends_and_disabled_ends_at_once():
    items = (Home(position=p(0, 0)), GuidedEnable(), Surface())
    log = fly_guided(items, t_end_s=120.0, steer=east_at(5.0))
    assert all(out.reference.is_external and not out.reached for _, _, out in log)
    assert log[0][2].notes == ("Mission: 1 GuidedEnable", "Guided enabled: no limits")
    off = (Home(position=p(0, 0)), GuidedEnable(enable=False), Waypoint(position=p(50, 0),
                                                                         depth=5.0))  # fmt: skip
    out = step(start(off, nav=log[0][1], params=PARAMS), items=off, nav=log[0][1], t_s=0.0,
               params=PARAMS)  # fmt: skip
    assert [r.seq for r in out.reached] == [1]
    assert out.state.current == 2
    assert out.reference.target == p(50, 0)


def test_guided_limit_check_order_and_strictness():
    start_at = p(0, 0)
    nav = NavInput(north=0.0, east=10.0, depth=5.0, heading=0.0)
    lim = GuidedLimits(timeout_s=10.0, max_depth_m=5.0, min_depth_m=5.0, horizontal_m=10.0)
    assert guided_limit_reached(lim, elapsed_s=10.0, nav=nav, start=start_at) == "10 s"
    assert guided_limit_reached(lim, elapsed_s=9.9, nav=nav, start=start_at) is None, (
        "want depth == limit and distance == limit inside (ArduSub's strict comparisons)"
    )
    assert guided_limit_reached(None, elapsed_s=1e9, nav=nav, start=start_at) is None


def test_a_jump_back_onto_guided_hands_over_afresh():
    log = fly_guided(GUIDED_MISSION, t_end_s=40.0, steer=east_at(5.0))
    t, nav, out = log[-1]
    back = set_current(out.state, 2, items=GUIDED_MISSION, nav=nav)
    again = step(back, items=GUIDED_MISSION, nav=nav, t_s=t + DT_S, params=PARAMS)
    assert again.reference.is_external
    assert again.state.guided_start == nav.position
    assert again.state.loiter_start_s == pytest.approx(t + DT_S), "want the timeout from now"


def test_guided_limits_text_fits_one_statustext():
    assert guided_limits_text(GuidedLimits(min_depth_m=2.0)) == ">= 2 m deep"
    assert guided_limits_text(GuidedLimits(max_depth_m=30.0)) == "<= 30 m deep"
    assert guided_limits_text(GuidedLimits()) == "no limits"
    worst = GuidedLimits(
        timeout_s=3600.0, min_depth_m=12.5, max_depth_m=99.5, horizontal_m=10000.0
    )  # an hour, 10 km: longer ones are chunked
    text = f"Guided enabled: {guided_limits_text(worst)}"
    assert len(text) <= 50, f"want one 50-char STATUSTEXT got {len(text)}: {text!r}"


@pytest.mark.parametrize(
    ("item", "name"),
    [(Waypoint(position=p(1, 0), depth=1.0), "WP"),
     (Waypoint(position=p(1, 0), depth=1.0, is_spline=True), "SplineWP"),
     (Loiter(center=p(1, 0), depth=1.0), "LoitUnlim"),
     (Loiter(center=p(1, 0), depth=1.0, turns=2.0), "LoitTurns"),
     (Loiter(center=p(1, 0), depth=1.0, duration_s=5.0), "LoitTime"),
     (ReturnHome(), "RTL"), (Surface(), "Land"), (Delay(seconds=1.0), "Delay"),
     (Condition(seconds=1.0), "CondDelay"), (Condition(distance_m=1.0), "CondDist"),
     (ChangeHeading(heading=0.0), "CondYaw"), (ChangeSpeed(speed_m_s=1.0), "ChangeSpeed"),
     (SetHome(), "SetHome"), (Jump(target=1, repeat=1), "Jump"),
     (GuidedEnable(), "GuidedEnable"), (GuidedLimits(), "GuidedLimits")],
)  # fmt: skip
def test_command_type_is_ardupilots_name(item, name):
    assert command_type(item) == name


def test_each_item_is_said_once_as_it_begins_and_a_jump_counts_aloud():
    """AP_Mission::start_command's "Mission: N Type", increment_jump_times_run's count."""
    items = (Home(position=p(0, 0)), ChangeSpeed(speed_m_s=1.5),
             Waypoint(position=p(40, 0), depth=5.0), Waypoint(position=p(40, 40), depth=5.0),
             Jump(target=2, repeat=1), ChangeHeading(heading=math.pi),
             Loiter(center=p(0, 40), depth=5.0, radius_m=15.0, turns=1.0), Surface())  # fmt: skip
    log = run(items, t_end_s=900.0, nav=NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    said = [n for _, _, out in log for n in out.notes if n.startswith("Mission: ")]
    assert said == ["Mission: 1 ChangeSpeed", "Mission: 2 WP", "Mission: 3 WP",
                    "Mission: 4 Jump 1/1", "Mission: 2 WP", "Mission: 3 WP", "Mission: 5 CondYaw",
                    "Mission: 6 LoitTurns", "Mission: 7 Land"], said  # fmt: skip
    assert log[-1][2].state.is_complete, "want the mission flown to its end"


def test_kept_items_are_flown_past_a_shorter_mission_then_it_completes():
    """A mission replaced under the executor: the loaded waypoint and its condition go on."""
    items = (Home(position=p(0, 0)), Waypoint(position=p(20, 0), depth=5.0),
             Condition(seconds=10.0), ChangeSpeed(speed_m_s=1.0),
             Waypoint(position=p(100, 0), depth=5.0))  # fmt: skip
    veh = Kinematic(NavInput(north=0.0, east=0.0, depth=5.0, heading=0.0))
    state = start(items, nav=veh.nav, params=PARAMS)
    t = 0.0
    while state.current != 4:
        out = step(state, items=items, nav=veh.nav, t_s=t, params=PARAMS)
        state, t = out.state, t + DT_S
        veh.advance(out.reference)
    assert state.gate == 2, f"want the condition waiting got {state}"
    shorter = (items[0], Waypoint(position=p(-50, 0), depth=5.0))
    kept = {4: items[4], 2: items[2]}
    reached, speeds, targets = [], set(), set()
    for _ in range(round(120.0 / DT_S)):
        out = step(state, items=shorter, nav=veh.nav, t_s=t, params=PARAMS, kept=kept)
        reached += [r.seq for r in out.reached]
        state, t = out.state, t + DT_S
        if state.is_complete:
            break
        speeds.add(out.reference.speed)
        targets.add(out.reference.target)
        veh.advance(out.reference)
    assert reached == [2, 4], "want the kept condition, then the kept waypoint"
    assert state.is_complete, f"want the mission complete after the kept waypoint at t={t:.1f}"
    assert speeds == {1.5}, "want the old do-item (item 3, not in the new mission) not run"
    assert targets == {p(100, 0)}, f"want the kept waypoint flown got {targets}"
