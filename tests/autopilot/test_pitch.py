"""Pitch plane: anti-windup of the pitch and depth integrators."""

import math

import pytest

from autopilot import PitchMode, Setpoint, initial_state, load_gains, step
from sitl.plant import load_vehicle

DT_S = 0.01


@pytest.fixture(scope="module")
def plant():
    return load_vehicle()


@pytest.mark.parametrize(
    ("sp", "field"),
    [
        (Setpoint(pitch_mode=PitchMode.PITCH, pitch=math.radians(30.0), rpm=1500.0), "theta_int"),
        (Setpoint(pitch_mode=PitchMode.DEPTH, depth=60.0, rpm=1500.0), "z_int"),
    ],
    ids=["pitch", "depth"],
)
def test_integrators_hold_while_saturated(plant, sp, field):
    """A vehicle that cannot respond (measurement frozen): the fin saturates, the integral
    must stay bounded instead of winding up."""
    g = load_gains()
    s = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(1500.0))
    ap = initial_state(s)
    values = []
    for _ in range(2000):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=g, model=plant, dt=DT_S)
        assert abs(cmd.delta_s) <= g.fin_max, f"want |delta_s| <= {g.fin_max} got {cmd.delta_s}"
        values.append(getattr(ap, field))
    assert abs(cmd.delta_s) == pytest.approx(g.fin_max), "want the stern plane saturated"
    late = values[1000:]
    drift = max(late) - min(late)
    assert drift == 0.0, f"{field}: want held while saturated, drifted {drift} over t=10..20"
    bound = g.pitch_int_max if field == "theta_int" else g.depth_int_max
    assert abs(values[-1]) <= bound, f"{field}: want <= {bound} got {values[-1]}"
