"""Tests of ground/review.py on recordings with known synthetic step responses."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ground import review as rv
from sitl.recording import Recorder
from tests.ground.synthetic_runs import record_guided

DT_S = 0.01
T_LAG_S = 1.5  # time constant of the synthetic first-order depth response (s)
DEPTH_STEP_T_S = 2.0
DEPTH_FROM_M, DEPTH_TO_M = 2.0, 5.0
HEADING_STEP_T_S = 8.0
HEADING_FROM_DEG, HEADING_TO_DEG = 350.0, 10.0  # a step across north: +20 deg
T_HEADING_S = 0.8
PEAK_FIN_DEG = 8.0
DURATION_S = 16.0
RISE_TOL_S = 0.02  # two samples
SETTLE_TOL_S = 0.02
OVERSHOOT_TOL_PCT = 0.01
SS_TOL_M = 1e-6


def first_order(t: float, t0: float, tau: float) -> float:
    return 0.0 if t < t0 else 1.0 - math.exp(-(t - t0) / tau)


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Synthetic states: first-order depth 2 -> 5 m at 2 s, heading 350 -> 10 deg at 8 s."""
    path = tmp_path_factory.mktemp("rev") / "known.rrd"
    rec = Recorder.open(path, metadata={"test": "known steps"})
    for k in range(round(DURATION_S / DT_S)):
        t = k * DT_S
        depth_sp = DEPTH_TO_M if t >= DEPTH_STEP_T_S - 1e-9 else DEPTH_FROM_M
        hdg_sp = HEADING_TO_DEG if t >= HEADING_STEP_T_S - 1e-9 else HEADING_FROM_DEG
        depth = DEPTH_FROM_M + (DEPTH_TO_M - DEPTH_FROM_M) * first_order(t, DEPTH_STEP_T_S, T_LAG_S)
        heading = HEADING_FROM_DEG + 20.0 * first_order(t, HEADING_STEP_T_S, T_HEADING_S)
        fin = PEAK_FIN_DEG if DEPTH_STEP_T_S <= t < DEPTH_STEP_T_S + 0.5 else 1.0
        record_guided(rec, t, depth_m=depth, depth_sp_m=depth_sp, heading_deg=heading,
                      heading_sp_deg=hdg_sp, stern_deg=fin)  # fmt: skip
    rec.close()
    return path


def by_channel(steps: list[rv.StepResponse], channel: str) -> list[rv.StepResponse]:
    return [s for s in steps if s.channel == channel]


def test_first_order_depth_step_has_the_known_figures(recording: Path) -> None:
    steps = by_channel(rv.review(recording), "depth")
    assert len(steps) == 1, f"want one depth step got {steps}"
    s = steps[0]
    assert abs(s.t_step_s - DEPTH_STEP_T_S) < 1e-6, f"want t={DEPTH_STEP_T_S} got {s.t_step_s}"
    assert (s.from_value, s.to_value) == (DEPTH_FROM_M, DEPTH_TO_M)
    want_rise = T_LAG_S * math.log(9.0)  # 10 % -> 90 % of a first-order step
    assert abs(s.rise_time_s - want_rise) < RISE_TOL_S, (
        f"want rise {want_rise:.3f} s (± {RISE_TOL_S}) got {s.rise_time_s}"
    )
    assert s.overshoot_pct < OVERSHOOT_TOL_PCT, f"want no overshoot got {s.overshoot_pct} %"
    band = max(rv.SETTLE_FRACTION * 3.0, 0.05)
    want_settle = T_LAG_S * math.log(3.0 / band)
    assert abs(s.settling_time_s - want_settle) < SETTLE_TOL_S, (
        f"want settle {want_settle:.3f} s (± {SETTLE_TOL_S}) got {s.settling_time_s}"
    )
    t_tail = np.arange(round(DURATION_S / DT_S)) * DT_S
    t_tail = t_tail[t_tail >= t_tail[-1] - rv.SS_WINDOW_S]
    tail = float(np.mean(-3.0 * np.exp(-(t_tail - DEPTH_STEP_T_S) / T_LAG_S)))
    assert abs(s.steady_state_error - tail) < SS_TOL_M, (
        f"want ss error about {tail:.3f} m got {s.steady_state_error}"
    )
    assert abs(s.peak_fin_deg - PEAK_FIN_DEG) < 1e-6, f"want {PEAK_FIN_DEG} got {s.peak_fin_deg}"


def test_heading_step_across_north_is_wrapped(recording: Path) -> None:
    steps = by_channel(rv.review(recording), "heading")
    assert len(steps) == 1, f"want one heading step got {steps}"
    s = steps[0]
    assert abs(s.to_value - HEADING_TO_DEG) < 1e-6, f"want to {HEADING_TO_DEG} got {s.to_value}"
    assert abs(s.to_value - s.from_value - 20.0) < 1e-6, f"want +20 deg step got {s}"
    want_rise = T_HEADING_S * math.log(9.0)
    assert abs(s.rise_time_s - want_rise) < RISE_TOL_S, f"want {want_rise} got {s.rise_time_s}"
    assert s.overshoot_pct < OVERSHOOT_TOL_PCT, f"want no overshoot got {s.overshoot_pct}"


def test_holds_are_not_reported(recording: Path) -> None:
    steps = rv.review(recording)
    assert {s.channel for s in steps} == {"depth", "heading"}, f"got {steps}"


def test_table_lists_the_step(recording: Path) -> None:
    table = rv.render_table(rv.review(recording))
    row = next(line for line in table.splitlines() if " depth " in f" {line} ")
    assert "2.00 -> 5.00 m" in row, f"got {row!r}"
    assert f"{T_LAG_S * math.log(9.0):.2f}" in row, f"rise time missing in {row!r}"
    assert "8.0" in row, f"peak fin missing in {row!r}"


def test_cli_prints_table_and_opens_viewer(
    recording: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    launched = []
    monkeypatch.setattr(rv.subprocess, "Popen", lambda cmd, **kw: launched.append(cmd))
    assert rv.main_review([str(recording), "--open"]) == 0
    out = capsys.readouterr().out
    assert "2.00 -> 5.00 m" in out, f"table missing: {out!r}"
    assert len(launched) == 1, f"want one viewer launch got {launched}"
    assert launched[0][-1] == str(recording), f"viewer not opened on the file: {launched[0]}"
    assert "rerun" in " ".join(launched[0]), f"not the rerun viewer: {launched[0]}"


@pytest.mark.parametrize("content", [None, b"hello", b"RRF2" + b"\0" * 64])
def test_bad_file_is_one_clear_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes | None
) -> None:
    path = tmp_path / "bad.rrd"
    if content is not None:
        path.write_bytes(content)
    assert rv.main_review([str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, f"want one line got {err!r}"
    assert err.startswith("remus-ground review: error:"), f"got {err!r}"
    assert str(path) in err, f"path missing from {err!r}"
    assert "Traceback" not in err


def test_a_recording_without_its_end_is_read_in_full_with_one_warning(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    caplog: pytest.LogCaptureFixture,
) -> None:  # fmt: skip
    cut = tmp_path / "killed.rrd"  # a SITL killed before it wrote the file's end (its footer)
    cut.write_bytes(recording.read_bytes()[:-16])
    assert rv.main_review([str(cut)]) == 0
    out = capsys.readouterr()
    assert "2.00 -> 5.00 m" in out.out, f"want the table of the whole file got {out.out!r}"
    assert "RerunWarning" not in out.err, f"want no library warning got {out.err!r}"
    notes = [r.getMessage() for r in caplog.records if r.name == "ground.review"]
    assert notes == [f"{cut}: the recording has no end (its SITL was killed?): read in full"]


def test_a_recording_cut_inside_a_message_is_read_up_to_it_with_one_warning(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    caplog: pytest.LogCaptureFixture,
) -> None:  # fmt: skip
    data = recording.read_bytes()
    assert rv.whole_messages(data) > 0.99 * len(data), "want a whole file's messages (+ footer)"
    cut = tmp_path / "cut.rrd"  # killed while writing a message: its end is missing
    cut.write_bytes(data[: int(len(data) * 0.6)])
    assert rv.whole_messages(cut.read_bytes()) < len(cut.read_bytes())
    assert rv.main_review([str(cut)]) == 0
    out = capsys.readouterr()
    assert "2.00 -> 5.00 m" in out.out, f"want the depth step, before the cut, got {out.out!r}"
    notes = [r.getMessage() for r in caplog.records if r.name == "ground.review"]
    assert len(notes) == 1, notes
    assert notes[0].startswith(f"{cut}: the recording is cut inside a message")
    names = [ch.entity for ch in rv.CHANNELS]
    got, full = rv.read_series(cut, names), rv.read_series(recording, names)
    assert "/control/depth_m" in got
    for name, series in got.items():
        n = len(series.t)
        assert np.array_equal(series.v, full[name].v[:n], equal_nan=True), f"{name}: want the file"


def test_several_recordings_each_reviewed_and_a_bad_one_does_not_stop_the_others(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    """``review runs/paper-*.rrd`` after two runs: both reviewed, under a line naming each."""
    second = tmp_path / "second.rrd"
    second.write_bytes(recording.read_bytes())
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording")
    launched = []
    monkeypatch.setattr(rv.subprocess, "Popen", lambda cmd, **kw: launched.append(cmd))
    assert rv.main_review([str(recording), str(bad), str(second), "--open"]) == 2
    out, err = capsys.readouterr()
    assert out.count("2.00 -> 5.00 m") == 2, f"want both good files reviewed got {out!r}"
    heads = [line for line in out.splitlines() if line.startswith("== ")]
    assert heads == [f"== {recording}", f"== {bad}", f"== {second}"], f"got {heads}"
    assert err.count("\n") == 1, f"want one error line for the bad file got {err!r}"
    assert str(bad) in err, f"want the bad file named got {err!r}"
    assert len(launched) == 1, f"want one viewer for the readable files got {launched}"
    assert launched[0][-2:] == [str(recording), str(second)], f"got {launched[0]}"
    assert rv.main_review([str(recording), str(second)]) == 0


def test_json_has_every_figure_by_name_and_the_errors(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "missing.rrd"
    assert rv.main_review([str(recording), str(missing), "--json"]) == 2
    out, _ = capsys.readouterr()
    docs = json.loads(out)  # the whole stdout is one JSON document
    assert [d["recording"] for d in docs] == [str(recording), str(missing)], f"got {docs}"
    good, bad = docs
    assert "no such file" in bad["error"], f"got {bad}"
    depth = next(s for s in good["steps"] if s["channel"] == "depth")
    assert (depth["from_value"], depth["to_value"]) == (DEPTH_FROM_M, DEPTH_TO_M), f"{depth}"
    assert depth["rise_time_s"] == pytest.approx(T_LAG_S * math.log(9.0), abs=RISE_TOL_S)
    heading = next(s for s in good["steps"] if s["channel"] == "heading")
    assert heading["from_value"] == pytest.approx(HEADING_FROM_DEG), "want 0..360 as printed"
    assert good["tracking"] == [], f"want no moving setpoint got {good['tracking']}"
    assert good["navigation"] is None, f"want no navigation error got {good['navigation']}"
    assert good["warnings"] == [], f"got {good['warnings']}"
    speed = [s for s in good["steps"] if s["channel"] == "rpm"]
    assert all(s["peak_fin_deg"] is None for s in speed), "want null where the table has '-'"
