"""ground/review_nav.py: the navigation error of a recording made in an ocean, and its report."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.state import I_X, I_Y
from ground import review as rv
from sitl import recording
from sitl.core import simulation

RUN_STEPS = 3000  # 30 s; the navigation is recorded every 10 steps (10 Hz), k = 3000 included


def _record(path: Path, environment: str | None) -> tuple[float, float]:
    rec = recording.Recorder.open(path, metadata={})
    sim = simulation(environment=environment, seed=2, recorder=rec)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.step(RUN_STEPS)
    nav, s = sim.estimate(), sim.state
    sim.close()
    return math.hypot(nav.north - s[I_X], nav.east - s[I_Y]), nav.pos_sd_m


def test_review_reports_the_recorded_navigation_error(tmp_path: Path, capsys):
    path = tmp_path / "ocean.rrd"
    final, sd = _record(path, "coastal_survey")
    steps, nav = rv.review_file(path)
    assert steps, "want the step table as well"
    assert nav is not None, "want the navigation error of a run in an ocean"
    assert nav.final_m == pytest.approx(final, abs=1e-9), f"want {final} got {nav.final_m}"
    assert nav.final_sd_m == pytest.approx(sd, abs=1e-9)
    assert nav.t_final_s == pytest.approx(RUN_STEPS * 0.01)
    assert nav.max_m >= nav.final_m
    assert rv.main_review([str(path)]) == 0
    out = capsys.readouterr().out
    assert "navigation error (|estimate - truth|): max" in out, out


def test_no_navigation_error_in_the_default_environment(tmp_path: Path):
    path = tmp_path / "still.rrd"
    _record(path, None)
    _, nav = rv.review_file(path)
    assert nav is None, f"want no navigation series without an ocean got {nav}"


def test_every_navigation_row_reaches_the_file_with_its_values(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    """Each 10 Hz row the core records is in the file, its times and values as given.

    The rows wait for the file's chunks (and its close) and go as columns: a 150 s run
    makes two chunks' worth and a tail.
    """
    from sitl.recording.navigation import EAST_ENTITY, ERROR_ENTITY, NORTH_ENTITY

    path = tmp_path / "ocean.rrd"
    rec = recording.Recorder.open(path, metadata={})
    sent: list[tuple[float, float, float, float, float, float]] = []
    real = recording.Recorder.navigation

    def kept(self, t, *, truth, estimate, pos_sd_m):  # type: ignore[no-untyped-def]
        sent.append((t, truth[0], truth[1], estimate[0], estimate[1], pos_sd_m))
        real(self, t, truth=truth, estimate=estimate, pos_sd_m=pos_sd_m)

    monkeypatch.setattr(recording.Recorder, "navigation", kept)
    sim = simulation(environment="coastal_survey", seed=2, recorder=rec)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.step(15_000)
    sim.close()
    got = rv.read_recording(path, [ERROR_ENTITY, NORTH_ENTITY, EAST_ENTITY])
    want = np.array(sent)
    assert len(want) == 1501, f"want 1501 rows recorded (10 Hz, t = 0 to 150 s) got {len(want)}"
    err, north, east = (got.series[e] for e in (ERROR_ENTITY, NORTH_ENTITY, EAST_ENTITY))
    for s in (err, north, east):
        assert len(s.t) == len(want), f"want {len(want)} rows in the file got {len(s.t)}"
        np.testing.assert_allclose(s.t, want[:, 0], atol=1e-9, rtol=0)
    np.testing.assert_array_equal(north.v, want[:, [1, 3]])
    np.testing.assert_array_equal(east.v, want[:, [2, 4]])
    hyp = np.hypot(want[:, 3] - want[:, 1], want[:, 4] - want[:, 2])
    np.testing.assert_array_equal(err.v, np.column_stack((hyp, want[:, 5])))


def test_navigation_rows_after_the_last_chunk_are_written_at_the_close(tmp_path: Path):
    """No step row left to send at the close: the navigation's rows still reach the file."""
    from sitl.recording.navigation import ERROR_ENTITY, NORTH_ENTITY

    path = tmp_path / "nav.rrd"
    rec = recording.Recorder.open(path, metadata={})
    for i in range(3):
        rec.navigation(0.1 * i, truth=(float(i), 0.0), estimate=(float(i) + 0.5, 0.0),
                       pos_sd_m=1.0)  # fmt: skip
    rec.close()
    got = rv.read_recording(path, [ERROR_ENTITY, NORTH_ENTITY])
    north = got.series[NORTH_ENTITY]
    assert len(north.t) == 3, f"want the 3 rows in the file got {len(north.t)}"
    np.testing.assert_array_equal(north.v, [[0.0, 0.5], [1.0, 1.5], [2.0, 2.5]])
    np.testing.assert_array_equal(got.series[ERROR_ENTITY].v[:, 0], [0.5, 0.5, 0.5])
