"""sitl/recording/decimate.py and ``--record-hz``: one run recorded at 100 Hz and at 10 Hz.

An in-process SITL (no sockets) flies GUIDED steps sent at off-grid steps, a disarm and re-arm,
then an AUTO square (LOS guidance moves the heading setpoint a little every executor tick).
Both recorders see the same calls, so the 10 Hz file must be an exact subset of the 100 Hz one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.types import PitchMode, Setpoint, SpeedMode, YawMode
from sitl.recording import SERIES, Recorder, RecorderConfig, RecordingError, stride
from sitl.recording.decimate import STEP_TOLERANCE, Sampler, is_step
from tests.sitl.rrd_read import read_column, read_scalars
from tests.sitl.sim_harness import Harness
from tests.sitl.vehicle.test_auto import SQUARE, upload

DT_S = 0.01
RECORD_HZ = 10.0
GRID_S = 1.0 / RECORD_HZ
TIME_TOL_S = 1e-6
ARM, MODE, YAW, SPEED = 400, 176, 115, 178
GUIDED, AUTO = 4, 3
DEPTH_STEP_AT_S = 2.34  # off the 0.1 s grid on purpose
EVENT_AT_S = 12.345
DISARM_AT_S, REARM_AT_S = 20.05, 21.27
AUTO_AT_S, AUTO_FOR_S = 25.13, 120.0
#: The 10 Hz file keeps 1/10 of the series rows; the 3D scene runs at half the series rate
#: (5 Hz) and smooth 100 Hz series compress better, so the data shrinks less than 10x.
MIN_SHRINK = 5.0
MAX_SHRINK = 12.0  # more would mean rows were lost, not decimated
#: A decimated series keeps at most this many rows per grid slot on average in AUTO (jumps add
#: pairs at waypoint switches; LOS updates must add none).
MAX_ROWS_PER_SLOT_AUTO = 1.1
#: Jumps between consecutive rows in the plotted units (deg, m, deg/s, rpm, m/s).
PLOT_TOL = {
    "/control/depth_m": STEP_TOLERANCE["depth"],
    "/control/pitch_deg": math.degrees(STEP_TOLERANCE["pitch"]),
    "/control/heading_deg": math.degrees(STEP_TOLERANCE["heading"]),
    "/control/yaw_rate_deg_s": math.degrees(STEP_TOLERANCE["yaw_rate"]),
    "/control/rpm": STEP_TOLERANCE["rpm"],
    "/control/speed_m_s": STEP_TOLERANCE["speed"],
}


class Tee:
    """Hands every recorder call to several recorders (the same run, two rates)."""

    def __init__(self, *recorders: Any) -> None:
        self.recorders = recorders

    def __getattr__(self, name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> None:
            for r in self.recorders:
                getattr(r, name)(*args, **kwargs)

        return call


@dataclass
class Pair:
    full: Path
    deci: Path
    empty: Path


def _depth_target(h: Harness, depth_m: float) -> None:
    h.feed(
        mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, 6, 0x0DFB, 0, 0, -depth_m, 0, 0, 0, 0, 0, 0, 0, 0
        )
    )


def _run_to(h: Harness, t_s: float) -> None:
    while h.sim.t < t_s - 1e-9:
        h.sim.step()


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> Pair:
    d = tmp_path_factory.mktemp("deci")
    empty = Recorder.open(d / "empty.rrd", metadata={"test": "decimate"})
    empty.close()
    full = Recorder.open(d / "full.rrd", metadata={"test": "decimate"})
    deci = Recorder.open(
        d / "deci.rrd", metadata={"test": "decimate"}, config=RecorderConfig(record_hz=RECORD_HZ)
    )
    h = Harness()
    h.core.recorder = Tee(full, deci)
    assert h.command(ARM, 1).result == 0
    assert h.command(MODE, 1, GUIDED).result == 0
    assert h.command(SPEED, 1, -1, 25).result == 0
    _run_to(h, DEPTH_STEP_AT_S)
    _depth_target(h, 5.0)
    _run_to(h, 10.57)
    assert h.command(YAW, 90.0).result == 0
    _run_to(h, EVENT_AT_S)
    h.core.recorder.event(EVENT_AT_S, "test event")
    _run_to(h, DISARM_AT_S)
    assert h.command(ARM, 0).result == 0
    _run_to(h, REARM_AT_S)
    assert h.command(ARM, 1).result == 0
    _run_to(h, AUTO_AT_S)
    assert upload(h, SQUARE) == mavlink.MAV_MISSION_ACCEPTED
    assert h.command(MODE, 1, AUTO).result == 0
    _run_to(h, AUTO_AT_S + AUTO_FOR_S)
    full.close()
    deci.close()
    return Pair(full=d / "full.rrd", deci=d / "deci.rrd", empty=d / "empty.rrd")


def _jump_times(path: Path) -> set[float]:
    """Times (rounded to 1e-6 s) where a setpoint jumped or the mode text changed."""
    jumps: set[float] = set()
    for entity, tol in PLOT_TOL.items():
        t, v = read_scalars(path, entity)
        sp = v[:, SERIES[entity].index("setpoint")]
        d = np.diff(sp)
        if entity == "/control/heading_deg":
            d = (d + 180.0) % 360.0 - 180.0
        nan_change = np.isnan(sp[1:]) != np.isnan(sp[:-1])
        big = nan_change | (np.nan_to_num(np.abs(d)) >= tol)
        jumps |= {round(float(x), 6) for x in t[1:][big]}
    tm, _ = read_column(path, "/status/mode", "TextLog:text")
    return jumps | {round(float(x), 6) for x in tm}


def test_every_decimated_row_is_a_true_sample_at_its_exact_step(pair: Pair) -> None:
    for entity in SERIES:
        tf, vf = read_scalars(pair.full, entity)
        td, vd = read_scalars(pair.deci, entity)
        idx = np.searchsorted(tf, td - TIME_TOL_S)
        assert np.all(np.abs(tf[idx] - td) < TIME_TOL_S), f"{entity}: a 10 Hz row at no step time"
        same = (vf[idx] == vd) | (np.isnan(vf[idx]) & np.isnan(vd))
        bad = np.flatnonzero(~same.all(axis=1))
        assert not len(bad), (
            f"{entity}: want the 100 Hz values got {vd[bad[0]]} vs {vf[idx][bad[0]]} "
            f"at t={td[bad[0]]:.2f}"
        )


def test_off_grid_rows_are_exactly_the_jumps_and_the_steps_before(pair: Pair) -> None:
    td, _ = read_scalars(pair.deci, "/control/depth_m")
    jumps = _jump_times(pair.full)
    on_grid = np.abs(td / GRID_S - np.round(td / GRID_S)) < TIME_TOL_S / GRID_S
    kept = {round(float(x), 6) for x in td}
    on_grid[-1] = True  # the last step is kept at close: the series end where the run did
    for t in td[~on_grid]:
        t6, after = round(float(t), 6), round(float(t) + DT_S, 6)
        assert t6 in jumps or after in jumps, f"want off-grid rows only at jumps, got t={t:.2f}"
    for j in sorted(jumps):
        assert j in kept, f"want the jump at t={j:.2f} kept exactly"
        if j <= td[0]:
            continue  # the first recorded step has no step before it
        before = round(j - DT_S, 6)
        assert before in kept, f"want the step before the jump at t={j:.2f} kept"


def test_depth_step_is_a_vertical_edge_at_its_own_step(pair: Pair) -> None:
    td, vd = read_scalars(pair.deci, "/control/depth_m")
    sp = vd[:, SERIES["/control/depth_m"].index("setpoint")]
    i = int(np.flatnonzero(sp == 5.0)[0])
    want = DEPTH_STEP_AT_S + DT_S  # applied at the step boundary, recorded after that step
    assert abs(td[i] - want) < TIME_TOL_S, f"want the step at t={want:.2f} got {td[i]:.4f}"
    assert abs(td[i - 1] - (want - DT_S)) < TIME_TOL_S, f"want the step before at {want - DT_S}"
    assert sp[i - 1] != 5.0, f"want the old setpoint before the step got {sp[i - 1]}"


def test_events_and_mode_texts_are_identical_at_both_rates(pair: Pair) -> None:
    for entity in ("/events", "/status/mode"):
        tf, xf = read_column(pair.full, entity, "TextLog:text")
        td, xd = read_column(pair.deci, entity, "TextLog:text")
        assert xd == xf, f"{entity}: want {xf} got {xd}"
        assert np.allclose(td, tf, atol=TIME_TOL_S), f"{entity}: want times {tf} got {td}"
    te, texts = read_column(pair.deci, "/events", "TextLog:text")
    i = texts.index("test event")
    assert abs(te[i] - EVENT_AT_S) < TIME_TOL_S, f"want the event at {EVENT_AT_S} got {te[i]}"


def test_los_guidance_is_sampled_not_kept_at_every_update(pair: Pair) -> None:
    td, _ = read_scalars(pair.deci, "/control/heading_deg")
    lo, hi = AUTO_AT_S + 5.0, AUTO_AT_S + AUTO_FOR_S
    rows = int(((td >= lo) & (td < hi)).sum())
    slots = (hi - lo) / GRID_S
    assert rows <= MAX_ROWS_PER_SLOT_AUTO * slots, (
        f"want <= {MAX_ROWS_PER_SLOT_AUTO * slots:.0f} rows in AUTO got {rows}"
    )


def test_the_file_shrinks_by_about_the_ratio(pair: Pair) -> None:
    base = pair.empty.stat().st_size
    full, deci = pair.full.stat().st_size - base, pair.deci.stat().st_size - base
    shrink = full / deci
    assert MIN_SHRINK <= shrink <= MAX_SHRINK, (
        f"want a 10 Hz file >= {MIN_SHRINK}x smaller got {shrink:.2f}x ({full} vs {deci} B)"
    )


def test_stride_accepts_divisors_of_the_physics_rate_only() -> None:
    assert stride(None, DT_S) == 1
    assert stride(100.0, DT_S) == 1
    assert stride(10.0, DT_S) == 10
    assert stride(0.5, DT_S) == 200
    for bad in (30.0, 200.0, 0.0, -1.0, math.inf):
        with pytest.raises(ValueError, match="divides the 100 Hz physics rate"):
            stride(bad, DT_S)
    with pytest.raises(RecordingError, match="--record-hz 30"):
        Recorder.open(Path("/nonexistent/x.rrd"), metadata={}, config=RecorderConfig(record_hz=30))


def _sp(**kw: Any) -> Setpoint:
    base = {"pitch_mode": PitchMode.DEPTH, "yaw_mode": YawMode.HEADING, "depth": 5.0}
    return Setpoint(**{**base, **kw})


def test_is_step_sees_jumps_and_mode_switches_not_small_moves() -> None:
    a = _sp(heading=math.radians(359.9))
    assert not is_step(a, a)
    assert not is_step(a, _sp(heading=math.radians(0.5)))  # across north: 0.6 deg
    assert is_step(a, _sp(heading=math.radians(1.0)))  # 1.1 deg: a step for review too
    assert not is_step(a, _sp(heading=a.heading, depth=5.005))
    assert is_step(a, _sp(heading=a.heading, depth=5.5))
    assert not is_step(a, _sp(heading=a.heading, pitch=1.0))  # pitch inactive in DEPTH mode
    assert is_step(a, _sp(heading=a.heading, yaw_mode=YawMode.YAW_RATE))
    assert is_step(a, _sp(heading=a.heading, speed_mode=SpeedMode.SPEED))
    assert is_step(None, a)
    assert is_step(a, None)
    assert not is_step(None, None)


def test_review_reads_a_decimated_file_like_a_full_one(pair: Pair) -> None:
    from ground import review as rv

    full, deci = rv.review(pair.full), rv.review(pair.deci)
    assert [(s.channel, s.t_step_s) for s in deci] == [(s.channel, s.t_step_s) for s in full], (
        f"want the same steps at the same times: {deci} vs {full}"
    )
    assert full, "want some setpoint changes reviewed"
    for f, d in zip(full, deci, strict=True):
        assert d.to_value == f.to_value, f"want the same target got {d} vs {f}"
        for name in ("rise_time_s", "settling_time_s"):
            a, b = getattr(f, name), getattr(d, name)
            if math.isfinite(a):
                assert abs(a - b) <= GRID_S + TIME_TOL_S, f"{name}: want {a} (± {GRID_S}) got {b}"


def test_the_sampler_keeps_the_grid_and_each_jump_with_the_step_before() -> None:
    sampler = Sampler(10.0)  # 10 Hz of 100 Hz steps
    kept = []
    for k in range(25):
        mode = "GUIDED" if k >= 15 else "MANUAL"  # a jump at step 15, off the grid
        step = (k * 0.01, k, None, None, None, None, mode, True)
        kept += [s[1] for s in sampler.keep(step)]
    assert kept == [0, 10, 14, 15, 20], f"want the grid, step 15 and the one before got {kept}"
    assert sampler.held is not None, "want the last step held for the end of the run"
    assert sampler.held[1] == 24, f"want step 24 held got {sampler.held[1]}"
