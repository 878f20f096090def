"""The autopilot step, closed loop with the plant (no sockets, simulated time).

Acceptance table of issue 3 at 5000 and 1500 rpm, with the nominal inversion model and four
deliberately wrong ones (settling allowed twice the time), plus bumpless switching, limits
and the low-speed guard.
"""

import dataclasses
import math

import numpy as np
import pytest

from autopilot import (
    PitchMode,
    Setpoint,
    SpeedMode,
    YawMode,
    initial_state,
    load_gains,
    step,
)
from autopilot.evaluation import Channel, acceptance_cases, run_step
from sitl.plant import VehicleModel, load_vehicle

DT_S = 0.01
BUMP_TOL_RAD = 1e-9  # fin command change at the switching instant
SLEW_TOL_RAD = math.radians(1.0)  # largest fin command change per 0.01 s step after it
# A setpoint change starts a second-order reference, whose acceleration (the NDI feedforward)
# steps: the fin command steps by up to accel_frac * (authority margin), measured ~2 deg at
# 5000 rpm; the servo slews it at 60 deg/s. Bounded, not zero (no jerk limit yet).
SETPOINT_STEP_TOL_RAD = math.radians(3.0)
WRONG_MODELS = {"hydro0.8": (0.8, 1.0), "hydro1.2": (1.2, 1.0), "mass0.9": (1.0, 0.9),
                "mass1.1": (1.0, 1.1)}  # fmt: skip
DEG = 180.0 / math.pi


@pytest.fixture(scope="module")
def plant():
    return load_vehicle()


@pytest.fixture(scope="module")
def gains(plant):
    return load_gains().replace(fin_max=plant.params.fin_max)


def _cases():
    out = []
    for rpm in (5000.0, 1500.0):
        for case in acceptance_cases(rpm):
            for name in ("nominal", *WRONG_MODELS):
                out.append(pytest.param(case, name, id=f"{rpm:.0f}-{case.channel.value}-{name}"))
    return out


@pytest.mark.parametrize(("case", "model_name"), _cases())
def test_step_acceptance(plant, gains, case, model_name):
    if model_name == "nominal":
        model, limit = plant, case.settle_by
    else:
        hydro, mass = WRONG_MODELS[model_name]
        model, limit = VehicleModel(plant.params.scaled(hydro=hydro, mass=mass)), 2 * case.settle_by
    s0 = plant.initial_state(depth_m=case.start_depth, u_m_s=plant.speed_for_rpm(case.rpm))
    r = run_step(case, plant=plant, model=model, gains=gains, s0=s0, dt=DT_S)
    k = 1.0 if case.channel is Channel.DEPTH else DEG
    assert r.overshoot <= case.overshoot_max, (
        f"overshoot: want <= {case.overshoot_max * k:.3f} got {r.overshoot * k:.3f}"
    )
    assert r.settling_time <= limit, (
        f"settling: want {case.target * k:.2f} (± {case.band * k:.2f}) by t={limit:.0f} s, "
        f"last outside the band at t={r.settling_time:.2f} s"
    )
    assert abs(r.steady_error) <= 0.2 * case.band, (
        f"steady error: want 0 (± {0.2 * case.band * k:.3f}) got {r.steady_error * k:.4f} "
        f"at t={case.window:.0f} s"
    )
    assert r.peak_fin_cmd <= gains.fin_max, (
        f"fin: want <= {gains.fin_max * DEG:.2f} deg got {r.peak_fin_cmd * DEG:.2f} deg"
    )
    if case.channel in (Channel.HEADING, Channel.YAW_RATE):
        assert r.hold_dev <= 0.3, f"depth hold: want 5 (± 0.3) m got dev {r.hold_dev:.3f} m"
    else:
        assert r.hold_dev <= math.radians(1.0), (
            f"heading hold: want 0 (± 1) deg got dev {r.hold_dev * DEG:.3f} deg"
        )


def _fly(plant, gains, s, ap, sp, n):
    cmds = []
    for _ in range(n):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=gains, model=plant, dt=DT_S)
        cmds.append((cmd.delta_s, cmd.delta_r))
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
    return s, ap, np.array(cmds)


@pytest.mark.parametrize("rpm", [5000.0, 1500.0])
def test_mode_switch_is_bumpless(plant, gains, rpm):
    s = plant.initial_state(depth_m=10.0, u_m_s=plant.speed_for_rpm(rpm))
    ap = initial_state(s)
    manual = Setpoint(rpm=rpm, delta_s=math.radians(-2.0), delta_r=math.radians(1.0))
    s, ap, before = _fly(plant, gains, s, ap, manual, 150)
    auto = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, rpm=rpm,
                    depth=12.0, heading=float(s[11]) + 0.3)  # fmt: skip
    s, ap, after = _fly(plant, gains, s, ap, auto, 100)
    jump = np.abs(after[0] - before[-1]).max()
    assert jump <= BUMP_TOL_RAD, f"switch: want no fin jump got {jump * DEG:.4f} deg at t=1.5"
    slew = np.abs(np.diff(np.vstack([before[-1:], after]), axis=0)).max()
    assert slew <= SLEW_TOL_RAD, f"want <= {SLEW_TOL_RAD * DEG} deg/step got {slew * DEG:.3f}"
    # and back to PITCH and YAW_RATE, again without a jump
    other = dataclasses.replace(auto, pitch_mode=PitchMode.PITCH, yaw_mode=YawMode.YAW_RATE)
    s, ap, again = _fly(plant, gains, s, ap, other, 50)
    jump = np.abs(again[0] - after[-1]).max()
    assert jump <= BUMP_TOL_RAD, f"second switch: want no fin jump got {jump * DEG:.4f} deg"


def test_setpoint_change_is_smooth(plant, gains):
    s = plant.initial_state(depth_m=10.0, u_m_s=plant.speed_for_rpm(5000.0))
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, rpm=5000.0, depth=10.0)
    s, ap, a = _fly(plant, gains, s, initial_state(s), sp, 300)
    s, ap, b = _fly(plant, gains, s, ap, dataclasses.replace(sp, depth=30.0, heading=2.0), 300)
    slew = np.abs(np.diff(np.vstack([a[-1:], b]), axis=0)).max()
    tol = SETPOINT_STEP_TOL_RAD
    assert slew <= tol, f"want <= {tol * DEG} deg/step got {slew * DEG:.3f} at t=3"


def test_initial_state_matches_the_measurement(plant):
    s = plant.initial_state(depth_m=7.0, heading_rad=1.0, u_m_s=2.0)
    s[10], s[12] = 0.1, 0.05
    ap = initial_state(s)
    assert (ap.z_d, ap.theta_d, ap.psi_d, ap.delta_s_cmd) == (7.0, 0.1, 1.0, 0.05)
    assert ap.z_dot_d == pytest.approx(-2.0 * math.sin(0.1)), f"want -u sin(theta) got {ap.z_dot_d}"
    assert ap.pitch_mode is PitchMode.MANUAL
    assert ap.z_int == 0.0


def test_limits_clamp_setpoints_and_commands(plant, gains):
    s = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(1500.0))
    sp = Setpoint(pitch_mode=PitchMode.PITCH, yaw_mode=YawMode.YAW_RATE, rpm=1e6,
                  pitch=math.radians(80.0), yaw_rate=1.0)  # fmt: skip
    ap = initial_state(s)
    worst = 0.0
    for _ in range(800):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=gains, model=plant, dt=DT_S)
        worst = max(worst, abs(cmd.delta_s), abs(cmd.delta_r))
        assert cmd.n == gains.rpm_max, f"want rpm clamped to {gains.rpm_max} got {cmd.n}"
        assert abs(ap.theta_d) <= gains.pitch_max + 1e-12, f"want |theta_d| <= pitch_max got {ap}"
        assert abs(ap.r_d) <= gains.yaw_rate_max + 1e-12, f"want |r_d| <= yaw_rate_max got {ap}"
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
    assert worst <= gains.fin_max, f"want fins <= {gains.fin_max} got {worst}"
    depth_sp = Setpoint(pitch_mode=PitchMode.DEPTH, depth=-5.0)
    s = plant.initial_state(depth_m=1.0, u_m_s=1.5)
    ap = initial_state(s)
    for k in range(1000):
        _, ap = step(ap, measurement=s, setpoint=depth_sp, gains=gains, model=plant, dt=DT_S)
        assert ap.z_d >= 0.0, f"want depth reference >= 0 got {ap.z_d} at t={k * DT_S:.2f}"
    assert ap.z_d < 0.05, f"want depth reference -> 0 (clamped -5) got {ap.z_d} at t=10"


def test_no_authority_at_rest_stays_finite(plant, gains):
    s = plant.initial_state(depth_m=5.0)
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING,
                  speed_mode=SpeedMode.SPEED, depth=20.0, heading=1.0, speed=1.0)  # fmt: skip
    ap = initial_state(s)
    for _ in range(50):
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=gains, model=plant, dt=DT_S)
        assert all(math.isfinite(v) for v in (cmd.delta_s, cmd.delta_r, cmd.n))
        assert abs(cmd.delta_s) <= gains.fin_max
        assert abs(cmd.delta_r) <= gains.fin_max
    assert ap.theta_int == 0.0, "want the pitch integral held without authority"
    assert ap.r_int == 0.0, "want the yaw-rate integral held without authority"


def test_rejects_bad_dt(plant, gains):
    s = plant.initial_state(depth_m=5.0)
    with pytest.raises(ValueError, match="dt"):
        step(initial_state(s), measurement=s, setpoint=Setpoint(), gains=gains, model=plant, dt=0.0)
