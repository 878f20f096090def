"""Yaw plane: heading wrap-around, closed loop."""

import math

import pytest

from autopilot import PitchMode, Setpoint, YawMode, initial_state, load_gains, step
from autopilot.angles import ssa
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


# Roll damping through the yaw loop (gain yaw_rate_roll_k, NDI_YR_ROLL_K). A 5 deg roll
# perturbation in straight heading-hold flight at 20 m; roll peak-to-peak over 10-20 s.
# Measured (deg): rudder fixed 1.98 at 5000 rpm, 3.95 at 1500 rpm; closed loop with gain 0
# 5.07 / 4.06; with the shipped gain 0.1: 0.004 / 1.39. Limit: half the rudder-fixed figure.
ROLL_PERTURBATION_RAD = math.radians(5.0)
ROLL_PKPK_MAX_DEG = {5000.0: 1.0, 1500.0: 2.0}
# 5 deg/s yaw-rate turn at 5000 rpm, roll peak-to-peak over 20-30 s: gain 0 gives 1.14 deg,
# the shipped gain < 0.001 deg.
TURN_ROLL_PKPK_MAX_DEG = 0.1
TURN_RATE_RAD_S = math.radians(5.0)
TURN_RATE_TOL_RAD_S = math.radians(0.05)


def _roll_history(sp, *, s, g, n_steps):
    plant = load_vehicle()
    ap = initial_state(s)
    roll, rate = [], []
    for _ in range(n_steps):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=g, model=plant, dt=DT_S)
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
        roll.append(math.degrees(float(s[9])))
        rate.append(float(s[5]))
    return roll, rate


def _perturbed_roll_pkpk(rpm, roll_k):
    plant = load_vehicle()
    g = load_gains().replace(fin_max=plant.params.fin_max, yaw_rate_roll_k=roll_k)
    s = plant.initial_state(depth_m=20.0, u_m_s=plant.speed_for_rpm(rpm))
    s[9] = ROLL_PERTURBATION_RAD
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, depth=20.0, rpm=rpm)
    roll, _ = _roll_history(sp, s=s, g=g, n_steps=2000)
    return max(roll[1000:]) - min(roll[1000:])


@pytest.mark.parametrize("rpm", [5000.0, 1500.0])
def test_heading_hold_damps_a_roll_perturbation(rpm):
    got = _perturbed_roll_pkpk(rpm, load_gains().yaw_rate_roll_k)
    want = ROLL_PKPK_MAX_DEG[rpm]
    assert got <= want, f"want roll pk-pk <= {want} deg got {got:.3f} at t=10-20 s, {rpm} rpm"


@pytest.mark.parametrize("rpm", [5000.0, 1500.0])
def test_without_roll_damping_the_perturbation_lingers(rpm):
    # Gain 0 is the plain yaw-rate output: the test scenario must tell the two apart.
    got = _perturbed_roll_pkpk(rpm, 0.0)
    want = ROLL_PKPK_MAX_DEG[rpm]
    assert got > want, f"want roll pk-pk > {want} deg with gain 0 got {got:.3f} at t=10-20 s"


def test_steady_turn_has_no_roll_oscillation():
    plant = load_vehicle()
    g = load_gains().replace(fin_max=plant.params.fin_max)
    s = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(5000.0))
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.YAW_RATE, depth=5.0,
                  yaw_rate=TURN_RATE_RAD_S, rpm=5000.0)  # fmt: skip
    roll, rate = _roll_history(sp, s=s, g=g, n_steps=3000)
    got = max(roll[2000:]) - min(roll[2000:])
    assert got <= TURN_ROLL_PKPK_MAX_DEG, (
        f"want roll pk-pk <= {TURN_ROLL_PKPK_MAX_DEG} deg got {got:.4f} at t=20-30 s"
    )
    r_mean = sum(rate[2000:]) / 1000
    assert r_mean == pytest.approx(TURN_RATE_RAD_S, abs=TURN_RATE_TOL_RAD_S), (
        f"want r {TURN_RATE_RAD_S:.4f} (± {TURN_RATE_TOL_RAD_S:.4f}) rad/s got {r_mean:.4f} "
        f"at t=20-30 s"
    )
