"""VehicleBatch: K vehicles in one compiled call equal K single runs; faults per vehicle."""

import math

import numpy as np
import pytest

import autopilot as ap
from autopilot.layout import A_DELTA_S_CMD, SP_DEPTH, pack_state
from sitl.core.batch import VehicleBatch
from sitl.core.compiled import FAULT_NONE, FAULT_NONFINITE, FAULT_PITCH
from sitl.plant import AttitudeSingularityError, VehicleModel, load_vehicle

DT_S = 0.01
EQUAL_TOL = 1e-12  # absolute, in each entry's unit (m, rad, m/s, rpm)
STEPS = 400
EVERY = 2  # autopilot at half the plant rate, as the SITL's divisor


@pytest.fixture(scope="module")
def nominal():
    return load_vehicle()


def _fleet(nominal):
    """Six vehicles: dispersed plants, inversion models that differ from them, all modes."""
    p = nominal.params
    one = p.replace(hydro={**p.hydro, "M_uuds": 1.15 * p.hydro["M_uuds"]})
    plants = [VehicleModel(x) for x in (p, p.scaled(hydro=1.1), p.scaled(mass=0.9), one,
                                        p.scaled(hydro=0.85, mass=1.05), p)]  # fmt: skip
    inversions = [nominal, nominal, VehicleModel(p.scaled(hydro=1.2)), plants[3], nominal,
                  VehicleModel(p.scaled(mass=1.1))]  # fmt: skip
    P, Y, S = ap.PitchMode, ap.YawMode, ap.SpeedMode
    setpoints = [
        ap.Setpoint(pitch_mode=P.DEPTH, yaw_mode=Y.HEADING, rpm=1500.0, depth=9.0, heading=1.0),
        ap.Setpoint(pitch_mode=P.PITCH, yaw_mode=Y.YAW_RATE, speed_mode=S.SPEED, speed=2.0,
                    pitch=0.1, yaw_rate=0.05),
        ap.Setpoint(pitch_mode=P.DEPTH, yaw_mode=Y.MANUAL, speed_mode=S.SPEED, speed=1.5,
                    depth=3.0, delta_r=0.1),
        ap.Setpoint(pitch_mode=P.MANUAL, yaw_mode=Y.HEADING, rpm=3000.0, delta_s=-0.05,
                    heading=-2.5),
        ap.Setpoint(pitch_mode=P.PITCH, yaw_mode=Y.HEADING, rpm=-800.0, pitch=-0.2, heading=3.0),
        ap.Setpoint(rpm=2000.0, delta_s=0.2, delta_r=-0.3),
    ]  # fmt: skip
    starts = [nominal.initial_state(depth_m=5.0 + i, heading_rad=0.3 * i, u_m_s=0.5 + 0.4 * i)
              for i in range(6)]  # fmt: skip
    currents = [np.array([0.3 * math.cos(i), 0.3 * math.sin(i), 0.01 * i]) for i in range(6)]
    return plants, inversions, setpoints, starts, currents


def _single(plant, inversion, sp, s, vc, gains):
    """One vehicle the ordinary way: autopilot.step + VehicleModel.step, N steps."""
    g = gains.replace(fin_max=plant.params.fin_max)
    st = ap.initial_state(s)
    for k in range(STEPS):
        if k % EVERY == 0:
            cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=g, model=inversion,
                              dt=EVERY * DT_S)  # fmt: skip
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S, current_ned=vc)
    return s, st


def test_batch_equals_k_single_runs_with_different_factors(nominal):
    gains = ap.load_gains()
    plants, inversions, setpoints, starts, currents = _fleet(nominal)
    batch = VehicleBatch(plants, gains=gains, dt=DT_S, inversions=inversions, control_every=EVERY)
    for i, (sp, s, vc) in enumerate(zip(setpoints, starts, currents, strict=True)):
        batch.reset(i, s)
        batch.set_setpoint(i, sp)
        batch.current[i] = vc
    batch.step(STEPS // 2)
    batch.step(STEPS - STEPS // 2)  # two calls: state carries over between calls
    assert np.all(batch.fault == FAULT_NONE), f"want no faults got {batch.fault_messages()}"
    t = STEPS * DT_S
    for i in range(len(batch)):
        want_s, want_st = _single(plants[i], inversions[i], setpoints[i], starts[i],
                                  currents[i], gains)  # fmt: skip
        err = float(np.abs(batch.state[i] - want_s).max())
        assert err <= EQUAL_TOL, f"vehicle {i}: want state (± {EQUAL_TOL}) got error {err} at t={t}"
        err = float(np.abs(batch.ap_state[i] - pack_state(want_st)).max())
        assert err <= EQUAL_TOL, f"vehicle {i}: want autopilot state got error {err} at t={t}"
    assert np.all(batch.steps == STEPS), f"want {STEPS} steps each got {batch.steps}"
    assert batch.time[0] == pytest.approx(t), f"want t={t} got {batch.time[0]}"
    moved = np.abs(batch.state[:, 8] - [s[8] for s in starts])
    assert np.all(moved > 1e-3), f"want every vehicle to have moved in depth got {moved}"


def test_faults_are_per_vehicle_and_cleared_by_reset(nominal):
    batch = VehicleBatch([nominal] * 3, gains=ap.load_gains(), dt=DT_S)
    s = nominal.initial_state(depth_m=5.0, u_m_s=1.5)
    batch.reset(slice(None), s)
    batch.setpoint[:, 7] = 1500.0  # SP_RPM in MANUAL/RPM
    batch.state[1, 10] = math.radians(85.0)  # beyond the 80 deg guard
    batch.state[2, 0] = math.inf
    before = batch.state.copy()
    with pytest.raises(AttitudeSingularityError):
        nominal.step(batch.state[1], (0.0, 0.0, 0.0), DT_S)  # what a single step would raise
    batch.step(50)
    assert list(batch.fault) == [FAULT_NONE, FAULT_PITCH, FAULT_NONFINITE], (
        f"want faults [none, pitch, non-finite] got {list(batch.fault)} at t=0.5"
    )
    assert np.array_equal(batch.state[1:], before[1:], equal_nan=True), "want faulted kept"
    assert list(batch.steps) == [50, 0, 0], f"want steps [50, 0, 0] got {list(batch.steps)}"
    msgs = batch.fault_messages()
    assert set(msgs) == {1, 2}, f"want messages for vehicles 1, 2 got {msgs}"
    batch.reset([1, 2], s)
    batch.step(10)
    assert np.all(batch.fault == FAULT_NONE), f"want reset to clear faults got {batch.fault}"
    assert list(batch.steps) == [60, 10, 10], f"want steps [60, 10, 10] got {list(batch.steps)}"


def test_reset_one_vehicle_with_new_factors_leaves_the_others(nominal):
    gains = ap.load_gains()
    batch = VehicleBatch([nominal] * 2, gains=gains, dt=DT_S)
    s = nominal.initial_state(depth_m=5.0, u_m_s=1.5)
    batch.reset(slice(None), s)
    batch.set_setpoint(slice(None), ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, depth=6.0,
                                                rpm=1500.0))  # fmt: skip
    batch.setpoint[1, SP_DEPTH] = 8.0  # setpoints are arrays: write a column directly
    heavy = VehicleModel(nominal.params.scaled(mass=1.1))
    batch.reset(1, s, plant=heavy)
    batch.step(100)
    want0, _ = _single_plain(nominal, nominal, batch, s, depth=6.0)
    want1, _ = _single_plain(heavy, nominal, batch, s, depth=8.0)  # inversion kept
    for i, want in ((0, want0), (1, want1)):
        err = float(np.abs(batch.state[i] - want).max())
        assert err <= EQUAL_TOL, f"vehicle {i}: want state (± {EQUAL_TOL}) got error {err} at t=1"
    assert batch.ap_state[0, A_DELTA_S_CMD] != batch.ap_state[1, A_DELTA_S_CMD], "want different"


def _single_plain(plant, inversion, batch, s, *, depth):
    g = ap.load_gains().replace(fin_max=plant.params.fin_max)
    sp = ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, depth=depth, rpm=1500.0)
    st = ap.initial_state(s)
    for _ in range(100):
        cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=g, model=inversion, dt=DT_S)
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
    return s, st


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"dt": 0.0}, "dt"), ({"dt": math.nan}, "dt"), ({"control_every": 0}, "control_every"),
     ({"control_every": 1.5}, "control_every"), ({"inversions": []}, "K >= 1")],
)  # fmt: skip
def test_bad_construction_is_a_clear_error(nominal, kwargs, match):
    args = {"gains": ap.load_gains(), "dt": DT_S, **kwargs}
    with pytest.raises(ValueError, match=match):
        VehicleBatch([nominal], **args)


def test_bad_step_and_arrays_are_clear_errors(nominal):
    batch = VehicleBatch([nominal] * 2, gains=ap.load_gains(), dt=DT_S)
    with pytest.raises(ValueError, match="n: want an integer"):
        batch.step(-1)
    batch.state = batch.state[:, :12]
    with pytest.raises(ValueError, match="state: want"):
        batch.step(1)
    with pytest.raises(ValueError, match="finite"):
        VehicleBatch([nominal], gains=ap.load_gains(), dt=DT_S).reset(0, np.full(15, np.nan))


@pytest.mark.slow  # the threaded kernel compiles on its first use (cached afterwards)
def test_threaded_batch_gives_the_same_bits_at_any_thread_count(nominal):
    numba = pytest.importorskip("numba")
    gains = ap.load_gains()
    plants, inversions, setpoints, starts, currents = _fleet(nominal)
    plants, inversions = plants * 5, inversions * 5  # 30 vehicles: several per thread
    runs = {}
    for threads in (None, 1, numba.config.NUMBA_NUM_THREADS):
        batch = VehicleBatch(plants, gains=gains, dt=DT_S, inversions=inversions,
                             control_every=EVERY, threads=threads is not None)  # fmt: skip
        for i in range(len(batch)):
            batch.reset(i, starts[i % 6])
            batch.set_setpoint(i, setpoints[i % 6])
            batch.current[i] = currents[i % 6]
        if threads is not None:
            numba.set_num_threads(threads)
        batch.step(STEPS // 4)
        runs[threads] = (batch.state.copy(), batch.ap_state.copy(), batch.steps.copy())
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    want = runs[None]
    for threads, got in runs.items():
        for name, a, b in zip(("state", "ap_state", "steps"), got, want, strict=True):
            assert np.array_equal(a, b), f"{threads} threads: want {name} bit-identical to one"
    assert np.all(want[2] == STEPS // 4), "want every vehicle stepped"
