"""ground/review_tracking.py: a moving setpoint is one tracking row, not a step per change."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ground import review as rv
from ground.review_tracking import TRACK_GAP_S, TRACK_MIN_CHANGES, runs
from sitl.recording import Recorder
from tests.ground.synthetic_runs import record_guided

DT_S = 0.01
RAMP_FROM_S, RAMP_TO_S, RAMP_EVERY_S = 3.0, 7.0, 0.1  # a guidance-like heading, 10 Hz
RAMP_TO_DEG = 40.0
LAG_DEG = 2.0  # the actual heading trails the moving setpoint by this
STEP_S, STEP_TO_DEG = 13.0, 60.0
END_S = 20.0


def _heading_sp(t: float) -> float:
    if t >= STEP_S - 1e-9:
        return STEP_TO_DEG
    if t < RAMP_FROM_S - 1e-9:
        return 0.0
    k = math.floor((min(t, RAMP_TO_S) - RAMP_FROM_S) / RAMP_EVERY_S + 1e-9)
    return RAMP_TO_DEG * k * RAMP_EVERY_S / (RAMP_TO_S - RAMP_FROM_S)


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("track") / "ramp.rrd"
    rec = Recorder.open(path, metadata={"test": "ramp then step"})
    for k in range(round(END_S / DT_S)):
        t = k * DT_S
        sp_deg = _heading_sp(t)
        if t < STEP_S - 1e-9:
            actual = sp_deg - (LAG_DEG if t >= RAMP_FROM_S - 1e-9 else 0.0)
        else:  # a first-order response to the step
            actual = 40.0 - LAG_DEG + (STEP_TO_DEG - 40.0 + LAG_DEG) * (
                1.0 - math.exp(-(t - STEP_S) / 1.0))  # fmt: skip
        record_guided(rec, t, depth_m=5.0, depth_sp_m=5.0, heading_deg=actual,
                      heading_sp_deg=sp_deg)  # fmt: skip
    rec.close()
    return path


def test_a_ramp_is_one_tracking_row_with_its_error(recording: Path) -> None:
    r = rv.review_run(recording)
    heading = [m for m in r.tracking if m.channel == "heading"]
    assert len(heading) == 1, f"want one moving heading got {heading}"
    m = heading[0]
    assert m.t_start_s == pytest.approx(RAMP_FROM_S + RAMP_EVERY_S, abs=DT_S), f"got {m}"
    assert m.t_end_s == pytest.approx(STEP_S - DT_S, abs=DT_S), (
        f"want the segment to end at the isolated step at {STEP_S} s got {m.t_end_s}"
    )
    want_changes = round((RAMP_TO_S - RAMP_FROM_S) / RAMP_EVERY_S)
    assert m.changes == want_changes, f"want {want_changes} changes got {m.changes}"
    assert m.rms_error == pytest.approx(LAG_DEG, abs=1e-3), (
        f"want an RMS error of {LAG_DEG} deg got {m.rms_error}"
    )
    assert m.max_error == pytest.approx(LAG_DEG, abs=1e-3), f"got {m.max_error}"
    assert m.to_value == pytest.approx(RAMP_TO_DEG, abs=1e-6), f"got {m.to_value}"
    assert m.from_value == pytest.approx(0.0, abs=1e-6), f"want it moving from 0 got {m}"


def test_the_isolated_step_after_it_stays_a_step(recording: Path) -> None:
    steps = [s for s in rv.review_run(recording).steps if s.channel == "heading"]
    assert [(round(s.t_step_s, 2), round(s.to_value, 9)) for s in steps] == [
        (STEP_S, STEP_TO_DEG)
    ], f"want only the step at {STEP_S} s to {STEP_TO_DEG} deg got {steps}"
    assert steps[0].from_value == pytest.approx(RAMP_TO_DEG, abs=1e-6), "from the ramp's end"


def test_the_cli_prints_the_tracking_table(recording: Path, capsys: pytest.CaptureFixture[str]):
    assert rv.main_review([str(recording)]) == 0
    out = capsys.readouterr().out
    line = next((x for x in out.splitlines() if x.strip().startswith("3.10")), None)
    assert line is not None, f"want a tracking row from 3.10 s got {out!r}"
    assert "heading" in line, f"got {line!r}"
    assert "0.00 -> 40.00 deg" in line, f"got {line!r}"
    assert f"{STEP_S:.2f}  heading" in out, f"want the step row too got {out!r}"


def test_runs_need_enough_changes_each_close_to_the_last() -> None:
    gap = TRACK_GAP_S
    assert runs([0.0, 0.1, 0.2]) == [(0, 2)]
    assert runs([0.0, 0.1]) == [], f"want {TRACK_MIN_CHANGES} changes at least"
    assert runs([0.0, gap, 2 * gap, 10.0, 10.1]) == [(0, 2)], "a gap of exactly 2 s joins"
    assert runs([0.0, gap + 0.01, 2 * gap + 0.02]) == [], "steps further apart stay steps"
    assert runs([0.0, 0.1, 0.2, 9.0, 9.1, 9.2, 9.3]) == [(0, 2), (3, 6)]
