"""Yaw plane: heading wrap-around, closed loop."""

import math

import pytest

from autopilot import PitchMode, Setpoint, YawMode, initial_state, load_gains, step
from autopilot.reference import ssa
from sitl.plant import load_vehicle

DT_S = 0.01
HEADING_TOL_DEG = 1.0
REVERSE_TOL_RAD_S = math.radians(0.2)  # a turn the wrong way would be much faster than this


@pytest.mark.parametrize(
    ("start_deg", "target_deg", "turn_deg"), [(350.0, 10.0, 20.0), (10.0, 350.0, -20.0)]
)
def test_heading_turns_the_short_way(start_deg, target_deg, turn_deg):
    plant = load_vehicle()
    g = load_gains()
    s = plant.initial_state(depth_m=5.0, heading_rad=math.radians(start_deg),
                            u_m_s=plant.speed_for_rpm(5000.0))  # fmt: skip
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, rpm=5000.0, depth=5.0,
                  heading=math.radians(target_deg))  # fmt: skip
    ap = initial_state(s)
    turned = 0.0
    sign = math.copysign(1.0, turn_deg)
    for k in range(1000):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=g, model=plant, dt=DT_S)
        s2 = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
        turned += ssa(float(s2[11]) - float(s[11]))
        s = s2
        assert sign * float(s[5]) >= -REVERSE_TOL_RAD_S, (
            f"want a turn toward {turn_deg:+.0f} deg got r={math.degrees(s[5]):.2f} deg/s "
            f"at t={(k + 1) * DT_S:.2f}"
        )
    got = math.degrees(turned)
    assert got == pytest.approx(turn_deg, abs=HEADING_TOL_DEG), (
        f"want {turn_deg} (± {HEADING_TOL_DEG}) deg turned got {got:.2f} at t=10"
    )
