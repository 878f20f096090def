"""Speed channel: rpm pass-through and the speed setpoint."""

import pytest

from autopilot import PitchMode, Setpoint, SpeedMode, YawMode, initial_state, load_gains, step
from sitl.plant import load_vehicle

DT_S = 0.01
SPEED_TOL_M_S = 0.05


def test_speed_setpoint_converges():
    plant = load_vehicle()
    g = load_gains()
    s = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(5000.0))
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING,
                  speed_mode=SpeedMode.SPEED, depth=5.0, speed=3.0)  # fmt: skip
    ap = initial_state(s)
    for _ in range(4000):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=g, model=plant, dt=DT_S)
        assert 0.0 <= cmd.n <= g.rpm_max, f"want rpm in [0, {g.rpm_max}] got {cmd.n}"
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
    assert float(s[0]) == pytest.approx(3.0, abs=SPEED_TOL_M_S), (
        f"want 3.0 (± {SPEED_TOL_M_S}) m/s got {s[0]:.3f} at t=40"
    )


def test_rpm_mode_passes_through():
    plant = load_vehicle()
    g = load_gains()
    s = plant.initial_state(depth_m=5.0, u_m_s=1.0)
    cmd, _ = step(
        initial_state(s),
        measurement=s,
        setpoint=Setpoint(rpm=1234.0),
        gains=g,
        model=plant,
        dt=DT_S,
    )
    assert cmd.n == 1234.0, f"want 1234 rpm got {cmd.n}"
