"""The compiled composition (plant kernel + control law) equals the generic Python path."""

import dataclasses
import itertools
import math

import numpy as np
import pytest

import autopilot as ap
from autopilot.layout import N_AP, command_of, pack_setpoint, pack_state, unpack_state
from sitl.core import compiled as cm
from sitl.plant import VehicleModel, load_vehicle

DT_S = 0.01
EQUAL_TOL = 1e-12  # absolute, in the units of each entry (rad, m, rpm, ...)
MODES = list(itertools.product(ap.PitchMode, ap.YawMode, ap.SpeedMode))


class GenericOnly:
    """The model behind only the protocol's required method: the generic Python path."""

    def __init__(self, model: VehicleModel) -> None:
        self.derivatives = model.derivatives


@pytest.fixture(scope="module")
def plant():
    return load_vehicle()


@pytest.fixture(scope="module")
def gains(plant):
    return ap.load_gains().replace(fin_max=plant.params.fin_max)


def _random_state(plant, rng):
    s = plant.initial_state(depth_m=float(rng.uniform(0.5, 40.0)), u_m_s=float(rng.uniform(0.3, 5)))
    s[:6] += rng.normal(0.0, 0.1, 6)
    s[9:12] += rng.normal(0.0, 0.2, 3)
    s[12:14] = rng.uniform(-0.2, 0.2, 2)
    s[14] = float(rng.uniform(-6000.0, 6000.0))
    return s


def _random_setpoint(modes, rng):
    pm, ym, sm = modes
    return ap.Setpoint(
        pitch_mode=pm, yaw_mode=ym, speed_mode=sm, depth=float(rng.uniform(-5, 120)),
        pitch=float(rng.uniform(-1, 1)), heading=float(rng.uniform(-7, 7)),
        yaw_rate=float(rng.uniform(-0.5, 0.5)), rpm=float(rng.uniform(-7000, 7000)),
        speed=float(rng.uniform(-1, 7)), delta_s=float(rng.uniform(-0.4, 0.4)),
        delta_r=float(rng.uniform(-0.4, 0.4)),
    )  # fmt: skip


def _random_ap_state(s, rng):
    """A controller state with references, integrators and bumps away from the measurement,
    and random previous modes: every mode switch (bumpless transfer) occurs."""
    base = ap.initial_state(s)
    v = pack_state(base).copy()
    v[:19] += rng.normal(0.0, 0.05, 19)
    st = unpack_state(v)
    return dataclasses.replace(
        st, pitch_mode=rng.choice(list(ap.PitchMode)), yaw_mode=rng.choice(list(ap.YawMode)),
        speed_mode=rng.choice(list(ap.SpeedMode)),
    )  # fmt: skip


INVERSIONS = ["perfect", "hydro1.2-mass0.9", "Z_uuds0.7"]


@pytest.mark.parametrize("inversion", INVERSIONS)
@pytest.mark.parametrize("modes", MODES, ids=lambda m: "-".join(x.name for x in m))
def test_compiled_control_step_equals_the_generic_python_path(plant, gains, modes, inversion):
    params = plant.params
    if inversion == "hydro1.2-mass0.9":
        params = params.scaled(hydro=1.2, mass=0.9)
    elif inversion == "Z_uuds0.7":
        params = params.replace(hydro={**params.hydro, "Z_uuds": 0.7 * params.hydro["Z_uuds"]})
    model = VehicleModel(params)
    generic = GenericOnly(model)
    rng = np.random.default_rng([MODES.index(modes), INVERSIONS.index(inversion)])
    probes, out = np.empty((4, 12)), np.empty(N_AP)
    for trial in range(8):
        s = _random_state(plant, rng)
        sp = _random_setpoint(modes, rng)
        st = _random_ap_state(s, rng)
        want_cmd, want = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=generic,
                                 dt=DT_S)  # fmt: skip
        code = cm.control_step(s, pack_setpoint(sp), gains.vector, pack_state(st).copy(),
                               model.coeffs, DT_S, probes, out)  # fmt: skip
        assert code == cm.FAULT_NONE, f"want no fault got {code} at trial {trial}"
        got_cmd, got = command_of(out), unpack_state(out)
        err = np.abs(pack_state(want) - out)
        assert float(err.max()) <= EQUAL_TOL, (
            f"want {want} (± {EQUAL_TOL}) got {got}: worst entry {int(err.argmax())} off by "
            f"{err.max():.3g} at trial {trial}"
        )
        assert got_cmd == pytest.approx(want_cmd, abs=EQUAL_TOL), f"want {want_cmd} got {got_cmd}"
        assert got.pitch_mode is sp.pitch_mode, f"want mode {sp.pitch_mode} got {got.pitch_mode}"


def test_control_step_reports_the_pitch_guard_instead_of_raising(plant, gains):
    s = plant.initial_state(depth_m=5.0, u_m_s=1.0)
    probes, out = np.empty((4, 12)), np.full(N_AP, 7.0)
    st = pack_state(ap.initial_state(s)).copy()
    for theta, want in ((math.radians(85.0), cm.FAULT_PITCH), (math.nan, cm.FAULT_NONFINITE)):
        s[10] = theta
        code = cm.control_step(s, pack_setpoint(ap.Setpoint()), gains.vector, st,
                               plant.coeffs, DT_S, probes, out)  # fmt: skip
        assert code == want, f"want fault {want} got {code} at theta={theta}"
        assert np.all(out == 7.0), "want the output untouched on a fault"


def test_vehicle_step_equals_autopilot_then_plant_step(plant, gains):
    rng = np.random.default_rng(5)
    sp = ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING,
                     speed_mode=ap.SpeedMode.SPEED, depth=12.0, heading=2.0, speed=2.0)  # fmt: skip
    s = plant.initial_state(depth_m=5.0, u_m_s=1.5)
    st = ap.initial_state(s)
    s_c, st_c, vc = s.copy(), pack_state(st).copy(), rng.normal(0.0, 0.3, 3)
    work = cm.new_work()
    spv = pack_setpoint(sp)
    for k in range(300):
        ctl = k % 2 == 0  # the autopilot at half the plant rate holds its command between
        if ctl:
            cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=plant,
                              dt=2 * DT_S)  # fmt: skip
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S, current_ned=vc)
        code = cm.vehicle_step(s_c, spv, gains.vector, st_c, plant.coeffs, plant.coeffs, vc,
                               DT_S, 2 * DT_S if ctl else 0.0, work)  # fmt: skip
        assert code == cm.FAULT_NONE, f"want no fault got {code} at t={k * DT_S:.2f}"
        err = float(np.abs(s_c - s).max())
        assert err <= EQUAL_TOL, (
            f"want state equal (± {EQUAL_TOL}) got error {err} at t={k * DT_S:.2f}"
        )
