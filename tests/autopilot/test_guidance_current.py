"""Integral LOS in a cross-current: the law, its integral, the carry to a new leg, closed loop.

The closed-loop test flies a lawnmower survey with the plant, the NDI autopilot and the mission
executor in process (as ``autopilot.evaluation`` does) in a 0.3 m/s cross-current, with perfect
navigation: the autopilot measures the true state with its velocity through the water (what
its still-water model inversion needs, ``sitl.ocean.frames.water_relative``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.angles import ssa
from autopilot.guidance import Point, carry_integral, ilos_integral, los_heading
from autopilot.mission_executor import (
    ChangeSpeed,
    ExecutorParams,
    Home,
    Surface,
    Waypoint,
    nav_from_state,
    start,
    step,
)

LOOKAHEAD_M = 6.0
KAPPA = ExecutorParams().ilos_kappa
MAX_CRAB_RAD = math.radians(40.0)
SPEED_M_S = 1.5
CURRENT_M_S = 0.3  # the cross-current
DT_S = 0.1
R_MAX_RAD_S = math.radians(10.0)
NORTH = (Point(north=0.0, east=0.0), Point(north=1000.0, east=0.0))
ANGLE_TOL_RAD = 1e-12
CONVERGED_M = 0.05  # kinematic vehicle: the integral must remove the standing error
XTRACK_RMS_MAX_M = 1.0  # the bound, from 30 s after each turn
SETTLE_AFTER_TURN_S = 30.0


def crab_flight(*, kappa: float, t_end_s: float = 200.0) -> tuple[float, float]:
    """Unicycle through the water plus an eastward current along a northward leg."""
    pos, psi, y_int = Point(north=0.0, east=10.0), 0.0, 0.0
    for _ in range(round(t_end_s / DT_S)):
        los = los_heading(*NORTH, pos, lookahead_m=LOOKAHEAD_M, kappa=kappa, y_int=y_int)
        y_int = ilos_integral(
            y_int, cross_track_m=los.cross_track, lookahead_m=LOOKAHEAD_M, kappa=kappa,
            dt=DT_S, max_crab_rad=MAX_CRAB_RAD,
        )  # fmt: skip
        r = max(-R_MAX_RAD_S, min(R_MAX_RAD_S, ssa(los.heading - psi)))
        psi = ssa(psi + r * DT_S)
        pos = Point(
            north=pos.north + SPEED_M_S * math.cos(psi) * DT_S,
            east=pos.east + (SPEED_M_S * math.sin(psi) + CURRENT_M_S) * DT_S,
        )
    return los_heading(*NORTH, pos, lookahead_m=LOOKAHEAD_M).cross_track, y_int


def test_zero_gain_is_plain_los_bit_for_bit():
    for east in (-7.0, 0.0, 3.3, 40.0):
        pos = Point(north=12.0, east=east)
        plain = los_heading(*NORTH, pos, lookahead_m=LOOKAHEAD_M)
        zero = los_heading(*NORTH, pos, lookahead_m=LOOKAHEAD_M, kappa=0.0, y_int=5.0)
        assert zero == plain, f"want plain LOS at east={east} got {zero}"


def test_plain_los_stands_off_the_path_in_a_cross_current():
    e, _ = crab_flight(kappa=0.0)
    # at rest the heading error atan(-e / Delta) is the crab angle asin(-Vc / U)
    want = LOOKAHEAD_M * math.tan(math.asin(CURRENT_M_S / SPEED_M_S))
    assert e == pytest.approx(want, rel=0.02), f"want standing error {want:.3f} m got {e:.3f} m"


def test_integral_los_removes_the_cross_track_error_and_learns_the_crab_angle():
    e, y_int = crab_flight(kappa=KAPPA, t_end_s=300.0)
    assert abs(e) < CONVERGED_M, f"want |e| < {CONVERGED_M} m got {e:.3f} m at t=300 s"
    crab = math.atan(KAPPA * y_int / LOOKAHEAD_M)
    want = math.asin(CURRENT_M_S / SPEED_M_S)
    assert crab == pytest.approx(want, abs=math.radians(0.5)), (
        f"want crab {math.degrees(want):.2f} deg got {math.degrees(crab):.2f} deg"
    )


def test_integral_is_limited_and_zero_without_gain():
    y = 0.0
    for _ in range(10000):
        y = ilos_integral(y, cross_track_m=50.0, lookahead_m=LOOKAHEAD_M, kappa=KAPPA, dt=1.0,
                          max_crab_rad=MAX_CRAB_RAD)  # fmt: skip
    limit = LOOKAHEAD_M * math.tan(MAX_CRAB_RAD) / KAPPA
    assert y == pytest.approx(limit), f"want the anti-windup limit {limit:.2f} m got {y:.2f}"
    zero = ilos_integral(3.0, cross_track_m=2.0, lookahead_m=LOOKAHEAD_M, kappa=0.0, dt=1.0,
                         max_crab_rad=MAX_CRAB_RAD)  # fmt: skip
    assert zero == 0.0


@pytest.mark.parametrize(
    ("turn_rad", "factor"), [(0.0, 1.0), (math.pi, -1.0), (0.5 * math.pi, 0.0), (-math.pi / 3, 0.5)]
)
def test_carry_keeps_the_cross_current_component(turn_rad, factor):
    y = 4.0
    beta = math.atan(KAPPA * y / LOOKAHEAD_M)
    got = carry_integral(y, from_angle=0.3, to_angle=0.3 + turn_rad, lookahead_m=LOOKAHEAD_M,
                         kappa=KAPPA)  # fmt: skip
    beta_new = math.atan(KAPPA * got / LOOKAHEAD_M)
    assert math.sin(beta_new) == pytest.approx(factor * math.sin(beta), abs=1e-12), (
        f"want sin(crab) scaled by {factor} after a {math.degrees(turn_rad):.0f} deg turn"
    )


# ----- closed loop: plant + NDI autopilot + executor, lawnmower in a cross-current ----------

PHYSICS_DT_S = 0.01
GUIDANCE_EVERY = 10  # executor at 10 Hz, as in the SITL
LINE_M, SPACING_M, DEPTH_M, LINES = 130.0, 30.0, 8.0, 3
T_MAX_S = 420.0


def _p(n: float, e: float) -> Point:
    return Point(north=n, east=e)


def lawnmower():
    items = [Home(position=_p(0, 0)), ChangeSpeed(speed_m_s=SPEED_M_S),
             Waypoint(position=_p(20, 0), depth=DEPTH_M)]  # fmt: skip
    for i in range(LINES):
        south, north = (20.0, 20.0 + LINE_M) if i % 2 == 0 else (20.0 + LINE_M, 20.0)
        if i > 0:
            items.append(Waypoint(position=_p(south, i * SPACING_M), depth=DEPTH_M))
        items.append(Waypoint(position=_p(north, i * SPACING_M), depth=DEPTH_M))
    return (*items, Surface())


@pytest.fixture(scope="module")
def survey_in_current():
    from autopilot import PitchMode, Setpoint, SpeedMode, YawMode, initial_state, load_gains
    from autopilot import step as ap_step
    from sitl.ocean.frames import water_relative
    from sitl.plant import load_vehicle

    items, params = lawnmower(), ExecutorParams()
    vc = np.array([0.0, CURRENT_M_S, 0.0])  # toward the east: across the north-south lines
    model, gains = load_vehicle(), load_gains()
    s = model.initial_state(depth_m=None, heading_rad=0.0, u_m_s=0.0)
    ap, ex = initial_state(s), start(items, nav=nav_from_state(s), params=params)
    log, reached, ref = [], {}, None
    for k in range(round(T_MAX_S / PHYSICS_DT_S)):
        t = k * PHYSICS_DT_S
        if k % GUIDANCE_EVERY == 0:
            out = step(ex, items=items, nav=nav_from_state(s), t_s=t, params=params)
            ex, ref = out.state, out.reference
            reached.update({r.seq: t for r in out.reached})
            log.append((t, nav_from_state(s), ex.current))
            if ex.is_complete:
                break
        sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING,
                      speed_mode=SpeedMode.SPEED, depth=ref.depth, heading=ref.heading,
                      speed=ref.speed)  # fmt: skip
        cmd, ap = ap_step(ap, measurement=water_relative(s, vc), setpoint=sp, gains=gains,
                          model=model, dt=PHYSICS_DT_S)  # fmt: skip
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), PHYSICS_DT_S, vc)
    return items, log, reached


@pytest.mark.slow
def test_survey_cross_track_rms_in_a_cross_current_is_under_1_m(survey_in_current):
    items, log, reached = survey_in_current
    lines = [seq for seq, it in enumerate(items)
             if isinstance(it, Waypoint) and isinstance(items[seq - 1], Waypoint)
             and items[seq - 1].position.east == it.position.east]  # fmt: skip
    assert len(lines) == LINES, f"want {LINES} survey lines, got {lines}"
    for seq in lines:
        assert seq in reached, f"line to waypoint {seq} never finished (reached: {reached})"
        t0 = reached[seq - 1] + SETTLE_AFTER_TURN_S
        a, b = items[seq - 1].position, items[seq].position
        e = [los_heading(a, b, nav.position, lookahead_m=LOOKAHEAD_M).cross_track
             for t, nav, cur in log if cur == seq and t >= t0]  # fmt: skip
        assert len(e) > 100, f"line to {seq}: too short to check after the turn"
        rms = math.sqrt(float(np.mean(np.square(e))))
        assert rms < XTRACK_RMS_MAX_M, (
            f"line to {seq}: want cross-track RMS < {XTRACK_RMS_MAX_M} m got {rms:.2f} m "
            f"from t={t0:.0f} s"
        )
